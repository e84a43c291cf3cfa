"""Brute-force bifurcation diagrams and phase portraits
(the brute-force validation of section 4.3 of *Parametric Solution Domain Structures for
Bifurcation and Non-Meshing Dynamic Characteristics of Miter Gear Systems*).

At fixed parameters, ``Omega`` is swept up or down; each point starts from
the end state of the previous one, discards a transient, then records the
Poincaré section ``x(tau = n T)`` and the extremes of ``lam``.  The period
``P`` is the smallest ``1 <= P <= pmax`` for which the recorded section repeats
after ``P`` points; ``P = 0`` means not periodic up to ``pmax``.  Periodic
points get the metrics (I, NMDC, BMDC, DLC) from one more, densely sampled, period.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from .. import metrics as _metrics
from ..defaults import PERIOD_RTOL, PMAX, SAMPLES_PER_PERIOD, TRANSIENT, TRANSIENT_NEXT
from ..errors import INCOMPLETE, INTEGRATION_FAILED, SUCCESS, UNBOUNDED
from ..model.params import check_int, check_omega
from ..model.system import cached_on
from .integrate import Flow, IntegrationError, IntegratorOptions, static_state

TRANSIENT_FIRST = TRANSIENT   # periods before the first point (hbgear.defaults.TRANSIENT)


@dataclass(frozen=True)
class SweepOptions:
    """Options of :func:`sweep`.

    Parameters
    ----------
    transient : int
        Periods discarded at the first frequency.
    transient_next : int
        Periods discarded at each later frequency (it starts from a settled state).
    record : int or None
        Poincaré points recorded per frequency; default ``2 * pmax``.
    pmax : int
        Largest period detected.
    period_rtol : float
        Relative tolerance of the repetition test.
    samples_per_period : int
        Dense samples per period for the metrics of periodic points.
    integrator : IntegratorOptions
    """

    transient: int = TRANSIENT_FIRST
    transient_next: int = TRANSIENT_NEXT
    record: int | None = None
    pmax: int = PMAX
    period_rtol: float = PERIOD_RTOL
    samples_per_period: int = SAMPLES_PER_PERIOD
    integrator: IntegratorOptions = field(default_factory=IntegratorOptions)

    def __post_init__(self):
        for name, low in (("transient", 0), ("transient_next", 0), ("pmax", 1),
                          ("samples_per_period", 8)):
            check_int(name, getattr(self, name), low)
        if self.record is not None:
            check_int("record (>= pmax + 1)", self.record, self.pmax + 1)
        if isinstance(self.period_rtol, bool) or not isinstance(self.period_rtol, (int, float)) \
                or not (math.isfinite(self.period_rtol) and self.period_rtol > 0):
            raise ValueError(f"period_rtol must be finite and > 0, got {self.period_rtol!r}")

    @property
    def n_record(self):
        return int(self.record) if self.record is not None else 2 * int(self.pmax)


def detect_period(section, pmax, rtol=PERIOD_RTOL):
    """Smallest ``P`` such that ``section[k + P] == section[k]`` for all ``k``.

    Parameters
    ----------
    section : array_like, shape (R, m)
        Successive Poincaré points.
    pmax : int
    rtol : float
        Tolerance relative to the spread of the section (plus 1).

    Returns
    -------
    int
        The period, or 0 if none up to ``min(pmax, R - 1)``.
    """
    x = np.asarray(section, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    scale = rtol * (1.0 + np.max(np.abs(x)))
    top = min(pmax, x.shape[0] - 1)
    # a period must first bring the first point back: one array operation rules out the
    # others (most, on a section that is not periodic), then the full test in order
    first = np.max(np.abs(x[1:top + 1] - x[0]), axis=1) <= scale
    for p in np.flatnonzero(first) + 1:
        if np.max(np.abs(x[p:] - x[:-p])) <= scale:
            return int(p)
    return 0


UNBOUNDED_FACTOR = 1e3  # a state this many times the model's scale has left any bounded motion:
                        # the gear's impacting orbits stay within a few times its static
                        # deflection and backlash


def unbounded(system, x):
    """Whether the state ``x`` of ``system`` has grown past any bounded motion of it (or is
    not finite): :math:`\\|x\\|_\\infty` above ``UNBOUNDED_FACTOR`` times ``1 +`` the largest
    entry of the static equilibrium and the largest gap of the elements.  A motion the
    linearisation in contact drives away (a parametric instability of the stiffness
    modulation) gets there within a transient; its Lyapunov exponent, positive, is no
    sign of chaos."""
    def scale(s):
        gaps = [abs(e.gap) for e in s.elements if e.gap is not None]
        return UNBOUNDED_FACTOR * (1.0 + float(np.max(np.abs(static_state(s))))
                                   + max(gaps, default=0.0))
    x = np.asarray(x, dtype=float)
    return not np.all(np.isfinite(x)) or float(np.max(np.abs(x))) > cached_on(
        system, "_unbounded_scale", scale)


@dataclass
class SweepPoint:
    """One frequency of a brute-force sweep."""

    omega: float
    period: int
    poincare: np.ndarray          # lam at tau = n T (the P distinct points if periodic)
    lam_min: float
    lam_max: float
    impact_state: int              # 0, 1, 2 from lam_min over the recorded window (-1: no mesh);
                                   # of a train: its most severe mesh (metrics.train_state)
    state: np.ndarray              # end state [q, q'] (phase 0)
    metrics: _metrics.PeriodicMetrics | None = None
    success: bool = True
    message: str = ""
    meshes: list | None = None     # one record per mesh (hbgear.metrics.MESH_KEYS)
    bounded: bool = True           # False: the motion grows without bound (:func:`unbounded`)

    @property
    def status(self):
        """``SUCCESS``; ``UNBOUNDED`` when the motion grows without bound, or
        ``INTEGRATION_FAILED`` when the point's integration failed."""
        if self.success:
            return SUCCESS
        return INTEGRATION_FAILED if self.bounded else UNBOUNDED

    @property
    def label(self):
        """``I/P`` for a periodic point, ``I/-`` when not periodic up to pmax, ``unbounded``
        for a motion that grows without bound."""
        if not self.bounded:
            return _metrics.UNBOUNDED_LABEL
        if self.metrics is not None:
            return self.metrics.label
        if self.impact_state < 0:
            return "-"
        return f"{self.impact_state}/-"

    def to_dict(self):
        d = dict(omega=self.omega, period=self.period, impact_state=self.impact_state,
                 label=self.label, lam_min=self.lam_min, lam_max=self.lam_max,
                 poincare=[float(v) for v in self.poincare], success=self.success)
        if self.metrics is not None:
            d.update(nmdc=self.metrics.nmdc, bmdc=self.metrics.bmdc, dlc=self.metrics.dlc,
                     impact_label=self.metrics.impact_state)
        d["meshes"] = list(self.meshes or [])
        if self.message:
            d["message"] = self.message
        return d


