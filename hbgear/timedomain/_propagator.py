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
Hermite test sees ``lam`` leave its region are switching steps (below); those in
which it sees an extremum of ``lam`` when extremes are tracked are integrated by the
switching kernel, so the switching instants and the extremes stay exact.

Tangent columns (the variational equations ``Y' = A_r(t) Y``, for a
monodromy matrix or a Lyapunov exponent) ride along: inside a region their
step is ``Y_{k+1} = Phi_r^{(j)} Y_k``, the same propagator without the
affine part, and the switching steps carry them too.  The
vector field is continuous across the switching surface, so no jump is
needed.  (A parameter-sensitivity column is not affine-invariant in this way
and stays on the kernel path.)

Switching steps on the propagators.  Inside a grid step the flow of a region is an
analytic function of the time offset ``s``: ``x(t_j + s) = Phi_r^{(j)}(s) x_j + c_r^{(j)}(s)``.
The build also keeps ``Phi`` and ``c`` at the ``DENSE_DEGREE + 1`` Chebyshev-Lobatto
points of the step, so that the polynomial through them (barycentric Lagrange
interpolation) gives the flow at any ``s``, to the build's tolerance (each region's
interpolation error is measured at check points between the nodes when it is built;
a region above ``DENSE_FIT_TOL`` keeps the kernel).  A switching step is then exact
algebra (:func:`dense_step`): the switching variable ``u(s) = w . q(s)`` of the region is a
polynomial whose first exit is located by sampling and the Illinois method; the state
and tangent columns there follow from the interpolated ``Phi``, ``c``; the next
region's trajectory through that state starts from the *virtual* state ``x~`` at
``t_j`` with ``Phi_r'(s) x~ + c_r'(s) = x(s)`` (one linear solve, the flow maps being
invertible), which is followed to the next exit or to the end of the step.  Steps the
algebra cannot settle (a trajectory leaving its region at once after a switch, more
than ``MAX_DENSE_SWITCHES`` switches, a region not built or not well interpolated, or an
extremum of ``lam`` to be tracked) go to the switching kernel as before.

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

DENSE_DEGREE = 10      # degree of the flow's interpolant in a grid step: on the 7-DOF gear its
                       # error is 1-4e-13 at Omega >= 0.7 (the build's own accuracy), 5e-11 at
                       # Omega = 0.3, where a step spans |lambda| dt ~ 1.3
DENSE_NODES = 0.5 * (1.0 - np.cos(np.pi * np.arange(DENSE_DEGREE + 1) / DENSE_DEGREE))
DENSE_WEIGHTS = (-1.0) ** np.arange(DENSE_DEGREE + 1) * np.where(
    (np.arange(DENSE_DEGREE + 1) % DENSE_DEGREE) == 0, 0.5, 1.0)   # barycentric weights
