"""The assembled locus: stability along the curve and the codimension-2 points met
(:func:`assemble`).

- **cusp** (fold curves): the fold's quadratic coefficient
  :math:`a = w^T G_{XX}[v, v]` changes sign, where two fold curves meet (the normal
  form :math:`\\dot u = \\beta_1 + \\beta_2 u - a u^2`, Kuznetsov 2004, *Elements of
  Applied Bifurcation Theory*, section 8.2); located by linear interpolation of
  :math:`a` between the two points.
- **grazing** (fold, PD, NS curves): an extreme of ``lam`` crosses a dead-zone
  boundary :math:`\\pm b` between two points: the curve meets a grazing curve.
- **fold** / **pd** (grazing curves): :math:`\\det G_X` (shooting:
  :math:`\\det(I - M)`) or :math:`\\det(I + M)` changes sign: the grazing curve meets a
  fold or a period-doubling curve.
- **turn**: the curve's extreme in the second parameter.
- **end**: each end of the curve, with the reason: the end of the second
  parameter's range, the edge of the plane's Omega range, or a continuation that
  stops where the branch does (its message).
"""
from __future__ import annotations

import time

import numpy as np

from ..continuation import SpecialPoint
from ..defaults import STABILITY_TOL
from ..errors import SUCCESS
from .result import LocusResult

END_PLANE = "left the plane"
END_RANGE = "end of range"
END_BRANCH = "the branch stops"


def _critical(mu, kind, extra):
    """Indices of the locus's own critical multipliers (excluded from ``stable``)."""
    if mu.size == 0 or kind == "grazing":
        return []
    if kind == "fold":
        return [int(np.argmin(np.abs(mu - 1.0)))]
    if kind == "pd":
        return [int(np.argmin(np.abs(mu + 1.0)))]
    z = np.exp(1j * extra)
    return [int(np.argmin(np.abs(mu - z))), int(np.argmin(np.abs(mu - np.conj(z))))]


def _interp(a, b, fa, fb):
    t = fa / (fa - fb) if fa != fb else 0.5
    return a + t * (b - a), t


def _point(kind, k, omega, value, t, data):
    w = omega[k] + t * (omega[k + 1] - omega[k])
    p = value[k] + t * (value[k + 1] - value[k])
    return SpecialPoint(kind=kind, p=float(p), index=int(k), x=None,
                        bracket=(float(value[k]), float(value[k + 1])),
                        data=dict(data, omega=float(w)))


def _changes(f, kind, omega, value, data_of):
    out = []
    for k in range(f.size - 1):
        a, b = f[k], f[k + 1]
        if np.isfinite(a) and np.isfinite(b) and a * b < 0:
            _, t = _interp(0.0, 1.0, a, b)
            out.append(_point(kind, k, omega, value, t, data_of(k)))
    return out


def _end_point(k, omega, value, stop, side):
    reason, message = stop
    if reason == END_RANGE:
        why = END_RANGE
    elif reason == END_PLANE:
        why = END_PLANE
    else:
        why = END_BRANCH
    return SpecialPoint(kind="end", p=float(value[k]), index=int(k), x=None,
                        bracket=(float(value[k]), float(value[k])),
                        data={"omega": float(omega[k]), "reason": why, "side": side,
                              "detail": message})


