"""DOP853 with exact switching at the dead-zone boundaries: the compiled kernel's step
and driver.

Written in the subset of Python that numba compiles; :mod:`hbgear.timedomain.backend`
jits it after the modules it calls.  The method is Dormand and Prince's 8(5,3) pair
with its 7th-order dense output (Hairer, Norsett and Wanner, *Solving ODEs I*, II.5;
coefficients from ``scipy.integrate._ivp.dop853_coefficients``, copied in
:mod:`hbgear.timedomain._dop853_coefficients`), with the step control of
``scipy.integrate.DOP853``.

Switching.  Every dead zone is integrated with its region *frozen*
(``r = +1``: ``u - b``; ``r = 0``: ``0``; ``r = -1``: ``u + b``), so the vector field
inside a step is smooth and the method keeps its order.  After each accepted
step a cubic Hermite interpolant of ``u = w . q`` (from ``u`` and ``u' = w . q'``
at both ends) flags a boundary crossing, the dense output locates the crossing
instant by bracketing root finding, the state there is taken from the dense
output, the region switches and the integration restarts.  The vector field is
continuous across ``u = +-b``, so no saltation is needed for the variational
columns.  The friction's pieces switch at known instants, on which the steps end.

The kernel is split along its seams; this module holds the step (:func:`rk_step`,
:func:`error_norm`, :func:`dense_coefficients`), the complete field
(:func:`full_rhs`) and the driver (:func:`integrate`), and calls

- :mod:`hbgear.timedomain._kernel_layout`: the packed system's layout (``I_*``),
  element kinds (``KIND_*``) and flags;
- :mod:`hbgear.timedomain._kernel_rhs`: the field with the regions frozen, the friction;
- :mod:`hbgear.timedomain._kernel_sensitivity`: the parameter sensitivity ``dF/dp``;
- :mod:`hbgear.timedomain._kernel_dense`: the dense output and the Hermite tests;
- :mod:`hbgear.timedomain._kernel_events`: the regions and the crossing location.

Their names (the layout, the kinds, the functions) are also this module's: the backend
rebinds the functions to their jitted versions (:func:`hbgear.timedomain.backend.kernel`).
"""
import math

import numpy as np

from . import _dop853_coefficients as _coef
from . import _kernel_dense as _dense
from . import _kernel_events as _ev
from . import _kernel_rhs as _rhs
from . import _kernel_sensitivity as _sens
# the names of the kernel's other modules, re-exported (the integrator's callers, the
# scipy path and the tests read them here)
from ._kernel_dense import (_dense_comp, dense_dot, dense_eval, hermite,  # noqa: F401
                            hermite_extremum_thetas)
from ._kernel_events import (EDGE_TOL, LOCATE_GEOMETRIC, LOCATE_SAMPLES,  # noqa: F401
                             ROOT_ITER, _extremum, _first_exit, _locate, _region_bounds,
                             initial_regions)
from ._kernel_layout import (DSKIP_ELEMENTS, DSKIP_LINEAR, FR_SCRATCH, I_DOMEGA,  # noqa: F401
                             I_DSKIP, I_ESW, I_FORD, I_FRIC, I_HEADER, I_KINDS, I_L, I_LM,
                             I_MORD, I_N, I_NE, I_NF, I_NS, I_OA, I_OACC, I_OB, I_ODP,
                             I_OFC, I_OFMEAN, I_OFS, I_OGAP, I_OMC, I_OMEGA, I_OMMEAN,
                             I_OMS, I_OW, I_OWORK, I_REG, I_SENS, I_UNIT, KIND_CUBIC,
                             KIND_DEADZONE, KIND_LINEAR, KIND_UNILATERAL)
from ._kernel_rhs import (BREAK_TOL, friction_layout, friction_omega_term,  # noqa: F401
                          friction_piece, friction_rhs, rhs)
from ._kernel_sensitivity import (_phase_sensitivity, friction_sensitivity,  # noqa: F401
                                  sensitivity_rhs)

N_STAGES = _coef.N_STAGES                      # 12 stages of the 8th-order step
RK_A = np.ascontiguousarray(_coef.A[:N_STAGES, :N_STAGES])
RK_B = np.ascontiguousarray(_coef.B)
RK_C = np.ascontiguousarray(_coef.C[:N_STAGES])
RK_E3 = np.ascontiguousarray(_coef.E3)
RK_E5 = np.ascontiguousarray(_coef.E5)
RK_D = np.ascontiguousarray(_coef.D)
RK_A_EXTRA = np.ascontiguousarray(_coef.A[N_STAGES + 1:])
RK_C_EXTRA = np.ascontiguousarray(_coef.C[N_STAGES + 1:])
N_EXTENDED = _coef.N_STAGES_EXTENDED           # 16 with the dense-output stages
INTERP_POWER = _coef.INTERPOLATOR_POWER        # 7