# the fit is checked halfway between the first, a middle and the last pair of nodes
_CHECKS = 0.5 * (DENSE_NODES[[0, DENSE_DEGREE // 2, DENSE_DEGREE - 1]]
                 + DENSE_NODES[[1, DENSE_DEGREE // 2 + 1, DENSE_DEGREE]])
BUILD_SAMPLES = np.sort(np.concatenate([DENSE_NODES[1:-1], _CHECKS]))   # the build's outputs
BUILD_NODE_INDEX = np.searchsorted(BUILD_SAMPLES, DENSE_NODES[1:-1])
BUILD_CHECK_INDEX = np.searchsorted(BUILD_SAMPLES, _CHECKS)
CHECK_THETAS = BUILD_SAMPLES[BUILD_CHECK_INDEX]
# node values -> Chebyshev coefficients in x = 2 theta - 1 (the nodes are x_q = -cos(pi q / d)),
# for the Clenshaw evaluation of the switching variable
_K = np.arange(DENSE_DEGREE + 1)
CHEB = ((2.0 / DENSE_DEGREE) * (-1.0) ** _K[:, None]
        * np.cos(np.pi * np.outer(_K, _K) / DENSE_DEGREE))
CHEB[:, [0, DENSE_DEGREE]] *= 0.5
CHEB[[0, DENSE_DEGREE], :] *= 0.5
DENSE_FIT_TOL = 1e-10  # largest relative interpolation error of a region that switches on it
DENSE_SEARCH = 16      # samples of u(s) over a step that find its first exit (T / 256 apart,
                       # finer than the switching kernel's cubic test on its own steps)
MAX_DENSE_SWITCHES = 4  # switches of one grid step settled by the algebra (more: the kernel)
ROOT_TOL = 1e-15       # bracket width (in units of the step) of a located crossing
NEED_REGION = -10      # dense_step's code for a switch into a region not built (minus r + 1)
BUILD_AFTER_MISSES = 16  # such switches (left to the kernel) after which that region is built


def lagrange(theta, out):
    """The Lagrange basis of the nodes ``DENSE_NODES`` at ``theta`` (barycentric form)."""
    d1 = DENSE_NODES.shape[0]
    for q in range(d1):
        if theta == DENSE_NODES[q]:
            for k in range(d1):
                out[k] = 0.0
            out[q] = 1.0
            return
    total = 0.0
    for q in range(d1):
        v = DENSE_WEIGHTS[q] / (theta - DENSE_NODES[q])
        out[q] = v
        total += v
    for q in range(d1):
        out[q] /= total


def _interpolate(theta, a):
    """The Chebyshev series ``sum_k a_k T_k(2 theta - 1)`` (Clenshaw)."""
    x2 = 2.0 * (2.0 * theta - 1.0)
    b1 = 0.0
    b2 = 0.0
    for k in range(a.shape[0] - 1, 0, -1):
        b1, b2 = a[k] + x2 * b1 - b2, b1
    return a[0] + 0.5 * x2 * b1 - b2


def dense_exit(um, theta0, lo, hi, tol, sign):
    """First ``theta`` in ``(theta0, 1]`` where the interpolant with the Chebyshev
    coefficients ``um`` leaves ``[lo - tol, hi + tol]`` (sampled at ``DENSE_SEARCH`` points, then
    the Illinois method between the last sample inside and the first outside); ``sign[0]``
    gets -1 for an exit through ``hi``, +1 through ``lo``.  Returns -1 when it stays
    inside, -2 when the exit cannot be bracketed (no sample strictly inside before it:
    a trajectory leaving at once)."""
    a = theta0
    for i in range(1, DENSE_SEARCH + 1):
        th = i / DENSE_SEARCH
        if th <= theta0:
            continue
        v = _interpolate(th, um)
        if v <= hi + tol and v >= lo - tol:
            a = th
            continue
        if v > hi:
            level, sign_in = hi, -1.0
        else:
            level, sign_in = lo, 1.0
        fa = (_interpolate(a, um) - level) * sign_in
        if fa <= tol:
            return -2.0
        b, fb = th, (v - level) * sign_in
        side = 0
        for _ in range(_ev.ROOT_ITER):
            cc = (a * fb - b * fa) / (fb - fa)
            fc = (_interpolate(cc, um) - level) * sign_in
            a, fa, b, fb, side = _ev.illinois_update(a, fa, b, fb, cc, fc, side)
            if b - a < ROOT_TOL or fc == 0.0:
                break
        sign[0] = sign_in
        return b
    return -1.0


def _flow_at(D, Dc, ri, j, lag, F, cv, n2):
    """``F = Phi_r(theta)``, ``cv = c_r(theta)`` from the node values and the basis ``lag``
    (``D`` with its matrices flattened, shape (3, N, nodes, 4 n^2); ``F`` likewise)."""
    w = lag[0]
    Dq = D[ri, j, 0]
    cq = Dc[ri, j, 0]
    for e in range(n2 * n2):
        F[e] = w * Dq[e]
    for i in range(n2):
        cv[i] = w * cq[i]
    for q in range(1, lag.shape[0]):
        w = lag[q]
        if w == 0.0:
            continue
        Dq = D[ri, j, q]
        cq = Dc[ri, j, q]
        for e in range(n2 * n2):
            F[e] += w * Dq[e]
        for i in range(n2):
            cv[i] += w * cq[i]


def solve_in_place(A, B):
    """``B <- A^-1 B`` by Gaussian elimination with partial pivoting (``A`` is destroyed);
    False if ``A`` is singular."""
    n = A.shape[0]
    k = B.shape[1]
    for col in range(n):
        p = col
        big = abs(A[col, col])
        for i in range(col + 1, n):
            if abs(A[i, col]) > big:
                p, big = i, abs(A[i, col])
        if big == 0.0:
            return False
        if p != col:
            for l in range(n):
                A[p, l], A[col, l] = A[col, l], A[p, l]
            for l in range(k):
                B[p, l], B[col, l] = B[col, l], B[p, l]
        piv = A[col, col]
        for i in range(col + 1, n):
            f = A[i, col] / piv
            if f != 0.0:
                for l in range(col, n):
                    A[i, l] -= f * A[col, l]
                for l in range(k):
                    B[i, l] -= f * B[col, l]
    for col in range(n - 1, -1, -1):
        piv = A[col, col]
        for l in range(k):
            acc = B[col, l]
            for i in range(col + 1, n):
                acc -= A[col, i] * B[i, l]
            B[col, l] = acc / piv
    return True


def _affine(M, cv, xv, out, n2, ncol):
    """``out = M xv + cv`` for the state and ``M xv`` for each of the ``ncol`` tangent
    columns that follow it (the layout of ``y``)."""
    for col in range(ncol + 1):
        base = n2 * col
        for i in range(n2):
            acc = cv[i] if col == 0 else 0.0
            for l in range(n2):
                acc += M[i, l] * xv[base + l]
            out[base + i] = acc


def _assemble(D, Yn, basis, null, ri, j, assembled):
    """``D[ri, j, q] = Y(s_q) basis^T + null[q]`` from the build's raw outputs, once."""
    if assembled[ri, j] != 0:
        return
    n2 = D.shape[3]
    o = basis.shape[1]
    for q in range(D.shape[2]):
        row = Yn[ri, j, q]
        for i in range(n2):
            for l in range(n2):
                acc = null[q, i, l]
                for col in range(o):
                    acc += row[n2 * (col + 1) + i] * basis[l, col]
                D[ri, j, q, i, l] = acc
    assembled[ri, j] = 1


def dense_step(D, Dc, WD, WDc, Phi, c, y, j, r, gap, tol, ncol, dense_ok, have, dt, scratch,
               F, B, times, Yn, basis, null, assembled):
    """One grid step of ``y`` (state and ``ncol`` tangent columns, in place) from region
    ``r`` across its switches, by the interpolated flows (the module's docstring).

    ``scratch`` (5, >= m) and ``F`` (2n, 2n), ``B`` (2n, 1 + ncol), ``times`` (4,) are
    work arrays (``times[:3]`` gets the time spent in each region).  Returns the region at
    the end of the step and the number of switches as ``3 * switches + (region + 1)``, or
    -1 when the step is left to the kernel (``y`` untouched), or ``NEED_REGION - (r' + 1)``
    when it switches into a region ``r'`` whose propagators are not built (also left to
    the kernel, or to the build)."""
    n2 = F.shape[0]
    m = y.shape[0]
    d1 = DENSE_NODES.shape[0]
    Df = D.reshape((3, D.shape[1], d1, n2 * n2))
    Ff = F.reshape(n2 * n2)
    xv = scratch[0]
    xs = scratch[1]
    cv = scratch[2]
    um = scratch[3]
    lag = scratch[4]
    sign = times[3:4]
    for i in range(m):
        xv[i] = y[i]
    for i in range(3):
        times[i] = 0.0
    theta0 = 0.0
    nsw = 0
    while True:
        ri = r + 1
        for q in range(d1):
            acc = WDc[ri, j, q]
            for l in range(n2):
                acc += WD[ri, j, q, l] * xv[l]
            um[q] = acc
        lo, hi = _ev._region_bounds(r, gap)
        theta = dense_exit(um[:d1], theta0, lo, hi, tol, sign)
        if theta == -1.0:
            break
        if theta < 0.0 or nsw == MAX_DENSE_SWITCHES:
            return -1
        new_r = 0 if r != 0 else (1 if sign[0] < 0.0 else -1)
        if have[new_r + 1] == 0:
            return NEED_REGION - (new_r + 1)
        if dense_ok[new_r + 1] == 0:
            return -1
        # the state and the columns at the crossing, on the old region's flow
        _assemble(D, Yn, basis, null, ri, j, assembled)
        _assemble(D, Yn, basis, null, new_r + 1, j, assembled)
        lagrange(theta, lag[:d1])
        _flow_at(Df, Dc, ri, j, lag[:d1], Ff, cv, n2)
        _affine(F, cv, xv, xs, n2, ncol)
        times[ri] += (theta - theta0) * dt
        # the new region's virtual start: Phi_r'(theta) xv' = xs - c_r'(theta)
        _flow_at(Df, Dc, new_r + 1, j, lag[:d1], Ff, cv, n2)
        for col in range(ncol + 1):
            base = n2 * col
            for i in range(n2):
                B[i, col] = xs[base + i] - (cv[i] if col == 0 else 0.0)
        if not solve_in_place(F, B):
            return -1
        for col in range(ncol + 1):
            base = n2 * col
            for i in range(n2):
                xv[base + i] = B[i, col]
        r = new_r
        theta0 = theta
        nsw += 1
    ri = r + 1
    _affine(Phi[ri, j], c[ri, j], xv, xs, n2, ncol)
    for i in range(m):
        if not np.isfinite(xs[i]):     # (an unbounded motion: the kernel reports it)
            return -1
    for i in range(m):
        y[i] = xs[i]
    times[ri] += (1.0 - theta0) * dt
    return 3 * nsw + ri


def propagate(Phi, c, y, k0, nsteps, P, I, sw_w, sw_gap, rtol, atol, dt, hbox, out_index,
              y_out, obs, ext, counters, ncol, have, progress, D, Dc, WD, WDc, dense_ok, Yn,
              basis, null, assembled):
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
    progress : ndarray of int64, shape (3,)
        On ``STATUS_NEED_REGION``: ``progress[0]`` the steps done (``y`` is the state
        there, the outputs up to that step are written), ``progress[1]`` the region to
        build; build it and call again for the rest.  ``progress[2]`` counts the switches
        into regions not built that the kernel took (kept between calls): the
        ``BUILD_AFTER_MISSES``-th asks for the region's build.
    D, Dc, WD, WDc, Yn, basis, null, assembled : ndarray
        The flows at the nodes of every step (:func:`build`).
    dense_ok : ndarray of int64, shape (3,)
        Which regions' switching steps take :func:`dense_step` (the others, and
        every step while ``obs >= 0``, take the switching kernel).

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
    scratch = np.empty((5, max(m, DENSE_NODES.shape[0])))
    F = np.empty((n2, n2))
    B = np.empty((n2, ncol + 1))
    times = np.empty(4)
    oacc = I[_k.I_OACC]
    for step in range(nsteps):
        k = k0 + step
        j = k % N
        r = I[oreg]
        if have[r + 1] == 0:
            progress[0] = step
            progress[1] = r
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
            res = -1
            if obs < 0 and dense_ok[r + 1] != 0:
                res = dense_step(D, Dc, WD, WDc, Phi, c, y, j, r, sw_gap[0], tol, ncol,
                                 dense_ok, have, dt, scratch, F, B, times, Yn, basis, null,
                                 assembled)
                if res <= NEED_REGION:
                    progress[2] += 1
                    if progress[2] >= BUILD_AFTER_MISSES:
                        progress[0] = step
                        progress[1] = NEED_REGION - res - 1
                        return STATUS_NEED_REGION
                    res = -1
            if res >= 0:
                I[oreg] = res % 3 - 1
                for q in range(3):
                    P[oacc + q] += times[q]
                counters[2] += res // 3
                counters[3] += 1
            else:
                status, h = _k.integrate(P, I, y, k * dt, (k + 1) * dt, ncol, rtol, atol,
                                         hbox[0], hmax, no_t, no_y, obs, ext, sw_w, sw_gap,
                                         1000, counters)
                if status != 0:
                    return status
                hbox[0] = h
        else:
            P[oacc + r + 1] += dt      # the region times (one switching surface)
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


def build(P, I, N, dt, rtol, atol, counters, Phi, c, region, basis, null, Yn, Dc, WD, WDc,
          sw_w, fit, assembled):
    """Fill ``Phi[region + 1], c[region + 1]`` of :func:`propagate` (one switching surface),
    and the region's flows at the nodes of every step.

    The region is integrated frozen (no switching surfaces passed to the kernel) over
    each of the ``N`` grid steps, from zero (which gives ``c``) with ``o`` tangent
    columns started along the orthonormal columns of ``basis`` (shape (2n, o)); the step
    propagator is ``Phi = Y basis^T + null``.  With ``basis`` the identity and ``null``
    zero that is the plain ``2n``-column build.  Where every linearisation is ``A_0`` on
    a subspace ``N`` (the unobservable subspace of the elements, the same in every
    region), ``basis = Qo`` spans ``N``'s complement and ``null[q] = Qn e^{A_nn s_q} Qn^T``
    (shape (nodes, 2n, 2n), at the node offsets ``s_q = DENSE_NODES[q] dt``, the last
    one ``dt``) is the exact flow on ``N``
    (:class:`hbgear.hb.reduction.ObservableSplit`): 4 columns instead of 14 on the gear.

    The dense output at the interior nodes gives the raw outputs ``Yn[region + 1, j, q]``
    (shape (3, N, nodes, 2n (o + 1)): ``c`` and the ``o`` columns at ``s_q``; the
    matrices ``Phi(s_q)`` are assembled from them by :func:`dense_step` when a step
    first needs them, ``assembled[region + 1, j]``), ``Dc[...] = c(s_q)``
    (shape (3, N, nodes, 2n)), and ``WD``, ``WDc``, the Chebyshev coefficients (``CHEB``)
    of the switching variable ``w . q`` of ``Phi(s_q)`` and ``c(s_q)``.
    ``fit[region + 1]`` gets the largest relative error of the interpolant through the
    nodes against the dense output at ``CHECK_THETAS``.  Returns the kernel status.
    """
    n = I[_k.I_N]
    n2 = 2 * n
    o = basis.shape[1]
    m = n2 * (o + 1)
    d1 = DENSE_NODES.shape[0]
    oreg = I[_k.I_REG]
    no_w = np.empty((0, n))
    no_gap = np.empty(0)
    ns = BUILD_SAMPLES.shape[0]
    t_out = np.empty(ns)
    y_out = np.empty((ns, m))
    ext = np.empty(2)
    lag = np.empty(d1)
    wc = np.empty(d1)
    wd = np.empty((d1, n2))
    wy = np.empty(o)
    saved = I[oreg]
    ri = region + 1
    I[oreg] = region
    h = dt
    err = 0.0
    y0 = np.zeros(m)
    for col in range(o):
        for i in range(n2):
            y0[n2 * (col + 1) + i] = basis[i, col]
    for j in range(N):
        y = y0.copy()
        for s in range(ns):
            t_out[s] = (j + BUILD_SAMPLES[s]) * dt
        status, h = _k.integrate(P, I, y, j * dt, (j + 1) * dt, o, rtol, atol, h, dt,
                                 t_out, y_out, -1, ext, no_w, no_gap, 100000, counters)
        if status != 0:
            I[oreg] = saved
            return status
        for q in range(d1):
            # the node's raw outputs (the start, an interior output, the end), kept for
            # dense_step's assembly of Phi(s_q); c(s_q) and w . q(s_q) right away
            if q == 0:
                row = y0
            elif q == d1 - 1:
                row = y
            else:
                row = y_out[BUILD_NODE_INDEX[q - 1]]
            for i in range(m):
                Yn[ri, j, q, i] = row[i]
            acc = 0.0
            for i in range(n2):
                Dc[ri, j, q, i] = row[i]
            for i in range(n):
                acc += sw_w[0, i] * row[i]
            wc[q] = acc
            for col in range(o):
                acc = 0.0
                for i in range(n):
                    acc += sw_w[0, i] * row[n2 * (col + 1) + i]
                wy[col] = acc
            for l in range(n2):
                acc = 0.0
                for i in range(n):
                    acc += sw_w[0, i] * null[q, i, l]
                for col in range(o):
                    acc += wy[col] * basis[l, col]
                wd[q, l] = acc
        for i in range(n2):
            c[ri, j, i] = y[i]
            for l in range(n2):
                acc = null[d1 - 1, i, l]
                for col in range(o):
                    acc += y[n2 * (col + 1) + i] * basis[l, col]
                Phi[ri, j, i, l] = acc
        assembled[ri, j] = 0
        for k in range(d1):                # ... as Chebyshev coefficients
            acc = 0.0
            for q in range(d1):
                acc += CHEB[k, q] * wc[q]
            WDc[ri, j, k] = acc
            for l in range(n2):
                acc = 0.0
                for q in range(d1):
                    acc += CHEB[k, q] * wd[q, l]
                WD[ri, j, k, l] = acc
        # the interpolant of the raw outputs at the check points against the dense output
        for k in range(CHECK_THETAS.shape[0]):
            lagrange(CHECK_THETAS[k], lag)
            ref = y_out[BUILD_CHECK_INDEX[k]]
            for i in range(m):
                v = lag[0] * y0[i] + lag[d1 - 1] * y[i]
                for q in range(1, d1 - 1):
                    v += lag[q] * y_out[BUILD_NODE_INDEX[q - 1], i]
                e = abs(v - ref[i]) / (1.0 + abs(ref[i]))
                if e > err:
                    err = e
    fit[ri] = err
    I[oreg] = saved
    return 0
