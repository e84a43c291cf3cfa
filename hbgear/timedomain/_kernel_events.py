"""The DOP853 kernel's switching logic: the regions of the switching surfaces, and where
a step leaves its region.

A dead zone's surface (``gap > 0``) has regions -1, 0, +1, a one-sided contact's
(``gap < 0``) regions 0 and +1 (:func:`_region_bounds`).  After each accepted step the
cubic Hermite interpolant of ``u = w . q`` flags an exit from the frozen region
(:func:`_first_exit`), the dense output locates the crossing instant by bracketing
root finding (:func:`_locate`); :func:`_extremum` finds the extremes of an observed
coordinate inside a step.  The driver that switches the regions is
:func:`hbgear.timedomain._dop853.integrate`.

Written in the subset of Python that numba compiles; :mod:`hbgear.timedomain.backend`
jits it after :mod:`hbgear.timedomain._kernel_dense`, whose functions it calls.
"""
import numpy as np

from . import _kernel_dense as _dense

ROOT_ITER = 60        # bisection/secant iterations that locate a crossing
EDGE_TOL = 1e-12      # relative tolerance below which a boundary touch is no crossing
HERMITE_REACH = 0.15  # the Hermite cubic stays within this times |d0| + |d1| of the range of
                      # p0, p1 (its slope basis functions peak at 4/27 = 0.148 in magnitude)


def _region_bounds(r, gap):
    """The interval of ``u`` that region ``r`` is valid on.

    ``gap > 0``: a dead zone, regions -1, 0, +1 split at ``-gap`` and ``gap``.
    ``gap < 0``: a one-sided surface (a unilateral contact) at ``u = -gap``:
    region 0 below it, +1 above, no region -1.
    """
    if gap < 0.0:
        if r == 1:
            return -gap, np.inf
        return -np.inf, -gap
    if r == 1:
        return gap, np.inf
    if r == -1:
        return -np.inf, -gap
    return -gap, gap


def initial_regions(y, sw_w, sw_gap, reg):
    """Regions from the position (ties at the boundary go by the velocity)."""
    n = sw_w.shape[1]
    for s in range(sw_w.shape[0]):
        u = 0.0
        du = 0.0
        for j in range(n):
            u += sw_w[s, j] * y[j]
            du += sw_w[s, j] * y[n + j]
        b = sw_gap[s]
        if b < 0.0:                      # one-sided surface at u = -b
            reg[s] = 1 if (u > -b or (u == -b and du > 0)) else 0
        elif u > b or (u == b and du > 0):
            reg[s] = 1
        elif u < -b or (u == -b and du < 0):
            reg[s] = -1
        else:
            reg[s] = 0


def _first_exit(p0, p1, d0, d1, lo, hi, tol, work):
    """Earliest theta in (0, 1] where the Hermite cubic leaves [lo - tol, hi + tol]
    (checked at the interior extrema and the end); -1 if it stays inside.

    Most steps are far from the boundaries: the cubic's bound (``HERMITE_REACH``) settles
    them without its extrema."""
    reach = HERMITE_REACH * (abs(d0) + abs(d1)) + 1e-14 * (abs(p0) + abs(p1))
    if min(p0, p1) - reach >= lo - tol and max(p0, p1) + reach <= hi + tol:
        return -1.0
    cand = 2.0
    cnt = _dense.hermite_extremum_thetas(p0, p1, d0, d1, work)
    for k in range(cnt):
        v = _dense.hermite(work[k], p0, p1, d0, d1)
        if (v < lo - tol or v > hi + tol) and work[k] < cand:
            cand = work[k]
    if cand > 1.0 and (p1 < lo - tol or p1 > hi + tol):
        cand = 1.0
    return cand if cand <= 1.0 else -1.0


LOCATE_SAMPLES = 16   # dense samples that find where a trajectory starting on a boundary goes
LOCATE_GEOMETRIC = 26  # ... preceded by samples at theta = 2^-30 .. 2^-5 (see _locate)


def illinois_update(a, fa, b, fb, c, fc, side):
    """One step of the Illinois method on the bracket ``[a, b]`` (``g(a) > 0 >= g(b)``)
    with the new point ``c``, ``fc = g(c)``: the bracket, its values and the side kept
    last (an end kept twice has its value halved).  Returns ``(a, fa, b, fb, side)``."""
    if fc > 0.0:
        a, fa = c, fc
        if side == -1:
            fb *= 0.5
        side = -1
    else:
        b, fb = c, fc
        if side == 1:
            fa *= 0.5
        side = 1
    return a, fa, b, fb, side


def _locate(y, Fd, w, n, level, theta_out, sign_in, tol):
    """First root in (0, 1] of ``g = sign_in (w . q(theta) - level)`` where ``g``
    goes from inside (``> 0``) to outside, found by the Illinois method on the
    dense output.  ``theta_out`` is where the Hermite test saw the exit.

    A trajectory that starts on the boundary (``|g| <= tol``, just after a
    switch) is first followed inward; if it leaves at once the switch happens
    at ``theta = 0``.  Returns -1 when the dense output does not leave the region.
    """
    a = 0.0
    fa = (_dense.dense_dot(0.0, y, Fd, w, 0) - level) * sign_in
    if fa < -tol:
        return 0.0
    if fa <= tol:
        found = False
        for j in range(1 - LOCATE_GEOMETRIC, LOCATE_SAMPLES + 1):
            # geometric samples 2^-30 .. 2^-5 first, then uniform ones: a brief dip
            # inside (an orbit close to grazing) is seen however short it is
            th = j / LOCATE_SAMPLES if j > 0 else 2.0 ** (j - 5)
            g = (_dense.dense_dot(th, y, Fd, w, 0) - level) * sign_in
            if g > tol:
                a, fa = th, g
                found = True
                break
            if g < -tol:
                return 0.0
        if not found:
            return -1.0
    b = max(theta_out, a)
    fb = (_dense.dense_dot(b, y, Fd, w, 0) - level) * sign_in
    if fb > 0.0:
        b = 1.0
        fb = (_dense.dense_dot(1.0, y, Fd, w, 0) - level) * sign_in
        if fb > 0.0:
            return -1.0
    side = 0
    for _ in range(ROOT_ITER):
        c = (a * fb - b * fa) / (fb - fa)
        fc_ = (_dense.dense_dot(c, y, Fd, w, 0) - level) * sign_in
        a, fa, b, fb, side = illinois_update(a, fa, b, fb, c, fc_, side)
        if b - a < 1e-15 or fc_ == 0.0:
            break
    return b


def _extremum(y, Fd, obs, n, out_theta):
    """Root of the dense ``q'[obs]`` in (0, 1) (it changes sign over the step)."""
    a = 0.0
    b = 1.0
    va = _dense._dense_comp(0.0, y, Fd, n + obs)
    for _ in range(ROOT_ITER):
        c = 0.5 * (a + b)
        vc = _dense._dense_comp(c, y, Fd, n + obs)
        if (vc > 0) == (va > 0):
            a, va = c, vc
        else:
            b = c
        if b - a < 1e-13:
            break
    out_theta[0] = 0.5 * (a + b)
    return _dense._dense_comp(out_theta[0], y, Fd, obs)