@dataclass
class SweepResult:
    """A brute-force bifurcation diagram: one :class:`SweepPoint` per frequency, in sweep order.

    ``success`` when every point's integration succeeded; ``status`` is ``SUCCESS`` or
    ``INCOMPLETE`` (:mod:`hbgear.errors`), ``message`` names the failed frequencies.
    """

    points: list
    direction: str
    system_name: str = ""

    @property
    def success(self):
        return all(p.success for p in self.points)

    @property
    def status(self):
        return SUCCESS if self.success else INCOMPLETE

    @property
    def message(self):
        bad = [p for p in self.points if not p.success]
        if not bad:
            return f"{len(self.points)} frequencies swept"
        return (f"{len(bad)} of {len(self.points)} frequencies failed: "
                + "; ".join(f"Omega = {p.omega:g}: {p.message}" for p in bad[:5])
                + ("; ..." if len(bad) > 5 else ""))

    @property
    def omega(self):
        return np.array([p.omega for p in self.points])

    @property
    def period(self):
        return np.array([p.period for p in self.points])

    @property
    def impact_state(self):
        return np.array([p.impact_state for p in self.points])

    def to_list(self):
        return [p.to_dict() for p in self.points]

    def to_json(self, path=None):
        text = json.dumps({"direction": self.direction, "system": self.system_name,
                           "points": self.to_list()}, indent=1)
        if path is not None:
            with open(path, "w") as fh:
                fh.write(text)
        return text

    def plot(self, ax=None, **kwargs):
        from ..plots import bifurcation_diagram
        return bifurcation_diagram(self, ax=ax, **kwargs)


