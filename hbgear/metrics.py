"""Metrics of a periodic backlash orbit: impact state, duty coefficients, load.

For a periodic solution :math:`\\lambda(\\tau)` sampled over one whole period
:math:`P T`, :math:`T = 2\\pi/\\omega`, with half-backlash :math:`b > 0`
(docs: Theory, maps and metrics):

.. math::

    \\mathrm{nmdc} = \\frac{t(|\\lambda| < b)}{P T}, \\qquad
    \\mathrm{bmdc} = \\frac{t(\\lambda < -b)}{P T}, \\qquad
    \\mathrm{dlc} = \\max_\\tau \\frac{|k(\\tau) f(\\lambda) + 2 \\xi_h \\lambda'|}{f_m}.

Between samples the orbit is the piecewise cubic Hermite interpolant of
``(tau, lam, dlam)``. Crossing instants, durations and the refined extremes
``lam_min``/``lam_max`` all come from this one interpolant, so the impact
state and the duty coefficients agree (e.g. state "0" implies nmdc == 0).

A periodic cell is labelled ``"I/P"`` (``"1/1"``, ``"0*/1"``); a non-periodic
cell is labelled ``"QP"`` or ``"C"`` (decided elsewhere, nothing computed here).

A train with several meshes has the metrics of each mesh; its impact state ``I``
(and so its ``I/P`` label) is the most severe of its meshes' states, in the order
of :data:`IMPACT_STATES` (``"0" < "0*" < "1" < "1*" < "2"``): a train is free of
impacts only when every mesh is, and it shows back-side impacts when any mesh does
(:func:`train_state`, :func:`train_metrics`).
"""
from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, replace

import numpy as np

from .model.elements import KINDS as _ELEMENT_KINDS

_DEAD_ZONE = _ELEMENT_KINDS["deadzone"]   # the mesh force's characteristic, from the element table

# Grazing band half-width, relative to b. The cubic Hermite error of lam_min
# is ~h**4/384 * |lam''''| (1e-6 b or less on usual grids), so 1e-3 b is far
# above numerical noise, yet narrow enough to flag only orbits that touch a
# contact boundary rather than blurring the regimes of a bifurcation map.
GRAZING_TOL = 1e-3
# Impact states, ordered by lam_min decreasing; "*" marks grazing.
IMPACT_STATES = ("0", "0*", "1", "1*", "2")
# Labels of non-periodic cells (quasi-periodic, chaotic); nothing computed here.
QUASI_PERIODIC_LABEL = "QP"
CHAOTIC_LABEL = "C"
# Root refinement stops when the Newton/bisection step in the local interval
# coordinate s in [0, 1] drops below this (~5 ulp of 1, i.e. ~1e-15 * h in tau).
ROOT_XTOL = 1e-15
# Iteration cap: bisection alone reaches ROOT_XTOL in ~50 halvings.
ROOT_MAXITER = 100
# Relative tolerance for tau[-1] - tau[0] == period * 2 pi / omega.
SPAN_RTOL = 1e-9
# dlc peak refinement: quartic through 5 samples (error O(h**5)), falling back
# to a parabola through 3 when a contact boundary (kink of f) lies in the stencil.
PEAK_HALF_WIDTHS = (2, 1)
# Number of largest discrete local maxima of |load| refined: another peak can
# only overtake the sample maximum if it is nearly tied with it.
PEAK_CANDIDATES = 3
# ... and only those within this fraction of the sample maximum: between samples a
# peak rises above its samples by ~(pi q / N)^2 / 2 for a feature of q cycles per
# period sampled N times (3 % for q = 20 at N = 256), so 5 % leaves none out.
PEAK_TIE = 0.05
PEAK_NEWTON_ITER = 60     # Newton steps for the largest root of the stencil polynomial's derivative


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


def _samples(tau, lam, dlam):
    """Validate and return the sample arrays, each of shape (N,), N >= 3."""
    t = np.asarray(tau, dtype=float)
    if t.ndim != 1 or t.size < 3:
        raise ValueError(f"tau must be 1-D with N >= 3 samples, got shape {t.shape}")
    t = _finite_array("tau", t)
    if not (t[1:] > t[:-1]).all():
        i = int(np.flatnonzero(t[1:] <= t[:-1])[0]) + 1
        raise ValueError(f"tau must be strictly increasing; tau[{i}] = {t[i]} <= "
                         f"tau[{i - 1}] = {t[i - 1]}")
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


