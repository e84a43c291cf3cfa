"""Grid propagators: the fast path for piecewise-linear, periodically forced systems.

Inside one dead-zone region the gear is a *linear* periodic system
``x' = A_r(t) x + b_r(t)`` (the modulation ``k(t)`` and the forcing are
``T``-periodic).  On a grid of ``N`` steps per period its flow over step ``j``
is the affine map

.. math::

    x_{k+1} = \\Phi_r^{(j)} x_k + c_r^{(j)}, \\qquad j = k \\bmod N,

which is computed once per frequency and region (by the DOP853 kernel at a
tight tolerance, the tangent columns giving ``Phi`` and the zero start giving
``c``).  A step is then one matrix-vector product.  Steps in which the cubic
Hermite test sees ``lam`` leave its region, or sees an extremum of ``lam``
when extremes are tracked, are integrated by the switching kernel instead, so
the switching instants and the extremes stay exact.

Tangent columns (the variational equations ``Y' = A_r(t) Y``, for a
monodromy matrix or a Lyapunov exponent) ride along: inside a region their
step is ``Y_{k+1} = Phi_r^{(j)} Y_k``, the same propagator without the
affine part, and the switching steps integrate them with the kernel.  The
vector field is continuous across the switching surface, so no jump is
needed.  (A parameter-sensitivity column is not affine-invariant in this way
and stays on the kernel path.)

Written for numba (jitted in :mod:`hbgear.timedomain.backend`, after the kernel modules
whose functions it calls: :mod:`hbgear.timedomain._dop853` and
:mod:`hbgear.timedomain._kernel_events`).
"""
import numpy as np

from . import _dop853 as _k
from . import _kernel_events as _ev

# Returned by :func:`propagate` when the next step starts in a region whose
# propagators are not built yet (they are built on first use: an orbit that
# never hits the back flank never pays for region -1).
STATUS_NEED_REGION = 100


def propagate(Phi, c, y, k0, nsteps, P, I, sw_w, sw_gap, rtol, atol, dt, hbox, out_index,
              y_out, obs, ext, counters, ncol, have, progress):
    """Advance ``y`` (in place) by ``nsteps`` grid steps from grid index ``k0``.

    Parameters
    ----------
    Phi : ndarray, shape (3, N, m, m)
        Step propagators for the regions -1, 0, +1 (index ``r + 1``).
    c : ndarray, shape (3, N, m)
    y : ndarray, shape (m,)
    k0 : int
        Global grid index of the start (``t0 = k0 dt``).
    out_index : ndarray of int64, shape (q,)
        Increasing step counts (from the start, 0..nsteps) at which ``y_out`` is written.
    hbox : ndarray, shape (1,)
        Step size carried between kernel calls.
    counters : ndarray of int64, shape (4,)
        ``[kernel steps, rejected, events, propagator steps]``.
    ncol : int
        Tangent columns carried after the state (plain variational columns).
    have : ndarray of int64, shape (3,)
        Which regions' propagators are built.
    progress : ndarray of int64, shape (1,)
        On ``STATUS_NEED_REGION``: the steps done (``y`` is the state there,
        the outputs up to that step are written); build the region of
        ``I[I_REG]`` and call again for the rest.

    Returns
    -------
    int
        The kernel status (0 on success).
    """
    m = y.shape[0]
    n = I[_k.I_N]
    n2 = 2 * n
    N = Phi.shape[1]
    oreg = I[_k.I_REG]
    ynew = np.empty(m)
    work = np.empty(4)
    no_t = np.empty(0)
    no_y = np.empty((0, m))
    iout = 0
    while iout < out_index.shape[0] and out_index[iout] == 0:
        for i in range(m):
            y_out[iout, i] = y[i]
        iout += 1
    tol = _ev.EDGE_TOL * (1.0 + abs(sw_gap[0]))
    hmax = dt
    for step in range(nsteps):
        k = k0 + step
        j = k % N
        r = I[oreg]
        if have[r + 1] == 0:
            progress[0] = step
            return STATUS_NEED_REGION
        M = Phi[r + 1, j]
        cc = c[r + 1, j]
        for i in range(n2):
            acc = cc[i]
            for l in range(n2):
                acc += M[i, l] * y[l]
            ynew[i] = acc
        u0 = 0.0
        u1 = 0.0
        du0 = 0.0
        du1 = 0.0
        for l in range(n):
            u0 += sw_w[0, l] * y[l]
            u1 += sw_w[0, l] * ynew[l]
            du0 += sw_w[0, l] * y[n + l]
            du1 += sw_w[0, l] * ynew[n + l]
        lo, hi = _ev._region_bounds(r, sw_gap[0])
        exits = _ev._first_exit(u0, u1, dt * du0, dt * du1, lo, hi, tol, work) >= 0.0
        turns = obs >= 0 and ((y[n + obs] > 0.0) != (ynew[n + obs] > 0.0))
        if exits or turns:
            status, h = _k.integrate(P, I, y, k * dt, (k + 1) * dt, ncol, rtol, atol, hbox[0],
                                     hmax, no_t, no_y, obs, ext, sw_w, sw_gap, 1000, counters)
            if status != 0:
                return status
            hbox[0] = h
        else:
            P[I[_k.I_OACC] + r + 1] += dt      # the region times (one switching surface)
            for col in range(ncol):
                base = n2 * (col + 1)
                for i in range(n2):
                    acc = 0.0
                    for l in range(n2):
                        acc += M[i, l] * y[base + l]
                    ynew[base + i] = acc
            for i in range(m):
                y[i] = ynew[i]
            if obs >= 0:
                ext[0] = min(ext[0], y[obs])
                ext[1] = max(ext[1], y[obs])
            counters[3] += 1
        while iout < out_index.shape[0] and out_index[iout] == step + 1:
            for i in range(m):
                y_out[iout, i] = y[i]
            iout += 1
    return 0


