"""Periodic orbits by shooting, with Floquet multipliers and the impact and duty metrics.

A periodic orbit of period :math:`P T` (:math:`T = 2\\pi/\\Omega`) of the
non-autonomous system is a fixed point of the period map (docs: Theory, shooting):

.. math::

    G(X_0) = X_0 - \\Phi_{PT}(X_0) = 0, \\qquad G_X = I - M,

with the monodromy :math:`M = \\partial\\Phi/\\partial X_0` from the variational
equations (:mod:`hbgear.shooting.periodmap`).  Newton's method with a
backtracking line search on :math:`\\|G\\|` solves it.  The Floquet multipliers
are the eigenvalues of :math:`M`; the system is non-autonomous, so none of
them is trivially 1, and the orbit is stable when all lie inside the unit
circle (to ``stability_tol``).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from .. import _lapack
from .. import errors as _errors
from .. import metrics as _metrics
from ..errors import ShootingError
from ..solve import ARMIJO_C   # the sufficient-decrease constant of every line search
from ..defaults import PERIOD_RTOL, PMAX, SAMPLES_PER_PERIOD, STABILITY_TOL, TRANSIENT
from ..model.params import check_omega
from ..timedomain import (Flow, IntegrationError, IntegratorOptions, detect_period,
                          orbit_samples_and_metrics, static_state)
from .periodmap import PeriodMap

# ----------------------------------------------------------------- constants
NEWTON_TOL = 1e-10       # |G|_inf <= tol (1 + |X0|_inf): a few times the integration error of
                         # one period at rtol 1e-10 (BENCHMARKS.md: 2e-10 after 50 periods)
MAX_NEWTON_ITER = 25     # Newton converges quadratically: more means a bad guess
# Line-search halvings of the shooting Newton (down to a step of 1/256).  Not the algebraic
# solver's hbgear.solve.MAX_BACKTRACK (10, down to 1/1024): every trial point here costs the
# integration of a whole period, and a Newton direction on the period map that needs a step
# below 1/256 comes from a guess too far off to be saved by backtracking.
SHOOTING_MAX_BACKTRACK = 8
LOOSE_PERIOD_RTOL = 1e-3  # second try: a section still converging but clearly periodic
SHOOTING_RTOL = 1e-10    # integrator tolerances of the shooting (the kernel path: the grid
SHOOTING_ATOL = 1e-12    # propagators cost a build at every new frequency)
# An orbit solved at period P repeats after a divisor d of P when |X0 - Phi_{dT}(X0)|_inf <=
# MINIMAL_PERIOD_RTOL (1 + |X0|_inf): 1e4 times the Newton tolerance (the orbit's own error,
# amplified by at most a few for a moderately unstable orbit), and far below the spread of the
# section points of a genuine period-P orbit, which separate like the square root of the
# distance to their period doubling.
MINIMAL_PERIOD_RTOL = 1e-6
JACOBIAN_RTOL = 1e-8     # tolerance of the monodromy and sensitivity integrations: multipliers
                         # to ~1e-8 (BENCHMARKS.md), 100x inside the stability tolerance, at
                         # 0.6x the steps of 1e-10; the map itself keeps SHOOTING_RTOL

# status codes (hbgear.errors): >= 0 is success
CONVERGED = _errors.SUCCESS
NOT_CONVERGED = _errors.MAX_ITER_REACHED
SINGULAR = _errors.SINGULAR_JACOBIAN
INTEGRATION_FAILED = _errors.INTEGRATION_FAILED
NO_PERIOD = _errors.NO_PERIOD
PERIOD_DIFFERS = _errors.PERIOD_DIFFERS
STATUS_NAMES = {CONVERGED: "converged", PERIOD_DIFFERS: "converged, another period than requested",
                NOT_CONVERGED: "not converged",
                SINGULAR: "singular Jacobian", INTEGRATION_FAILED: "integration failed",
                NO_PERIOD: "no period detected"}


def _default_integrator():
    return IntegratorOptions(rtol=SHOOTING_RTOL, atol=SHOOTING_ATOL, propagator=False)


@dataclass(frozen=True)
class ShootingOptions:
    """Options of :func:`periodic_orbit` and of the continuation.

    Parameters
    ----------
    tol : float
        Newton stops when :math:`\\|G\\|_\\infty \\le tol\\,(1 + \\|X_0\\|_\\infty)`.
    max_iter : int
        Newton iterations.
    integrator : IntegratorOptions
        Tolerances of the integration of the map and its derivatives.
    transient : int
        Periods integrated before the period is detected (no ``period`` given).
    pmax : int
        Largest period detected.
    period_rtol : float
        Repetition tolerance of the detection (:func:`hbgear.timedomain.detect_period`).
    samples_per_period : int
        Dense samples per period for the metrics and the time series.
    stability_tol : float
        An orbit is stable when :math:`\\max |\\mu| \\le 1 + stability\\_tol`.
    metrics : bool
        Compute NMDC, BMDC and DLC (gear models) from dense samples.
    jacobian_rtol : float
        Relative tolerance of the integrations that carry the monodromy and
        the sensitivity (never tighter than ``integrator.rtol``; ``atol``
        scales with it).  Newton's residual and the orbit itself are always
        integrated at ``integrator``'s tolerance.
    """

    tol: float = NEWTON_TOL
    max_iter: int = MAX_NEWTON_ITER
    integrator: IntegratorOptions = field(default_factory=_default_integrator)
    transient: int = TRANSIENT
    pmax: int = PMAX
    period_rtol: float = PERIOD_RTOL
    samples_per_period: int = SAMPLES_PER_PERIOD
    stability_tol: float = STABILITY_TOL
    metrics: bool = True
    jacobian_rtol: float = JACOBIAN_RTOL

    def __post_init__(self):
        for name in ("tol", "period_rtol", "stability_tol", "jacobian_rtol"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"{name} must be finite and > 0, got {v!r}")
        for name, low in (("max_iter", 1), ("transient", 0), ("pmax", 1), ("samples_per_period", 8)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")
        if not isinstance(self.integrator, IntegratorOptions):
            raise ValueError(f"integrator must be an IntegratorOptions, got {self.integrator!r}")
        if not isinstance(self.metrics, bool):
            raise ValueError(f"metrics must be a bool, got {self.metrics!r}")
        if self.jacobian_rtol > 1e-4:
            raise ValueError(f"jacobian_rtol must be <= 1e-4, got {self.jacobian_rtol!r}")

    def jacobian_integrator(self):
        """The :class:`IntegratorOptions` of the tangent integrations."""
        i = self.integrator
        if self.jacobian_rtol <= i.rtol:
            return i
        f = self.jacobian_rtol / i.rtol
        return dataclasses.replace(i, rtol=self.jacobian_rtol, atol=i.atol * f)


@dataclass
class OrbitResult:
    """A periodic orbit found by shooting.

    Attributes
    ----------
    x0 : ndarray, shape (2n,)
        State ``[q, q']`` at ``tau = 0`` (phase 0 of the excitation).
    omega : float
    period : int
        ``P``: the orbit repeats after ``P T``, and after no shorter multiple of
        ``T`` (the minimal period; the label is built from it).
    success, status, message, nit
        Newton's outcome (``status`` one of ``STATUS_NAMES``) and iterations.
        ``status`` is ``PERIOD_DIFFERS`` (a success) when ``period`` is not the
        requested one; ``message`` then says why.
    requested_period : int or None
        The ``period`` argument of :func:`periodic_orbit` (None without one).
    residual : float
        :math:`\\|G(X_0)\\|_\\infty`.
    multipliers : ndarray of complex, shape (2n,)
        Floquet multipliers, by decreasing modulus.
    stable : bool
        :math:`\\max |\\mu| \\le 1 + \\text{stability\\_tol}`.
    monodromy : ndarray, shape (2n, 2n)
    metrics : PeriodicMetrics or None
        Impact state, NMDC, BMDC and DLC (gear models, i.e. with ``system.mesh``).
    impact_state : int
        0, 1, 2 (-1 without a mesh); ``label`` is ``"I/P"`` (e.g. ``"1/1"``,
        ``"0*/2"`` when grazing), None without a mesh.  For a train with several
        meshes, the most severe mesh's (:func:`hbgear.metrics.train_state`); the
        per-mesh metrics are ``metrics.meshes``.
    lam_min, lam_max : float
        Extremes of ``lam`` (of the first DOF without a mesh) over the orbit.
    nmdc, bmdc, dlc : float
        NaN without a mesh.
    tau, x : ndarray or None
        Time series ``(k,)`` and ``(k, 2n)`` over one whole orbit, on request.
    """

    x0: np.ndarray
    omega: float
    period: int
    success: bool
    status: int
    message: str
    nit: int
    residual: float
    multipliers: np.ndarray
    stable: bool
    monodromy: np.ndarray | None
    metrics: _metrics.PeriodicMetrics | None = None
    impact_state: int = -1
    label: str | None = None
    lam_min: float = float("nan")
    lam_max: float = float("nan")
    nmdc: float = float("nan")
    bmdc: float = float("nan")
    dlc: float = float("nan")
    tau: np.ndarray | None = None
    x: np.ndarray | None = None
    nfev: int = 0
    requested_period: int | None = None

    @property
    def period_mismatch(self):
        """True when a period was requested and the orbit found has another one."""
        return self.requested_period is not None and self.period != self.requested_period

    @property
    def max_multiplier(self):
        """:math:`\\max |\\mu|` (NaN if unknown)."""
        return float(np.max(np.abs(self.multipliers))) if self.multipliers.size else float("nan")

    def to_dict(self):
        """JSON-ready dict with the keys of ``hbgear orbit --json``."""
        def num(v):
            v = float(v)
            return v if math.isfinite(v) else None
        d = dict(success=bool(self.success), status=int(self.status), message=self.message,
                 omega=float(self.omega), period=int(self.period),
                 impact_state=int(self.impact_state), label=self.label,
                 lam_min=num(self.lam_min), lam_max=num(self.lam_max), nmdc=num(self.nmdc),
                 bmdc=num(self.bmdc), dlc=num(self.dlc), stable=bool(self.stable),
                 multipliers=[[float(m.real), float(m.imag)] for m in self.multipliers],
                 nit=int(self.nit), residual=num(self.residual),
                 x0=[float(v) for v in self.x0],
                 requested_period=(None if self.requested_period is None
                                   else int(self.requested_period)),
                 period_mismatch=bool(self.period_mismatch))
        if self.metrics is not None:
            d["impact_label"] = self.metrics.impact_state
        d["meshes"] = _metrics.mesh_records(self.metrics) if self.metrics is not None else []
        return d


def floquet(monodromy):
    """Floquet multipliers of a monodromy matrix, by decreasing modulus (ties by angle);
    a real array where they all are real (as :func:`numpy.linalg.eigvals` gives them)."""
    return sorted_multipliers(_lapack.eigvals(np.ascontiguousarray(monodromy, dtype=float)))


def sorted_multipliers(mu):
    """Multipliers ``mu`` in :func:`floquet`'s order (decreasing modulus, ties by angle),
    real where they all are."""
    mu = np.asarray(mu)
    if np.iscomplexobj(mu) and not mu.imag.any():
        mu = mu.real
    order = np.lexsort((np.angle(mu), -np.abs(mu)))
    return mu[order]


def is_stable(multipliers, tol=STABILITY_TOL):
    return bool(multipliers.size == 0 or np.max(np.abs(multipliers)) <= 1.0 + tol)


@dataclass
class NewtonOutcome:
    x: np.ndarray
    value: object          # MapValue at x (with the monodromy)
    success: bool
    status: int
    message: str
    nit: int
    residual: float


def _norm(v):
    return float(np.max(np.abs(v)))


def newton(pmap, x0, tol=NEWTON_TOL, max_iter=MAX_NEWTON_ITER, *, line_search=True):
    """Solve :math:`X - \\Phi(X) = 0` by Newton's method, with backtracking or undamped.

    Parameters
    ----------
    pmap : PeriodMap
    x0 : ndarray, shape (2n,)
    tol : float
    max_iter : int
    line_search : bool
        Backtrack along the Newton step until :math:`|G|` decreases (Armijo), for a
        guess from afar (the default).  Without it the steps are undamped and the
        iteration gives up as soon as :math:`|G|` stops shrinking: for a close guess
        (a continuation predictor, a transient's section point), where each trial of a
        line search would cost a monodromy and a guess that needs one is better
        replaced by a transient.

    Returns
    -------
    NewtonOutcome
        Never raises for non-convergence; ``value`` holds the map (with the
        monodromy) at the returned ``x``.
    """
    if not line_search:
        return _undamped_newton(pmap, x0, tol, max_iter)
    x = np.array(x0, dtype=float)
    n2 = x.size
    try:
        v = pmap(x, 1)
    except IntegrationError as err:
        return NewtonOutcome(x, None, False, INTEGRATION_FAILED, f"at the initial guess: {err}", 0,
                             float("nan"))
    G = x - v.x1
    g = _norm(G)
    eye = np.eye(n2)
    for it in range(1, max_iter + 1):
        if g <= tol * (1.0 + _norm(x)):
            return NewtonOutcome(x, v, True, CONVERGED, f"converged: |G| = {g:.3g} after {it - 1} "
                                 "iterations", it - 1, g)
        try:
            d = np.linalg.solve(eye - v.monodromy, -G)
        except np.linalg.LinAlgError:
            return NewtonOutcome(x, v, False, SINGULAR, f"I - M is singular at iteration {it}",
                                 it, g)
        if not np.all(np.isfinite(d)):
            return NewtonOutcome(x, v, False, SINGULAR, f"I - M is singular at iteration {it}", it, g)
        alpha = 1.0
        for _ in range(SHOOTING_MAX_BACKTRACK + 1):
            xt = x + alpha * d
            try:
                vt = pmap(xt, 1)
            except IntegrationError:
                alpha *= 0.5
                continue
            Gt = xt - vt.x1
            gt = _norm(Gt)
            if gt <= (1.0 - ARMIJO_C * alpha) * g or gt <= tol * (1.0 + _norm(xt)):
                break
            alpha *= 0.5
        else:
            return NewtonOutcome(x, v, False, NOT_CONVERGED, f"line search failed at iteration {it} "
                                 f"(|G| = {g:.3g})", it, g)
        x, v, G, g = xt, vt, Gt, gt
    if g <= tol * (1.0 + _norm(x)):
        return NewtonOutcome(x, v, True, CONVERGED, f"converged: |G| = {g:.3g} after {max_iter} "
                             "iterations", max_iter, g)
    return NewtonOutcome(x, v, False, NOT_CONVERGED, f"not converged after max_iter={max_iter} "
                         f"iterations: |G| = {g:.3g} > tol {tol:g} (1 + |x0|)", max_iter, g)


def _undamped_newton(pmap, x0, tol, max_iter):
    """:func:`newton` without the line search: stops when :math:`|G|` stops shrinking."""
    x = np.array(x0, dtype=float)
    try:
        v = pmap(x, 1)
    except IntegrationError as err:
        return NewtonOutcome(x, None, False, INTEGRATION_FAILED, f"at the initial guess: {err}", 0,
                             float("nan"))
    g_old = np.inf
    for it in range(max_iter + 1):
        G = x - v.x1
        g = _norm(G)
        if g <= tol * (1.0 + _norm(x)):
            return NewtonOutcome(x, v, True, CONVERGED, f"converged: |G| = {g:.3g} after {it} "
                                 "iterations", it, g)
        if not np.isfinite(g) or g >= g_old or it == max_iter:
            return NewtonOutcome(x, v, False, NOT_CONVERGED, f"|G| = {g:.3g} stopped shrinking "
                                 f"at iteration {it} (undamped Newton)", it, g)
        try:
            x = x + np.linalg.solve(np.eye(x.size) - v.monodromy, -G)
        except np.linalg.LinAlgError:
            return NewtonOutcome(x, v, False, SINGULAR, f"I - M is singular at iteration {it}", it, g)
        g_old = g
        try:
            v = pmap(x, 1)
        except IntegrationError as err:
            return NewtonOutcome(x, None, False, INTEGRATION_FAILED, f"at iteration {it + 1}: {err}",
                                 it + 1, g)
    return NewtonOutcome(x, v, False, NOT_CONVERGED, "not converged", max_iter, g_old)


def _check_period(period):
    if isinstance(period, bool) or not isinstance(period, (int, np.integer)) or period < 1:
        raise ValueError(f"period must be an integer >= 1, got {period!r}")
    return int(period)


def _transient_guess(system, omega, x, opts):
    """Integrate a transient, then detect the period; returns ``(period, state)``."""
    flow = Flow(system, omega, IntegratorOptions(rtol=opts.integrator.rtol, atol=opts.integrator.atol))
    T = flow.period
    if opts.transient:
        x, _ = flow.advance(x, 0.0, opts.transient * T)
    R = 2 * opts.pmax
    x, section = flow.advance(x, 0.0, R * T, T * np.arange(R + 1))
    P = detect_period(section[1:], opts.pmax, opts.period_rtol)
    if P == 0:
        P = detect_period(section[1:], opts.pmax, LOOSE_PERIOD_RTOL)
    return P, x


def orbit_result(system, pmap, out, opts, samples=False):
    """An :class:`OrbitResult` from a Newton outcome (multipliers, metrics, samples)."""
    omega, P = pmap.omega, pmap.period
    v = out.value
    mu = floquet(v.monodromy) if v is not None and v.monodromy is not None else np.zeros(0, complex)
    res = OrbitResult(x0=out.x, omega=omega, period=P, success=out.success, status=out.status,
                      message=out.message, nit=out.nit, residual=out.residual, multipliers=mu,
                      stable=bool(out.success and is_stable(mu, opts.stability_tol)),
                      monodromy=None if v is None else v.monodromy, nfev=pmap.nfev)
    if v is not None:
        res.lam_min, res.lam_max = v.lam_min, v.lam_max
    if not out.success:
        res.stable = False
        return res
    want = samples or (opts.metrics and system.mesh is not None)
    if want:
        flow = pmap.flow(0)
        tau, xs, m = orbit_samples_and_metrics(flow, out.x, P, opts.samples_per_period)
        if samples:
            res.tau, res.x = tau, xs
        if system.mesh is not None and opts.metrics:
            res.metrics = m
            res.lam_min, res.lam_max = m.lam_min, m.lam_max
            res.nmdc, res.bmdc, res.dlc = m.nmdc, m.bmdc, m.dlc
    if system.mesh is not None:
        if res.metrics is not None:
            res.impact_state, res.label = res.metrics.impact, res.metrics.label
        else:
            state = _metrics.impact_state(res.lam_min, system.mesh.b)
            res.impact_state, res.label = int(state[0]), _metrics.label(state, P)
    return res


def _minimal_period(pmap, x, opts):
    """The smallest divisor ``d`` of the map's period after which the orbit from ``x`` repeats.

    Parameters
    ----------
    pmap : PeriodMap
        The period map at which ``x`` is a fixed point.
    x : ndarray, shape (2n,)
    opts : ShootingOptions

    Returns
    -------
    int
        ``d`` with :math:`\\|X_0 - \\Phi_{dT}(X_0)\\|_\\infty \\le`
        ``MINIMAL_PERIOD_RTOL`` :math:`(1 + \\|X_0\\|_\\infty)`, else the map's period.
    """
    P = pmap.period
    if P == 1:
        return 1
    flow = pmap.flow(0)
    T = 2 * math.pi / pmap.omega
    scale = MINIMAL_PERIOD_RTOL * (1.0 + _norm(x))
    for d in range(1, P):
        if P % d:
            continue
        try:
            flow.reset(x)
            xd, _ = flow.advance(np.array(x, dtype=float), 0.0, d * T)
        except IntegrationError:
            continue
        if _norm(x - xd) <= scale:
            return d
    return P


def _solve(system, omega, P, x, opts):
    """Newton at period ``P`` from ``x``, then reduced to the orbit's minimal period.

    Returns ``(pmap, outcome, note)``; ``note`` is "" or says that the orbit solved
    at period ``P`` repeats after fewer periods.
    """
    pmap = PeriodMap(system, omega, P, opts.integrator, jacobian=opts.jacobian_integrator())
    out = newton(pmap, x, opts.tol, opts.max_iter)
    if not out.success or P == 1:
        return pmap, out, ""
    d = _minimal_period(pmap, out.x, opts)
    if d == P:
        return pmap, out, ""
    short = PeriodMap(system, omega, d, opts.integrator, jacobian=opts.jacobian_integrator())
    out_d = newton(short, out.x, opts.tol, opts.max_iter)
    if not out_d.success:     # keep the orbit at P: still an orbit, with its monodromy
        return pmap, out, ""
    return short, out_d, (f"the orbit solved at period {P} repeats after {d} "
                          f"period{'s' if d > 1 else ''}: its minimal period is {d}")


def periodic_orbit(system, omega, period=None, guess=None, *, options=None, throw=True,
                   samples=False):
    """The periodic orbit of ``system`` at ``omega`` by shooting.

    The orbit is reported with its minimal period: an orbit solved at
    period ``P`` that repeats after a divisor ``d`` of ``P``
    (:math:`\\|X_0 - \\Phi_{dT}(X_0)\\|` below ``MINIMAL_PERIOD_RTOL``) has
    ``period = d`` and the label ``I/d``.

    Parameters
    ----------
    system : System
    omega : float
        Excitation frequency (> 0).
    period : int, optional
        ``P``, the requested period.  Without ``guess``, the orbit is solved
        from the attractor that a transient of ``options.transient`` periods
        from the static equilibrium reaches, as without ``period``; when that
        attractor's period is not ``P`` the attractor is returned with
        ``status = PERIOD_DIFFERS``, ``period_mismatch`` True and a message
        that says so (pass a ``guess`` to solve for another orbit of period
        ``P``).  When the transient settles on no period up to
        ``options.pmax``, Newton at ``P`` starts from its end.  With
        ``guess``, Newton at ``P`` starts from it.  Default (no ``period``):
        the period detected on the Poincaré section after the transient.
    guess : array_like, shape (2n,), optional
        Initial state at ``tau = 0`` of Newton (with ``period``) or of the
        transient (without it); default the static equilibrium.
    options : ShootingOptions, optional
    throw : bool
        Raise :class:`ShootingError` when Newton fails (default); with
        ``False`` the failed result is returned (``success`` False).
    samples : bool
        Attach the time series ``tau, x`` of one whole orbit.

    Returns
    -------
    OrbitResult

    Raises
    ------
    ValueError
        On invalid arguments.
    ShootingError
        With ``throw=True``, when no period is detected or Newton fails.
    """
    omega = check_omega(omega)
    opts = ShootingOptions() if options is None else options
    if not isinstance(opts, ShootingOptions):
        raise ValueError(f"options must be a ShootingOptions, got {options!r}")
    requested = None if period is None else _check_period(period)
    n2 = 2 * system.ndof
    if guess is None:
        x = static_state(system)
    else:
        x = np.array(guess, dtype=float)
        if x.shape != (n2,) or not np.all(np.isfinite(x)):
            raise ValueError(f"guess must be a finite array of shape ({n2},), got {np.shape(guess)}")
    notes = []
    if requested is not None and guess is not None:
        P = requested
    else:
        try:
            P, x = _transient_guess(system, omega, x, opts)
        except IntegrationError as err:
            P, x = 0, x
            msg = f"the transient failed: {err}"
        else:
            msg = f"no period up to pmax={opts.pmax} after a transient of {opts.transient} periods"
        if P == 0 and requested is not None:
            notes.append(f"{msg}; solved for the requested period {requested} from the end of "
                         "the transient")
            P = requested
        elif P == 0:
            res = OrbitResult(x0=x, omega=omega, period=0, success=False, status=NO_PERIOD,
                              message=msg, nit=0, residual=float("nan"),
                              multipliers=np.zeros(0, complex), stable=False, monodromy=None)
            if throw:
                raise ShootingError(msg, res)
            return res
    pmap, out, note = _solve(system, omega, P, x, opts)
    if note:
        notes.append(note)
    res = orbit_result(system, pmap, out, opts, samples)
    res.requested_period = requested
    if not res.success:
        if notes:
            res.message = f"{res.message} ({'; '.join(notes)})"
        if throw:
            raise ShootingError(f"shooting failed at omega={omega:g}, period {P}: {res.message}",
                                res)
        return res
    if res.period_mismatch:
        res.status = PERIOD_DIFFERS
        if guess is None and P != requested:
            notes.insert(0, f"period {requested} was requested, but the attractor that a "
                         f"transient of {opts.transient} periods reaches has period {res.period} "
                         f"(label {res.label}); pass guess= to solve for another orbit of "
                         f"period {requested}")
        else:
            notes.insert(0, f"period {requested} was requested, but the orbit found has "
                         f"minimal period {res.period} (label {res.label})")
    if notes:
        res.message = f"{res.message}; {'; '.join(notes)}"
    return res