KINK_HALF_WIDTH = 1e-6   # samples at t_c -+ this * T bracket each switching instant t_c


def periodic_samples(flow, x0, period, samples_per_period, refine=True):
    """Samples of one whole period ``P T`` from state ``x0`` at phase 0.

    With ``refine``, a second pass adds a pair of samples tightly around each
    crossing of the dead-zone boundaries: the third derivative of ``lam``
    jumps there, and a cubic Hermite interval straddling the kink would cost
    the crossing instants (hence NMDC and BMDC) their accuracy.

    Returns
    -------
    tau : ndarray, shape (k,)
    x : ndarray, shape (k, 2n)
    """
    T = flow.period
    tau = T * np.arange(period * samples_per_period + 1) / samples_per_period
    tau[-1] = period * T
    _, x = flow.advance(x0, 0.0, period * T, tau)
    meshes = flow.system.meshes
    if not refine or not meshes:
        return tau, x
    n = flow.system.ndof
    kinks = np.concatenate([_metrics.crossing_times(tau, x[:, mesh.dof], x[:, n + mesh.dof], level)
                            for mesh in meshes for level in (mesh.b, -mesh.b)])
    if kinks.size == 0:
        return tau, x
    d = KINK_HALF_WIDTH * T
    extra = np.concatenate([kinks - d, kinks + d])
    extra = extra[(extra > 0) & (extra < period * T)]
    tau2 = np.unique(np.concatenate([tau, extra]))
    _, x2 = flow.advance(x0, 0.0, period * T, tau2)
    return tau2, x2


def orbit_samples_and_metrics(flow, x0, period, samples_per_period):
    """Uniform samples of one whole period ``P T`` from ``x0`` and the metrics (I, NMDC,
    BMDC, DLC), from one integration.

    The duty coefficients come from the integrator's region times (the time between the
    located switching instants of the mesh's dead zone, :meth:`Flow.region_times`), the
    extremes of ``lam`` from its located extrema, and the dynamic load coefficient from the
    samples (:func:`hbgear.metrics.periodic_metrics`' peak refinement).  Models whose mesh
    has no switching surface of its own fall back to :func:`periodic_samples` and
    :func:`orbit_metrics`.

    Returns
    -------
    tau : ndarray, shape (k,)
    x : ndarray, shape (k, 2n)
    metrics : PeriodicMetrics or None
        None when the model has no mesh.
    """
    system = flow.system
    mesh = system.mesh
    n = system.ndof
    sw, mesh_sw = _metric_switches(flow)
    if sw < 0:
        tau, x = periodic_samples(flow, x0, period, samples_per_period)
        return tau, x, orbit_metrics(system, flow.omega, tau, x, period)
    T = flow.period
    span = period * T
    tau = T * np.arange(period * samples_per_period + 1) / samples_per_period
    tau[-1] = span
    ext = np.array([np.inf, -np.inf])
    flow.reset(x0)
    flow.reset_region_times()
    _, x = flow.advance(x0, 0.0, span, tau, ext)
    all_times = flow.region_times()
    times = all_times[sw]
    lam, dlam = x[:, mesh.dof], x[:, n + mesh.dof]
    k = mesh.stiffness(tau, flow.omega)
    metrics = _metrics.metrics_from_run(period=period, span=span, t_inside=times[1],
                                        t_back=times[0], lam_min=float(ext[0]),
                                        lam_max=float(ext[1]), tau=tau, lam=lam, dlam=dlam,
                                        k=k, b=mesh.b, f_m=mesh.f_m, xi_h=mesh.xi_h)
    times = [None if s < 0 else (all_times[s][1], all_times[s][0]) for s in mesh_sw]
    return tau, x, _metrics.model_metrics(system.meshes, tau, x, omega=flow.omega, period=period,
                                          first=metrics, times=times)