def build(P, I, N, dt, rtol, atol, counters, Phi, c, region, basis, null):
    """Fill ``Phi[region + 1], c[region + 1]`` of :func:`propagate` (one switching surface).

    The region is integrated frozen (no switching surfaces passed to the kernel) over
    each of the ``N`` grid steps, from zero (which gives ``c``) with ``o`` tangent
    columns started along the orthonormal columns of ``basis`` (shape (2n, o)); the step
    propagator is ``Phi = Y basis^T + null``.  With ``basis`` the identity and ``null``
    zero that is the plain ``2n``-column build.  Where every linearisation is ``A_0`` on
    a subspace ``N`` (the unobservable subspace of the elements, the same in every
    region), ``basis = Qo`` spans ``N``'s complement and ``null = Qn e^{A_nn dt} Qn^T``
    (shape (2n, 2n)) is the exact flow on ``N`` over one step
    (:class:`hbgear.hb.reduction.ObservableSplit`): 4 columns instead of 14 on the gear.
    Returns the kernel status.
    """
    n = I[_k.I_N]
    n2 = 2 * n
    o = basis.shape[1]
    m = n2 * (o + 1)
    oreg = I[_k.I_REG]
    no_w = np.empty((0, n))
    no_gap = np.empty(0)
    no_t = np.empty(0)
    no_y = np.empty((0, m))
    ext = np.empty(2)
    saved = I[oreg]
    ri = region + 1
    I[oreg] = region
    h = dt
    for j in range(N):
        y = np.zeros(m)
        for col in range(o):
            for i in range(n2):
                y[n2 * (col + 1) + i] = basis[i, col]
        status, h = _k.integrate(P, I, y, j * dt, (j + 1) * dt, o, rtol, atol, h, dt,
                                 no_t, no_y, -1, ext, no_w, no_gap, 100000, counters)
        if status != 0:
            I[oreg] = saved
            return status
        for i in range(n2):
            c[ri, j, i] = y[i]
            for l in range(n2):
                acc = null[i, l]
                for col in range(o):
                    acc += y[n2 * (col + 1) + i] * basis[l, col]
                Phi[ri, j, i, l] = acc
    I[oreg] = saved
    return 0
