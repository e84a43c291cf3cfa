"""The sampled orbit behind the metrics (:mod:`hbgear.metrics`): the checks of the sample
arrays, and the piecewise cubic Hermite interpolant of ``(tau, lam, dlam)`` with its crossing
instants, the time it spends below a level and its refined extremes."""
from __future__ import annotations

import numbers

import numpy as np

# Root refinement stops when the Newton/bisection step in the local interval
# coordinate s in [0, 1] drops below this (~5 ulp of 1, i.e. ~1e-15 * h in tau).
ROOT_XTOL = 1e-15
# Iteration cap: bisection alone reaches ROOT_XTOL in ~50 halvings.
ROOT_MAXITER = 100

# ----------------------------------------------------------------- validation
def _scalar(name, value, rel=">"):
    """``float(value)``; ValueError unless finite and ``rel`` 0 (">", ">=" or None)."""
    v = float(value)
    if not np.isfinite(v) or (rel == ">" and v <= 0) or (rel == ">=" and v < 0):
        cond = f"{rel} 0 and finite" if rel else "finite"
        raise ValueError(f"{name} must be {cond}, got {value!r}")
    return v


def _finite_array(name, x, shape=None):
    """Return ``x`` as a float array; raise ValueError on wrong shape or non-finite."""
    a = np.asarray(x, dtype=float)
    if shape is not None and a.shape != shape:
        raise ValueError(f"{name} must have shape {shape} like tau, got {a.shape}")
    if not np.isfinite(a).all():
        bad = np.flatnonzero(~np.isfinite(a))
        raise ValueError(f"{name} must be finite; {name}[{bad[0]}] = {a.flat[bad[0]]}")
    return a


def _samples(tau, lam, dlam, ndim=1):
    """Validate and return the sample arrays, each of shape (N,), N >= 3 (or (m, N) with
    ``ndim=2``: one orbit per row)."""
    t = np.asarray(tau, dtype=float)
    if t.ndim != ndim or t.shape[-1] < 3:
        want = "1-D with N >= 3 samples" if ndim == 1 else "of shape (m, N) with N >= 3"
        raise ValueError(f"tau must be {want}, got shape {t.shape}")
    t = _finite_array("tau", t)
    if not (t[..., 1:] > t[..., :-1]).all():
        *row, i = np.argwhere(t[..., 1:] <= t[..., :-1])[0].tolist()
        at, before = tuple(row + [i + 1]), tuple(row + [i])
        raise ValueError(f"tau must be strictly increasing; tau[{', '.join(map(str, at))}] = "
                         f"{t[at]} <= tau[{', '.join(map(str, before))}] = {t[before]}")
    return t, _finite_array("lam", lam, t.shape), _finite_array("dlam", dlam, t.shape)


def _grazing_tol(value):
    g = float(value)
    if not (0.0 <= g < 1.0):  # >= 1 would make the two grazing bands overlap
        raise ValueError(f"grazing_tol must be in [0, 1), got {value!r}")
    return g


def _period(value):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ValueError(f"period must be an integer >= 1, got {value!r}")
    return int(value)


# ------------------------------------------------------- Hermite interpolant
def _hermite(tau, lam, dlam, level=0.0):
    """Steps ``h`` (N-1,) and power-basis coefficients ``c`` (4, N-1) of

    .. math:: g_i(s) = p_i(s) - \\text{level} = c_0 + c_1 s + c_2 s^2 + c_3 s^3,
       \\quad s = (\\tau - \\tau_i)/h_i \\in [0, 1],

    :math:`p_i` the cubic Hermite interpolant of lam, dlam on interval i.
    """
    h = np.diff(tau)
    y0, y1 = lam[:-1] - level, lam[1:] - level
    d0, d1 = h * dlam[:-1], h * dlam[1:]
    c = np.array([y0, d0, 3 * (y1 - y0) - 2 * d0 - d1, 2 * (y0 - y1) + d0 + d1])
    return h, c


def _cubic(c, s):
    return c[0] + s * (c[1] + s * (c[2] + s * c[3]))


def _dcubic(c, s):
    return c[1] + s * (2 * c[2] + s * 3 * c[3])


def _critical_points(c):
    """Zeros of :math:`g'(s)` inside (0, 1); shape (2, M), NaN where absent."""
    qa, qb, qc = 3 * c[3], 2 * c[2], c[1]
    with np.errstate(all="ignore"):
        disc = qb * qb - 4 * qa * qc
        q = -0.5 * (qb + np.where(qb >= 0, 1.0, -1.0) * np.sqrt(disc))
        r = np.array([q / qa, qc / q])  # numerically stable pair of roots
        r[:, disc < 0] = np.nan
        r[~((r > 0) & (r < 1))] = np.nan
    return r


def _monotone_pieces(c):
    """Interval index and ends ``sa, sb`` (shapes (3M,)) of the monotone pieces
    of each interval; a missing critical point gives a zero-length piece at s=1."""
    m = c.shape[1]
    bp = np.column_stack([np.zeros(m), np.nan_to_num(_critical_points(c).T, nan=1.0),
                          np.ones(m)])
    bp.sort(axis=1)
    return np.repeat(np.arange(m), 3), bp[:, :3].ravel(), bp[:, 1:].ravel()