def _metric_switches(flow):
    """The switching surface of the first mesh's dead zone (-1 for none or no mesh) and
    that of every mesh, whose region times give ``(t_inside, t_back)`` (-1: none of its
    own): found once per model (its flows share one switching table)."""
    def find(system):
        n = system.ndof
        first = -1 if system.mesh is None else flow.switch_index(
            np.eye(n)[system.mesh.dof], system.mesh.b)
        return first, tuple(flow.switch_index(m.direction(n), m.b) for m in system.meshes)
    return cached_on(flow.system, "_metric_switches", find)


def orbit_metrics(system, omega, tau, x, period):
    """The metrics (I, NMDC, BMDC, DLC) of a periodic orbit from its samples (needs
    ``system.mesh``)."""
    if system.mesh is None:
        return None
    return _metrics.model_metrics(system.meshes, tau, x, omega=omega, period=period)


def _failed_point(omega, x, message, bounded=True):
    """A point with no result: its integration failed, or (``bounded=False``) its motion
    grows without bound."""
    nan = float("nan")
    return SweepPoint(omega, 0, np.zeros(0), nan, nan, -1, x, None, False, message,
                      bounded=bounded)


def _unbounded_point(omega, x, periods):
    return _failed_point(omega, x, f"unbounded: |x| = {float(np.max(np.abs(x))):.3g} after "
                         f"{periods} periods (the motion grows without bound)", bounded=False)


def _point(system, omega, x, transient, opts):
    flow = Flow(system, omega, opts.integrator)
    T = flow.period
    if transient:
        x, _ = flow.advance(x, 0.0, transient * T)
        if unbounded(system, x):
            return _unbounded_point(omega, x, transient)
    R = opts.n_record
    ext = np.array([np.inf, -np.inf])
    # a train also samples the record densely: the extremes of its other meshes
    S = opts.samples_per_period if len(system.meshes) > 1 else 1
    times = T * np.arange(R * S + 1) / S
    x, dense = flow.advance(x, 0.0, R * T, times, ext)
    if unbounded(system, x):
        return _unbounded_point(omega, x, transient + R)
    section = dense[::S]
    P = detect_period(section[1:], opts.pmax, opts.period_rtol)
    lam = section[1:, system.mesh.dof if system.mesh is not None else 0]
    metrics = None
    if P:
        tau, samples, metrics = orbit_samples_and_metrics(flow, x, P, opts.samples_per_period)
        lam_min = metrics.lam_min if metrics is not None else float(ext[0])
        lam_max = metrics.lam_max if metrics is not None else float(ext[1])
        poincare = lam[-P:]
    else:
        lam_min, lam_max = float(ext[0]), float(ext[1])
        poincare = lam
    if metrics is not None:
        return SweepPoint(omega, P, np.array(poincare), lam_min, lam_max, metrics.impact, x,
                          metrics, meshes=_metrics.mesh_records(metrics))
    records = _record_meshes(system, times, dense, lam_min, lam_max)
    impact = -1 if not records else int(_metrics.train_state(r["impact_state"] for r in records)[0])
    return SweepPoint(omega, P, np.array(poincare), lam_min, lam_max, impact, x, None,
                      meshes=records)


def _record_meshes(system, tau, x, lam_min, lam_max):
    """The ``meshes`` records of a point without a period: the extremes of each mesh over
    the recorded window (the first mesh's from the integrator's located extrema, the
    others' from the dense samples) and the impact state they give; no duty
    coefficients or load (None)."""
    n = system.ndof
    out = []
    for j, mesh in enumerate(system.meshes):
        lo, hi = (lam_min, lam_max) if j == 0 else \
            _metrics.extremes(tau, x[:, mesh.dof], x[:, n + mesh.dof])
        out.append(dict(lam_min=lo, lam_max=hi, impact_state=_metrics.impact_state(lo, mesh.b),
                        nmdc=None, bmdc=None, dlc=None))
    return out