def assemble(eq, kind, name, points, stops, found, opts, status, message, t0, prange=None,
             wrange=None, nx=None):
    """The :class:`LocusResult` of the accepted ``points`` ``[(y, p, data)]``."""
    m = len(points)
    n = eq.n
    nx = n if nx is None else nx
    omega = np.array([float(y[nx]) for y, _, _ in points])
    value = np.array([p for _, p, _ in points])
    state = np.array([y[:nx] if nx else np.zeros(n) for y, _, _ in points]).reshape(m, n)
    extra = np.array([y[nx + 1:][-1:] for y, _, _ in points]).reshape(m, -1) if m else np.zeros((0, 0))
    if kind in ("fold", "pd"):
        extra = np.zeros((m, 0))
    elif kind == "ns":      # the multipliers' angle (HB: from the Hill exponent's frequency)
        extra = np.array([[d.get("angle", e[0])] for (_, _, d), e in zip(points, extra)]).reshape(m, 1)
    mults, stable, lmin, lmax, dets, dets_pd = [], [], [], [], [], []
    for (y, p, d), X, w in zip(points, state, omega):
        ev = d.get("ev")
        if ev is None or ev.GX is None:
            ev = eq.evaluate(X, w, p, 1)
        if eq.method == "shooting":
            mu = eq.multipliers(ev) if ev is not None else np.full(n, np.nan + 0j)
            lo, hi = (ev.lam_min, ev.lam_max) if (ev is not None and eq.mesh is not None
                                                   and nx) else (np.nan, np.nan)
        else:
            mu = eq.multipliers_at(X, w, p) if opts.stability else np.zeros(0, complex)
            lo, hi = eq.extremes(X, p) if eq.mesh is not None else (np.nan, np.nan)
        mults.append(mu)
        crit = _critical(mu, kind, float(extra[len(mults) - 1][0]) if kind == "ns" else 0.0)
        rest = np.delete(mu, crit) if mu.size else mu
        stable.append(bool(mu.size) and bool(np.all(np.abs(rest) <= 1.0 + STABILITY_TOL)))
        lmin.append(lo), lmax.append(hi)
        if ev is not None and ev.GX is not None:
            dets.append(np.linalg.slogdet(ev.GX)[0])
            dets_pd.append(np.linalg.slogdet(2 * np.eye(n) - ev.GX)[0]
                           if eq.method == "shooting" else np.nan)
        else:
            dets.append(np.nan), dets_pd.append(np.nan)
    r = max((len(mu) for mu in mults), default=0)
    mult = np.full((m, r), np.nan + 0j)
    for i, mu in enumerate(mults):
        mult[i, :len(mu)] = mu
    lmin, lmax = np.array(lmin, float), np.array(lmax, float)
    specials = []
    if m > 1:
        if kind == "fold":
            q = np.array([d.get("quadratic", np.nan) for _, _, d in points])
            specials += _changes(q, "cusp", omega, value, lambda k: {})
        if eq.mesh is not None and kind != "grazing" and nx:
            for ext, arr in (("lam_min", lmin), ("lam_max", lmax)):
                for label, sgn in (("+b", 1.0), ("-b", -1.0)):
                    b = eq.b(value)
                    specials += _changes(arr - sgn * b, "grazing", omega, value,
                                         lambda k, e=ext, lb=label: {"extreme": e,
                                                                      "boundary": lb})
        if kind == "grazing":
            specials += _changes(np.array(dets), "fold", omega, value, lambda k: {})
            if eq.method == "shooting":
                specials += _changes(np.array(dets_pd), "pd", omega, value, lambda k: {})
        dv = np.diff(value)
        for k in range(dv.size - 1):
            if dv[k] * dv[k + 1] < 0:
                specials.append(SpecialPoint(kind="turn", p=float(value[k + 1]), index=k + 1,
                                             x=None, bracket=(float(value[k]), float(value[k + 2])),
                                             data={"omega": float(omega[k + 1])}))
    if m and stops:
        specials.append(_end_point(0, omega, value, stops[0], "lower"))
        specials.append(_end_point(m - 1, omega, value, stops[-1], "upper"))
    specials.sort(key=lambda s: (s.index, s.kind != "end"))
    level = getattr(found, "level", None) if kind == "grazing" else None
    return LocusResult(kind=kind, method=eq.method, param=name, omega=omega, value=value,
                       state=state, extra=extra, multipliers=mult,
                       stable=np.array(stable, dtype=bool), lam_min=lmin, lam_max=lmax,
                       special_points=specials, success=status >= SUCCESS and m > 0,
                       status=int(status), message=message, nfev=int(eq.nfev),
                       seconds=time.perf_counter() - t0, level=level,
                       extreme=getattr(found, "extreme", None) if kind == "grazing" else None,
                       period=int(getattr(eq, "period", None) or eq.settings[1]))