# ---------------------------------------------------------------- dead zone / load
def dead_zone(lam, b):
    """Backlash dead-zone function, vectorised.

    .. math::

        f(\\lambda) = \\begin{cases} \\lambda - b & \\lambda > b \\\\
        0 & |\\lambda| \\le b \\\\ \\lambda + b & \\lambda < -b \\end{cases}

    ``lam``: array_like of any shape; returns an array of the same shape.  This is
    the ``"deadzone"`` kind's ``g`` of the element table (:mod:`hbgear.model.elements`).
    """
    b = _scalar("b", b)
    return _DEAD_ZONE.g(lam, b)


def _real_roots(cs):
    """Real roots of the polynomial ``cs`` (highest power first, degree <= 3), in scalar
    arithmetic: a cubic's largest real root by Newton's method from above its Cauchy
    bound (monotone convergence), then the deflated quadratic in closed form."""
    while cs and cs[0] == 0.0:
        cs = cs[1:]
    deg = len(cs) - 1
    if deg <= 0:
        return []
    if deg == 1:
        return [-cs[1] / cs[0]]
    if deg == 2:
        a, b, c = cs
        disc = b * b - 4 * a * c
        if disc < 0:
            return []
        q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
        return [q / a, c / q] if q != 0.0 else [0.0]
    a = cs[0]
    c1, c2, c3 = cs[1] / a, cs[2] / a, cs[3] / a
    x = 1.0 + max(abs(c1), abs(c2), abs(c3))        # above every real root
    for _ in range(PEAK_NEWTON_ITER):
        f = ((x + c1) * x + c2) * x + c3
        df = (3 * x + 2 * c1) * x + c2
        if df == 0.0:
            break
        step = f / df
        x -= step
        if abs(step) <= 1e-15 * (1.0 + abs(x)):
            break
    scale = 1.0 + abs(c1) + abs(c2) + abs(c3)
    if abs(((x + c1) * x + c2) * x + c3) > 1e-12 * scale * (1.0 + abs(x)) ** 3:
        # Newton wandered (a complex pair close to the real root): the eigenvalue solve
        r = np.roots([1.0, c1, c2, c3])
        return [float(v.real) for v in r if abs(v.imag) <= 1e-12 * (1.0 + abs(v))]
    # deflate: x^3 + c1 x^2 + c2 x + c3 = (x - r)(x^2 + b x + c)
    b = c1 + x
    c = c2 + x * b
    return [x] + _real_roots([1.0, b, c])


def _polynomial_max(coef, lo, hi):
    """Largest value of the polynomial ``coef`` (highest power first, degree <= 4) at its
    stationary points in ``(lo, hi)``; ``-inf`` if there are none."""
    deg = len(coef) - 1
    d1 = [c * (deg - m) for m, c in enumerate(coef[:-1])]
    best = -math.inf
    for r in _real_roots(d1):
        if lo < r < hi:
            acc = 0.0
            for c in coef:
                acc = acc * r + c
            best = max(best, acc)
    return best