SAFETY = 0.9          # step-size safety factor (as scipy's DOP853)
MIN_FACTOR = 0.2      # largest decrease of the step in one rejection
MAX_FACTOR = 10.0     # largest increase after an accepted step
ERROR_EXPONENT = -1.0 / 8.0   # 1 / (error estimator order + 1)

STATUS_OK = 0
STATUS_MAX_STEPS = 1
STATUS_STEP_TOO_SMALL = 2
STATUS_NONFINITE = 3
STATUS_CHATTER = 4
MAX_ZERO_EVENTS = 8    # consecutive switches without progress in time: Zeno chattering


def full_rhs(t, y, out, P, I, ncol, sens=False, fric=False):
    """``rhs``, plus the friction when ``fric``
    (:func:`hbgear.timedomain._kernel_rhs.friction_rhs`), plus the sensitivity column when
    ``sens`` (:func:`hbgear.timedomain._kernel_sensitivity.sensitivity_rhs`).  ``sens`` is
    a trailing argument with a default so that numba compiles the callers that omit it
    with a literal ``False``: the plain path carries no trace of the sensitivity."""
    _rhs.rhs(t, y, out, P, I, ncol)
    if fric:
        _rhs.friction_rhs(t, y, out, P, I, ncol)
    if sens:
        sc = I[I_SENS] - 1
        if sc >= 0 and sc < ncol:
            _sens.sensitivity_rhs(t, y, out, P, I, 2 * I[I_N] * (sc + 1))


def rk_step(t, y, f, h, K, ynew, P, I, ncol, tmp, sens=False, fric=False):
    """One DOP853 step from ``(t, y)`` with ``f = F(t, y)``; fills ``K`` (its row
    ``N_STAGES`` is ``F(t + h, ynew)``) and ``ynew``.  Loops run over the stage
    outside and the component inside (contiguous), skipping zero coefficients."""
    m = y.shape[0]
    for i in range(m):
        K[0, i] = f[i]
    for s in range(1, N_STAGES):
        for i in range(m):
            tmp[i] = y[i]
        for j in range(s):
            a = RK_A[s, j] * h
            if a != 0.0:
                for i in range(m):
                    tmp[i] += a * K[j, i]
        full_rhs(t + RK_C[s] * h, tmp, K[s], P, I, ncol, sens, fric)
    for i in range(m):
        ynew[i] = y[i]
    for j in range(N_STAGES):
        bj = RK_B[j] * h
        if bj != 0.0:
            for i in range(m):
                ynew[i] += bj * K[j, i]
    full_rhs(t + h, ynew, K[N_STAGES], P, I, ncol, sens, fric)


def error_norm(y, ynew, K, h, rtol, atol, work, m):
    """scipy's DOP853 error norm of the last step over the first ``m`` components (the
    state: tangent columns follow the state's steps, see :func:`integrate`); ``work``
    is scratch, shape (2, >= m)."""
    for i in range(m):
        work[0, i] = 0.0
        work[1, i] = 0.0
    for j in range(N_STAGES + 1):
        c5 = RK_E5[j]
        c3 = RK_E3[j]
        for i in range(m):
            work[0, i] += c5 * K[j, i]
            work[1, i] += c3 * K[j, i]
    e5 = 0.0
    e3 = 0.0
    for i in range(m):
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        e5 += (work[0, i] / sc) ** 2
        e3 += (work[1, i] / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * m)


def dense_coefficients(t, y, ynew, h, K, Fd, P, I, ncol, tmp, sens=False, fric=False):
    """The 7 polynomial coefficients of the dense output of the last step."""
    m = y.shape[0]
    for s in range(N_STAGES + 1, N_EXTENDED):
        for i in range(m):
            acc = 0.0
            for j in range(s):
                acc += RK_A_EXTRA[s - N_STAGES - 1, j] * K[j, i]
            tmp[i] = y[i] + h * acc
        full_rhs(t + RK_C_EXTRA[s - N_STAGES - 1] * h, tmp, K[s], P, I, ncol, sens, fric)
    for i in range(m):
        dy = ynew[i] - y[i]
        Fd[0, i] = dy
        Fd[1, i] = h * K[0, i] - dy
        Fd[2, i] = 2.0 * dy - h * (K[N_STAGES, i] + K[0, i])
        for r in range(INTERP_POWER - 3):
            acc = 0.0
            for j in range(N_EXTENDED):
                acc += RK_D[r, j] * K[j, i]
            Fd[3 + r, i] = h * acc