def _bracketed_root(c, lo, hi, neg_lo):
    """Root of monotone cubics ``c`` (4, K) bracketed by ``lo, hi`` (K,), with
    ``neg_lo`` (K,) the side of ``lo``: Newton, bisecting whenever a Newton step
    leaves the bracket."""
    x = 0.5 * (lo + hi)
    for _ in range(ROOT_MAXITER):
        g, dg = _cubic(c, x), _dcubic(c, x)
        below = (g < 0) == neg_lo
        lo, hi = np.where(below, x, lo), np.where(below, hi, x)
        with np.errstate(all="ignore"):
            xn = x - g / dg
        bad = ~((xn > lo) & (xn < hi))
        xn[bad] = 0.5 * (lo[bad] + hi[bad])
        done = (np.abs(xn - x) <= ROOT_XTOL) | (g == 0)
        x = np.where(g == 0, x, xn)
        if done.all():
            break
    return x


def _straddling(c):
    """Intervals whose cubic may reach 0, and those certainly below it (shapes (M,)).

    On ``s in [0, 1]`` the cubic lies in the convex hull of its Bernstein
    control points ``y0, y0 + d0/3, y1 - d1/3, y1``, so an interval whose
    control points are all of one sign has no crossing.
    """
    y0 = c[0]
    y1 = c[0] + c[1] + c[2] + c[3]
    d1 = c[1] + 2 * c[2] + 3 * c[3]
    ctrl = np.array([y0, y0 + c[1] / 3, y1 - d1 / 3, y1])
    lo, hi = ctrl.min(axis=0), ctrl.max(axis=0)
    return (lo <= 0) & (hi >= 0), hi < 0


def _pieces_at(tau, lam, dlam, level):
    """Monotone pieces, whether their ends are below ``level``, and crossing roots,
    of the intervals that may cross ``level`` (:func:`_straddling`); also the total
    length of the intervals wholly below it.

    Interval ends use the samples themselves, so adjacent intervals agree on
    the side of a shared sample even when it sits exactly on ``level``.
    """
    h, c = _hermite(tau, lam, dlam, level)
    near, below = _straddling(c)
    below_length = float(np.sum(h[below]))
    sel = np.flatnonzero(near)
    if sel.size == 0:
        e = np.zeros(0)
        return e, np.zeros(0, dtype=int), e, e, e.astype(bool), e.astype(bool), e, below_length
    h, c = h[sel], c[:, sel]
    idx, sa, sb = _monotone_pieces(c)
    ci = c[:, idx]
    end = lam[1:][sel][idx] - level
    neg_a = np.where(sa == 0, ci[0], _cubic(ci, sa)) < 0
    neg_b = np.where(sb == 1, end, _cubic(ci, sb)) < 0
    cross = neg_a != neg_b
    root = np.full(sa.shape, np.nan)
    if np.any(cross):
        root[cross] = _bracketed_root(ci[:, cross], sa[cross], sb[cross], neg_a[cross])
    return h[idx], sel[idx], sa, sb, neg_a, neg_b, root, below_length


def _time_below(tau, lam, dlam, level):
    h, _, sa, sb, neg_a, neg_b, root, below_length = _pieces_at(tau, lam, dlam, level)
    length = np.where(neg_a & neg_b, sb - sa, 0.0)
    length = np.where(neg_a & ~neg_b, root - sa, length)
    length = np.where(~neg_a & neg_b, sb - root, length)
    return below_length + float(np.sum(h * length))


def crossing_times(tau, lam, dlam, level):
    """All instants where the Hermite interpolant of lam crosses ``level``.

    Parameters
    ----------
    tau, lam, dlam : array_like, shape (N,), N >= 3
        Strictly increasing times; samples of :math:`\\lambda`, :math:`\\lambda'`.
    level : float

    Returns
    -------
    numpy.ndarray, shape (K,)
        Sorted crossing instants: boundary points of the set
        :math:`\\{\\lambda < \\text{level}\\}`. Two crossings inside one sample
        interval (interior extremum beyond the level) are both found. A
        tangency from below touching ``level`` exactly gives a repeated instant.
    """
    tau, lam, dlam = _samples(tau, lam, dlam)
    h, idx, _, _, _, _, root, _ = _pieces_at(tau, lam, dlam, _scalar("level", level, None))
    ok = np.isfinite(root)
    return np.sort(tau[idx[ok]] + h[ok] * root[ok])


def time_below(tau, lam, dlam, level):
    """Total time with :math:`\\lambda < \\text{level}` on ``[tau[0], tau[-1]]``.

    .. math:: \\sum_i h_i \\, |\\{s \\in [0,1] : p_i(s) < \\text{level}\\}|

    from the interpolated crossing instants (not by counting samples);
    parameters as in :func:`crossing_times`.
    """
    tau, lam, dlam = _samples(tau, lam, dlam)
    return _time_below(tau, lam, dlam, _scalar("level", level, None))


def time_inside(tau, lam, dlam, b):
    """Total time with :math:`|\\lambda| < b` (teeth separated).

    .. math:: t(|\\lambda| < b) = t(\\lambda < b) - t(\\lambda < -b)

    Parameters as in :func:`crossing_times`; ``b`` > 0 is the half-backlash.
    """
    tau, lam, dlam = _samples(tau, lam, dlam)
    b = _scalar("b", b)
    return max(0.0, _time_below(tau, lam, dlam, b) - _time_below(tau, lam, dlam, -b))


def _extremes(tau, lam, dlam):
    """(min, max) of the Hermite interpolant: samples and interior critical points."""
    _, c = _hermite(tau, lam, dlam)
    r = _critical_points(c)
    vals = _cubic(c[:, None, :], r)[np.isfinite(r)]
    allv = np.concatenate([lam, vals])
    return float(allv.min()), float(allv.max())
