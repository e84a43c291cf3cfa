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

The checks of the sample arrays and the Hermite interpolant (crossings, durations,
extremes) are in :mod:`hbgear.metrics.signal`; the dead zone and the load's refined peak in
:mod:`hbgear.metrics.load`.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np

from .load import PEAK_CANDIDATES, PEAK_HALF_WIDTHS, PEAK_TIE, _dlc, _dlc_rows, dead_zone
from .signal import (ROOT_MAXITER, ROOT_XTOL, _extremes, _finite_array, _grazing_tol, _period,
                     _samples, _scalar, _time_below, crossing_times, time_below, time_inside)

# Grazing band half-width, relative to b. The cubic Hermite error of lam_min
# is ~h**4/384 * |lam''''| (1e-6 b or less on usual grids), so 1e-3 b is far
# above numerical noise, yet narrow enough to flag only orbits that touch a
# contact boundary rather than blurring the regimes of a bifurcation map.
GRAZING_TOL = 1e-3
# Impact states, ordered by lam_min decreasing; "*" marks grazing.
IMPACT_STATES = ("0", "0*", "1", "1*", "2")
# Labels of non-periodic cells (quasi-periodic, chaotic, a motion that grows without
# bound); nothing computed here.
QUASI_PERIODIC_LABEL = "QP"
CHAOTIC_LABEL = "C"
UNBOUNDED_LABEL = "unbounded"
# Relative tolerance for tau[-1] - tau[0] == period * 2 pi / omega.
SPAN_RTOL = 1e-9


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
    per_mesh = tuple(replace(m, meshes=()) if m.meshes else m for m in per_mesh)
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
    kk = kk if np.ndim(kk) == 0 else kk[None]
    return _metrics_rows(tau[None], lam[None], dlam[None], kk, b, f_m, xi_h, period,
                         grazing_tol, None if extremes is None else [tuple(extremes)])[0]


def periodic_metrics_rows(tau, lam, dlam, *, b, f_m, xi_h, k=None, period=1,
                          grazing_tol=GRAZING_TOL, extremes=None):
    """:func:`periodic_metrics` of ``m`` orbits at once (the same mesh), the array work done
    once for all of them: the per-mesh records of a frequency-response curve.

    Parameters
    ----------
    tau, lam, dlam : array_like, shape (m, N), N >= 3
        One orbit per row, as :func:`periodic_metrics` reads them.
    k : None, float or array_like of shape (m, N), optional
    extremes : array_like of shape (m, 2), optional
        ``(lam_min, lam_max)`` of each orbit.
    b, f_m, xi_h, period, grazing_tol
        As in :func:`periodic_metrics`.

    Returns
    -------
    list of PeriodicMetrics
    """
    tau, lam, dlam = _samples(tau, lam, dlam, ndim=2)
    b, f_m = _scalar("b", b), _scalar("f_m", f_m)
    xi_h = _scalar("xi_h", xi_h, ">=")
    period, grazing_tol = _period(period), _grazing_tol(grazing_tol)
    kk = _stiffness(k, tau.shape)
    if extremes is not None:
        extremes = np.asarray(extremes, dtype=float)
        if extremes.shape != (tau.shape[0], 2):
            raise ValueError(f"extremes must have shape ({tau.shape[0]}, 2), got {extremes.shape}")
    return _metrics_rows(tau, lam, dlam, kk, b, f_m, xi_h, period, grazing_tol, extremes)


def _metrics_rows(tau, lam, dlam, kk, b, f_m, xi_h, period, grazing_tol, extremes):
    """The :class:`PeriodicMetrics` of each row of checked sample arrays (m, N)."""
    dlc = _dlc_rows(tau, lam, dlam, kk, b, xi_h, f_m)
    out = []
    for r in range(tau.shape[0]):
        t, lr, dr = tau[r], lam[r], dlam[r]
        span = t[-1] - t[0]
        lam_min, lam_max = (_extremes(t, lr, dr) if extremes is None
                            else map(float, extremes[r]))
        # no time below a level the interpolant's minimum stays above (the sum would be 0.0 too)
        t_plus = _time_below(t, lr, dr, b) if lam_min <= b else 0.0
        t_minus = _time_below(t, lr, dr, -b) if lam_min <= -b else 0.0
        state = impact_state(lam_min, b, grazing_tol)
        out.append(PeriodicMetrics(
            period=period, impact_state=state, impact=int(state[0]),
            nmdc=max(0.0, t_plus - t_minus) / float(span), bmdc=t_minus / float(span),
            dlc=float(dlc[r]), lam_min=lam_min, lam_max=lam_max, label=label(state, period)))
    return out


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


__all__ = ["CHAOTIC_LABEL", "GRAZING_TOL", "IMPACT_STATES", "MESH_KEYS", "PEAK_CANDIDATES",
           "PEAK_HALF_WIDTHS", "PEAK_TIE", "PeriodicMetrics", "QUASI_PERIODIC_LABEL",
           "ROOT_MAXITER", "ROOT_XTOL", "SPAN_RTOL", "UNBOUNDED_LABEL", "crossing_times",
           "dead_zone", "extremes", "impact_state", "label", "mesh_record", "mesh_records",
           "metrics_from_run", "model_metrics", "periodic_metrics", "periodic_metrics_rows",
           "time_below", "time_inside", "train_metrics", "train_state"]