def _friction_omega_jump(t, y, K, f, P, I, ncol):
    """Add ``(F+ - F-) t / Omega`` to the ``Omega``-sensitivity column at a friction
    switching instant ``t = (c + phi) 2 pi / Omega`` (``dt/dOmega = -t / Omega``).
    ``K[N_STAGES]`` holds ``F-`` (the field at the end of the step, old piece)."""
    n = I[I_N]
    sc = I[I_SENS] - 1
    if sc < 0 or sc >= ncol:
        return
    full_rhs(t, y, f, P, I, ncol, False, True)
    base = 2 * n * (sc + 1)
    omega = P[I[I_OMEGA]]
    for i in range(n, 2 * n):
        y[base + i] += (f[i] - K[N_STAGES, i]) * t / omega


def integrate(P, I, y, t0, t1, ncol, rtol, atol, h, hmax, t_out, y_out,
              obs, ext, sw_w, sw_gap, max_steps, counters, sens=False, fric=False):
    """Integrate ``y`` (in place) from ``t0`` to ``t1``, switching regions exactly.

    Parameters
    ----------
    y : ndarray, shape (m,)
        State (and tangent columns), overwritten with the state at ``t1``.
    P, I : ndarray
        The packed system (:func:`hbgear.timedomain.backend.pack`); the current
        region of each switching surface lives in ``I`` and is updated in place.
    h : float
        Proposed first step.
    t_out : ndarray, shape (k,)
        Increasing output instants in ``[t0, t1]``; ``y_out[k]`` receives the state.
    obs : int
        Index of the observed coordinate (``lam``); its extremes go to ``ext``.
        ``obs < 0`` disables the tracking.
    ext : ndarray, shape (2,)
        Running ``[min, max]`` of ``q[obs]``, updated in place.
    counters : ndarray of int64, shape (3,)
        ``[steps, rejected, events]``, incremented.
    sens : bool
        Integrate the sensitivity column of ``I[I_SENS]`` (see :func:`full_rhs`).
    fric : bool
        The model has friction (``I[I_FRIC] > 0``): add it, and stop at its
        switching instants. Like ``sens``, a trailing default: the callers that
        omit it compile without any of the friction code.

    Returns
    -------
    status : int
    h : float
        The step proposed for the next call.
    """
    m = y.shape[0]
    n = I[I_N]
    ns = sw_w.shape[0]
    oreg = I[I_REG]
    K = np.empty((N_EXTENDED, m))
    Fd = np.empty((INTERP_POWER, m))
    ynew = np.empty(m)
    tmp = np.empty(m)
    f = np.empty(m)
    work = np.empty(4)
    ework = np.empty((2, 2 * n))
    th = np.empty(1)
    t = t0
    iout = 0
    while iout < t_out.shape[0] and t_out[iout] <= t0:
        for i in range(m):
            y_out[iout, i] = y[i]
        iout += 1
    if obs >= 0:
        ext[0] = min(ext[0], y[obs])
        ext[1] = max(ext[1], y[obs])
    t_brk = np.inf
    if fric:
        t_brk = _rhs.friction_piece(t, P, I)
    full_rhs(t, y, f, P, I, ncol, sens, fric)
    steps = 0
    zero_events = 0
    # last accepted step in each region of each switch: after a switch the
    # step restarts from what worked there before (free flight takes steps
    # about 1.6 times longer than contact, and reusing them is a rejection).
    h_region = np.zeros(3 * max(ns, 1))
    while t < t1:
        if steps >= max_steps:
            return STATUS_MAX_STEPS, h
        hmin = 10.0 * (np.nextafter(t, np.inf) - t)
        h = min(h, hmax)
        h_prop = h
        rejected = False
        while True:
            if h < hmin:
                return STATUS_STEP_TOO_SMALL, h
            t_stop = min(t1, t_brk)
            last = t + h >= t_stop
            if last:
                h = t_stop - t
            rk_step(t, y, f, h, K, ynew, P, I, ncol, tmp, sens, fric)
            err = error_norm(y, ynew, K, h, rtol, atol, ework, 2 * n)
            if not math.isfinite(err):
                return STATUS_NONFINITE, h
            if err < 1.0:
                factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_next = h * factor
                break
            h *= max(MIN_FACTOR, SAFETY * err ** ERROR_EXPONENT)
            rejected = True
            counters[1] += 1
        steps += 1
        counters[0] += 1
        for s in range(ns):
            h_region[3 * s + I[oreg + s] + 1] = h
        # Earliest exit of a switching variable from its frozen region.
        theta_e = 2.0
        s_e = -1
        new_r = 0
        dense_ready = False
        for s in range(ns):
            u0 = 0.0
            u1 = 0.0
            du0 = 0.0
            du1 = 0.0
            for j in range(n):
                u0 += sw_w[s, j] * y[j]
                u1 += sw_w[s, j] * ynew[j]
                du0 += sw_w[s, j] * y[n + j]
                du1 += sw_w[s, j] * ynew[n + j]
            lo, hi = _ev._region_bounds(I[oreg + s], sw_gap[s])
            tol = EDGE_TOL * (1.0 + abs(sw_gap[s]))
            cand = _ev._first_exit(u0, u1, h * du0, h * du1, lo, hi, tol, work)
            if cand < 0.0:
                continue
            if not dense_ready:
                dense_coefficients(t, y, ynew, h, K, Fd, P, I, ncol, tmp, sens, fric)
                dense_ready = True
            # which boundary: the one the cubic violates at cand
            v = _dense.hermite(cand, u0, u1, h * du0, h * du1)
            if v > hi:
                level, sign_in = hi, -1.0
            else:
                level, sign_in = lo, 1.0
            root = _ev._locate(y, Fd, sw_w[s], n, level, cand, sign_in, tol)
            if root >= 0.0 and root < theta_e:
                theta_e = root
                s_e = s
                if I[oreg + s] != 0:
                    new_r = 0
                else:
                    new_r = 1 if sign_in < 0 else -1
        theta_end = theta_e if s_e >= 0 else 1.0
        t_end = t + theta_end * h if (s_e >= 0 or not last) else t_stop
        oacc = I[I_OACC]
        for s in range(ns):
            P[oacc + 3 * s + I[oreg + s] + 1] += t_end - t
        # outputs inside the (possibly shortened) step
        while iout < t_out.shape[0] and t_out[iout] <= t_end:
            if t_out[iout] == t_end and s_e < 0:
                for i in range(m):
                    y_out[iout, i] = ynew[i]
            else:
                if not dense_ready:
                    dense_coefficients(t, y, ynew, h, K, Fd, P, I, ncol, tmp, sens, fric)
                    dense_ready = True
                _dense.dense_eval((t_out[iout] - t) / h, y, Fd, tmp)
                for i in range(m):
                    y_out[iout, i] = tmp[i]
            iout += 1
        if obs >= 0:
            v0 = y[n + obs]
            if s_e >= 0:
                if not dense_ready:
                    dense_coefficients(t, y, ynew, h, K, Fd, P, I, ncol, tmp, sens, fric)
                    dense_ready = True
                v1 = _dense._dense_comp(theta_end, y, Fd, n + obs)
            else:
                v1 = ynew[n + obs]
            if (v0 > 0.0) != (v1 > 0.0) and v0 != 0.0:
                if not dense_ready:
                    dense_coefficients(t, y, ynew, h, K, Fd, P, I, ncol, tmp, sens, fric)
                    dense_ready = True
                lam_x = _ev._extremum(y, Fd, obs, n, th)
                if th[0] <= theta_end:
                    ext[0] = min(ext[0], lam_x)
                    ext[1] = max(ext[1], lam_x)
        if s_e >= 0:
            _dense.dense_eval(theta_e, y, Fd, tmp)
            for i in range(m):
                y[i] = tmp[i]
            I[oreg + s_e] = new_r
            if theta_e == 0.0:
                zero_events += 1
                if zero_events > MAX_ZERO_EVENTS:
                    return STATUS_CHATTER, h
            else:
                zero_events = 0
            counters[2] += 1
            t = t_end
            h = max(h_next, hmin * 2)
            h_known = h_region[3 * s_e + new_r + 1]
            if h_known > 0.0:
                h = max(min(h, h_known), hmin * 2)
        else:
            for i in range(m):
                y[i] = ynew[i]
            t = t_end
            h = h_next
            if fric and last and t_stop == t_brk:
                # on a friction switching instant: next piece (and the Omega jump)
                t_brk = _rhs.friction_piece(t, P, I)
                if sens and I[I_DOMEGA] != 0:
                    _friction_omega_jump(t, y, K, f, P, I, ncol)
        if obs >= 0:
            ext[0] = min(ext[0], y[obs])
            ext[1] = max(ext[1], y[obs])
        full_rhs(t, y, f, P, I, ncol, sens, fric)
    return STATUS_OK, max(h, h_prop) if steps > 0 else h