def sweep(system, omega, *, direction="up", x0=None, options=None):
    """Brute-force bifurcation sweep over ``omega``.

    Each frequency starts from the last one's end state (a transient of
    ``options.transient_next`` periods); the first, and any after a point whose integration
    failed or whose motion grows without bound (:func:`unbounded`), from ``x0`` or the
    static equilibrium with the full ``options.transient``.

    Parameters
    ----------
    system : System
    omega : array_like, shape (k,)
        Frequencies (positive); sorted into the sweep direction.
    direction : {"up", "down"}
    x0 : array_like, shape (2n,), optional
        Start state at the first frequency (default: the static equilibrium).
    options : SweepOptions, optional

    Returns
    -------
    SweepResult
    """
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' or 'down', got {direction!r}")
    grid = np.atleast_1d(np.asarray(omega, dtype=float))
    if grid.ndim != 1 or grid.size == 0:
        raise ValueError(f"omega must be a non-empty 1-D array, got shape {grid.shape}")
    for w in grid:
        check_omega(w)
    grid = np.sort(grid) if direction == "up" else np.sort(grid)[::-1]
    opts = options or SweepOptions()
    n = system.ndof
    x = static_state(system) if x0 is None else np.asarray(x0, dtype=float)
    if x.shape != (2 * n,):
        raise ValueError(f"x0 must have shape ({2 * n},), got {x.shape}")
    points = []
    rest = True          # x is the static equilibrium: the point takes the full transient
    for w in grid:
        transient = opts.transient if rest else opts.transient_next
        try:
            pt = _point(system, float(w), x, transient, opts)
        except IntegrationError as err:
            pt = _failed_point(float(w), x, str(err))
        points.append(pt)
        rest = not pt.success           # after a failed or unbounded point: again from rest
        x = pt.state if pt.success else static_state(system)
    return SweepResult(points, direction, system.name)


@dataclass
class PhasePortrait:
    """Phase-portrait and Poincaré-map data of one operating point.

    Attributes
    ----------
    tau, lam, dlam : ndarray, shape (k,)
        The trajectory after the transient.
    poincare_lam, poincare_dlam : ndarray, shape (periods,)
        The section at ``tau = n T``.
    success, status, message
        Always a success: a failed integration raises
        :class:`~hbgear.errors.IntegrationError`.
    """

    omega: float
    tau: np.ndarray
    lam: np.ndarray
    dlam: np.ndarray
    poincare_lam: np.ndarray
    poincare_dlam: np.ndarray
    period: int
    b: float | None = None
    success: bool = True
    status: int = SUCCESS
    message: str = "integration finished"

    def plot(self, ax=None, **kwargs):
        from ..plots import phase_portrait as _plot
        return _plot(self, ax=ax, **kwargs)


def phase_portrait(system, omega, *, x0=None, transient=TRANSIENT_FIRST, periods=64,
                   samples_per_period=128, coordinate=None, options=None):
    """Trajectory and Poincaré points of ``coordinate`` (default ``lam``) after a transient."""
    omega = check_omega(omega)
    periods = check_int("periods", periods, 1)
    transient = check_int("transient", transient, 0)
    n = system.ndof
    if coordinate is None:
        dof = system.mesh.dof if system.mesh is not None else 0
    elif coordinate in system.dof_names:
        dof = system.dof_names.index(coordinate)
    else:
        raise ValueError(f"coordinate must be one of {system.dof_names}, got {coordinate!r}")
    flow = Flow(system, omega, options)
    T = flow.period
    x = static_state(system) if x0 is None else np.asarray(x0, dtype=float)
    if transient:
        x, _ = flow.advance(x, 0.0, transient * T)
    tau = T * np.arange(periods * samples_per_period + 1) / samples_per_period
    _, xs = flow.advance(x, 0.0, periods * T, tau)
    sec = xs[::samples_per_period]
    P = detect_period(sec[1:], min(PMAX, periods - 1)) if periods > 1 else 0
    b = system.mesh.b if system.mesh is not None else None
    return PhasePortrait(omega, tau, xs[:, dof], xs[:, n + dof], sec[:, dof], sec[:, n + dof], P, b)