def _peak(tau, y, regime, i):
    """Refined maximum of samples ``y`` (shape (N,), periodic) near index ``i``.

    A quartic (else a parabola) through the stencil around ``i`` is maximised
    on ``[t_{i-1}, t_{i+1}]``, provided the stencil lies in one contact regime.
    """
    n, span = tau.size - 1, tau[-1] - tau[0]
    for w in PEAK_HALF_WIDTHS:
        j = np.arange(i - w, i + w + 1)
        k = j % n
        if np.any(regime[k] != regime[k[w]]):
            continue
        t = tau[k] + span * (j // n) - tau[i]
        scale = max(abs(t[0]), abs(t[-1]))
        ts = t / scale
        coef = np.linalg.solve(np.vander(ts), y[k]).tolist()   # interpolant of the 2w + 1 points
        return max(float(y[i]), _polynomial_max(coef, float(ts[w - 1]), float(ts[w + 1])))
    return float(y[i])


def _dlc(tau, lam, dlam, k, b, xi_h, f_m):
    """Dynamic load coefficient, maximum refined between samples."""
    f = dead_zone(lam, b)
    load = k * f + 2.0 * xi_h * dlam
    a = np.abs(load[:-1])  # last sample repeats the first
    n = a.size
    is_max = (a >= a[np.arange(-1, n - 1)]) & (a >= a[(np.arange(n) + 1) % n])
    cand = np.flatnonzero(is_max)
    cand = cand[np.argsort(a[cand])[::-1][:PEAK_CANDIDATES]]
    cand = cand[a[cand] >= (1.0 - PEAK_TIE) * a[cand[0]]] if cand.size else cand
    regime = _DEAD_ZONE.region(lam, b)    # contact regime -1, 0, +1 of every sample
    best = max(_peak(tau, np.sign(load[i]) * load, regime, i) if load[i] else 0.0
               for i in cand)
    return best / f_m


# --------------------------------------------------------------- classification
def impact_state(lam_min, b, grazing_tol=GRAZING_TOL):
    """Impact state (one of :data:`IMPACT_STATES`) from the orbit minimum.

    With :math:`\\epsilon = \\text{grazing\\_tol} \\cdot b`, ``grazing_tol`` in [0, 1):
    "0*" if :math:`|\\lambda_{min} - b| \\le \\epsilon`, "1*" if
    :math:`|\\lambda_{min} + b| \\le \\epsilon`; otherwise "0" if
    :math:`\\lambda_{min} > b`, "1" if :math:`-b < \\lambda_{min} \\le b`,
    "2" if :math:`\\lambda_{min} \\le -b`.
    """
    b = _scalar("b", b)
    eps = _grazing_tol(grazing_tol) * b
    m = float(lam_min)
    if not np.isfinite(m):
        raise ValueError(f"lam_min must be finite, got {lam_min!r}")
    if abs(m - b) <= eps:
        return "0*"
    if abs(m + b) <= eps:
        return "1*"
    return "0" if m > b else ("1" if m > -b else "2")


def label(impact_state, period):
    """Label ``"I/P"`` of a periodic cell, e.g. ``"1/1"``, ``"0*/2"``.

    Non-periodic cells are labelled :data:`QUASI_PERIODIC_LABEL` or
    :data:`CHAOTIC_LABEL` elsewhere.
    """
    if impact_state not in IMPACT_STATES:
        raise ValueError(f"impact_state must be one of {IMPACT_STATES}, got {impact_state!r}")
    return f"{impact_state}/{_period(period)}"


@dataclass(frozen=True)
class PeriodicMetrics:
    """Metrics of one periodic orbit (see module docstring).

    Attributes: ``period`` P; ``impact_state`` ("0", "0*", "1", "1*", "2") and
    its digit ``impact``; ``nmdc``, ``bmdc``, ``dlc``; refined ``lam_min``,
    ``lam_max``; ``label`` "I/P"; ``meshes``, the metrics of every mesh of the model
    in model order (empty for metrics of a single mesh on their own).

    For a model (:func:`train_metrics`), ``lam_min``, ``lam_max``, ``nmdc``, ``bmdc``
    and ``dlc`` are the first mesh's, and ``impact_state``, ``impact`` and ``label``
    are the train's (:func:`train_state`; the first mesh's for a single mesh).
    """

    period: int
    impact_state: str
    impact: int
    nmdc: float
    bmdc: float
    dlc: float
    lam_min: float
    lam_max: float
    label: str
    meshes: tuple = ()

    def to_dict(self):
        """Plain-python (JSON-friendly) dict of the fields (``meshes`` as
        :func:`mesh_records`)."""
        d = {key: (v.item() if isinstance(v, np.generic) else v)
             for key, v in asdict(self).items() if key != "meshes"}
        d["meshes"] = mesh_records(self)
        return d


# The keys of one mesh's record in the JSON outputs (``meshes`` lists).
MESH_KEYS = ("lam_min", "lam_max", "impact_state", "nmdc", "bmdc", "dlc")


def _plain(v):
    v = v.item() if isinstance(v, np.generic) else v
    return None if isinstance(v, float) and not math.isfinite(v) else v


def mesh_record(m):
    """One mesh's JSON record ``{lam_min, lam_max, impact_state, nmdc, bmdc, dlc}`` from its
    :class:`PeriodicMetrics` (non-finite numbers become None)."""
    return {key: _plain(getattr(m, key)) for key in MESH_KEYS}


def mesh_records(m):
    """The ``meshes`` list of a model's :class:`PeriodicMetrics`, one record per mesh in
    model order (``[mesh_record(m)]`` when it holds no per-mesh metrics)."""
    return [mesh_record(x) for x in (m.meshes or (m,))]


def train_state(states):
    """The impact state of a gear train from its meshes' states: the most severe one,
    in the order of :data:`IMPACT_STATES` (``"0" < "0*" < "1" < "1*" < "2"``).

    >>> train_state(["0", "1*", "1"])
    '1*'
    """
    states = list(states)
    for s in states:
        if s not in IMPACT_STATES:
            raise ValueError(f"impact states must be among {IMPACT_STATES}, got {s!r}")
    if not states:
        raise ValueError("train_state needs at least one mesh state, got none")
    return max(states, key=IMPACT_STATES.index)


def train_metrics(per_mesh):
    """The metrics of a model from those of its meshes (model order): the first mesh's
    values, the train's impact state and label (:func:`train_state`), and every mesh's
    metrics in ``meshes``."""
    per_mesh = tuple(replace(m, meshes=()) for m in per_mesh)
    first = per_mesh[0]
    state = train_state([m.impact_state for m in per_mesh])
    return replace(first, impact_state=state, impact=int(state[0]),
                   label=label(state, first.period), meshes=per_mesh)


def _stiffness(k, shape):
    if k is None:
        return 1.0
    if np.ndim(k) == 0:
        return _scalar("k", k, None)
    return _finite_array("k", k, shape)


def metrics_from_run(*, period, span, t_inside, t_back, lam_min, lam_max, tau, lam, dlam, k,
                     b, f_m, xi_h, grazing_tol=GRAZING_TOL):
    """:class:`PeriodicMetrics` from an integration that measured them directly: the times
    spent inside the backlash (``|lam| < b``) and on the back flank (``lam < -b``) over the
    ``span`` of ``period`` excitation periods, the located extremes of ``lam``, and samples
    ``tau, lam, dlam, k`` of the period for the dynamic load coefficient (as in
    :func:`periodic_metrics`)."""
    b, f_m = _scalar("b", b), _scalar("f_m", f_m)
    xi_h = _scalar("xi_h", xi_h, ">=")
    period, grazing_tol = _period(period), _grazing_tol(grazing_tol)
    state = impact_state(lam_min, b, grazing_tol)
    return PeriodicMetrics(
        period=period, impact_state=state, impact=int(state[0]),
        nmdc=max(0.0, float(t_inside)) / float(span), bmdc=max(0.0, float(t_back)) / float(span),
        dlc=float(_dlc(tau, lam, dlam, _stiffness(k, np.shape(tau)), b, xi_h, f_m)),
        lam_min=float(lam_min), lam_max=float(lam_max), label=label(state, period))


def periodic_metrics(tau, lam, dlam, *, b, f_m, xi_h, k=None, period=1, omega=None,
                     grazing_tol=GRAZING_TOL, extremes=None):
    """Impact state, duty coefficients and load of one periodic orbit.

    Parameters
    ----------
    tau, lam, dlam : array_like, shape (N,), N >= 3
        Strictly increasing (not necessarily uniform) times covering exactly
        one period ``[tau0, tau0 + P T]``; ``lam`` and ``dlam`` =
        :math:`\\lambda, \\lambda'`. First and last samples are the same orbit point.
    b : float, > 0
        Half-backlash.
    f_m : float, > 0
        Mean load used to normalise dlc.
    xi_h : float, >= 0
        Mesh damping ratio.
    k : None, float or array_like of shape (N,), optional
        Mesh stiffness :math:`k(\\tau)`; None means 1.
    period : int, >= 1
        Number P of excitation periods in the orbit.
    omega : float, optional
        Excitation frequency; if given, ``tau[-1] - tau[0]`` must equal
        :math:`2 \\pi P/\\omega` to a relative :data:`SPAN_RTOL`.
    grazing_tol : float in [0, 1), optional
    extremes : (float, float), optional
        ``(lam_min, lam_max)`` of the orbit where the caller knows them more exactly than
        the samples' interpolant (from a harmonic series, say); by default the refined
        extremes of the interpolant (:func:`extremes`).

    Returns
    -------
    PeriodicMetrics
    """
    tau, lam, dlam = _samples(tau, lam, dlam)
    b, f_m = _scalar("b", b), _scalar("f_m", f_m)
    xi_h = _scalar("xi_h", xi_h, ">=")
    period, grazing_tol = _period(period), _grazing_tol(grazing_tol)
    kk = _stiffness(k, tau.shape)
    span = tau[-1] - tau[0]
    if omega is not None:
        expected = period * 2 * np.pi / _scalar("omega", omega)
        if abs(span - expected) > SPAN_RTOL * expected:
            raise ValueError(f"omega={omega!r}: span tau[-1] - tau[0] = {span!r} differs "
                             f"from period*2*pi/omega = {expected!r}")
    lam_min, lam_max = _extremes(tau, lam, dlam) if extremes is None else map(float, extremes)
    # no time below a level the interpolant's minimum stays above (the sum would be 0.0 too)
    t_plus = _time_below(tau, lam, dlam, b) if lam_min <= b else 0.0
    t_minus = _time_below(tau, lam, dlam, -b) if lam_min <= -b else 0.0
    state = impact_state(lam_min, b, grazing_tol)
    return PeriodicMetrics(
        period=period, impact_state=state, impact=int(state[0]),
        nmdc=max(0.0, t_plus - t_minus) / float(span), bmdc=t_minus / float(span),
        dlc=float(_dlc(tau, lam, dlam, kk, b, xi_h, f_m)),
        lam_min=lam_min, lam_max=lam_max, label=label(state, period))


def extremes(tau, lam, dlam):
    """``(lam_min, lam_max)`` of the cubic Hermite interpolant of the samples (the
    refined extremes of :func:`periodic_metrics`)."""
    return _extremes(*_samples(tau, lam, dlam))


def model_metrics(meshes, tau, x, *, omega, period, first=None, times=None,
                  grazing_tol=GRAZING_TOL):
    """The metrics of one periodic orbit of a model with one or several meshes.

    Parameters
    ----------
    meshes : sequence of MeshInfo
        The model's meshes (``System.meshes``), in model order.
    tau : array_like, shape (N,)
        Samples over one whole period ``P T`` (as :func:`periodic_metrics`).
    x : array_like, shape (N, 2n)
        The states ``[q, q']`` at ``tau``.
    omega : float
    period : int
    first : PeriodicMetrics, optional
        The first mesh's metrics when they were measured otherwise (from the
        integrator's located events); computed from the samples if None.
    times : sequence of (float, float) or None, optional
        Per mesh, the time spent inside the backlash and on the back flank over the
        orbit, measured by the integrator (None entries, or ``times=None``: from the
        samples).  The extremes of the other meshes come from the samples.
    grazing_tol : float

    Returns
    -------
    PeriodicMetrics
        :func:`train_metrics` of the per-mesh metrics.
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[1] // 2
    out = []
    for j, mesh in enumerate(meshes):
        if j == 0 and first is not None:
            out.append(first)
            continue
        lam, dlam = x[:, mesh.dof], x[:, n + mesh.dof]
        k = mesh.stiffness(tau, omega)
        run = times[j] if times is not None else None
        if run is None:
            out.append(periodic_metrics(tau, lam, dlam, b=mesh.b, f_m=mesh.f_m, xi_h=mesh.xi_h,
                                        k=k, period=period, omega=omega,
                                        grazing_tol=grazing_tol))
        else:
            lo, hi = extremes(tau, lam, dlam)
            out.append(metrics_from_run(period=period, span=float(tau[-1] - tau[0]),
                                        t_inside=run[0], t_back=run[1], lam_min=lo, lam_max=hi,
                                        tau=tau, lam=lam, dlam=dlam, k=k, b=mesh.b,
                                        f_m=mesh.f_m, xi_h=mesh.xi_h, grazing_tol=grazing_tol))
    return train_metrics(out)
