"""CPNF (continuation, Poincaré map, Newton-Raphson, Floquet) continuation of periodic
orbits along a parameter: the method of section 3.2 of *Parametric Solution Domain
Structures for Bifurcation and Non-Meshing Dynamic Characteristics of Miter Gear Systems*
(docs: Theory, shooting).

Along :math:`p` (``Omega`` by default, or any field of ``system.params``) the
orbits solve :math:`G(X_0, p) = X_0 - \\Phi_{PT}(X_0; p) = 0`, with
:math:`G_X = I - M` from the variational equations and
:math:`G_p = -d\\Phi/dp` from the sensitivity equation
(:mod:`hbgear.shooting.periodmap`). Two methods:

``"natural"``
    The CPNF tangent predictor in the parameter,

    .. math:: X_{k+1}^{(0)} = X_k - G_X^{-1} G_p\\, \\Delta p

    (from the second step on, the Hermite extrapolation of the last three
    points and their tangents), then a quasi-Newton corrector at fixed
    :math:`p_{k+1}`: the inverse of :math:`G_X` extrapolated from the last
    two points, good Broyden updates, state-only integrations (full Newton if
    it stalls). The monodromy and the sensitivity are integrated once per
    point, at the corrected orbit, and certify its last correction by the
    linear model (:meth:`~hbgear.shooting.periodmap.PeriodMap.correct`, one
    compiled call): from a good predictor a step costs one state run and one
    tangent run. The step adapts to the corrector's iterations; the
    method stops at a fold, where :math:`G_X` is singular.
``"arclength"`` (default)
    Pseudo-arclength continuation of :math:`G = 0` by
    :func:`hbgear.continuation.continuation` with the residual
    ``(G, G_X, G_p)``: the same tangent, a bordered corrector, and it
    passes folds.

The Floquet multipliers, the extremes of ``lam`` and (for gears) the impact
and duty metrics are recorded at every point; :mod:`hbgear.shooting.bifurcations`
then locates the SN, PD, NS and grazing points and switches branch at PD.
"""
from __future__ import annotations

import math
import dataclasses
from dataclasses import InitVar, dataclass, field

import numpy as np

from ..continuation import ContinuationOptions
from ..defaults import CPNF_METHODS, PMAX
from ..timedomain import static_state
from .bifurcations import detect_special_points, switch_branches
from .branch import empty_branch
from .orbit import ShootingError, ShootingOptions, periodic_orbit
from .periodmap import OMEGA, ParameterFamily
from .tracer import trace

METHODS = CPNF_METHODS
KINDS = ("sn", "pd", "ns", "grazing")
DEFAULT_DS = 0.01        # first step
STEP_FIELDS = ("ds", "ds_min", "ds_max", "max_steps", "target_iter")   # the shorthands


def default_continuation():
    """The step control of :class:`CPNFOptions` by default: first step 0.01, steps in
    ``[1e-5, 0.05]``, 2000 steps, 3 corrector iterations aimed at."""
    return ContinuationOptions(ds=DEFAULT_DS, ds_min=1e-5, ds_max=0.05, max_steps=2000,
                               target_iter=3)


@dataclass(frozen=True)
class CPNFOptions:
    """Options of :func:`continue_orbit`.

    Parameters
    ----------
    method : {"arclength", "natural"}
    continuation : ContinuationOptions
        The step control: ``ds``, ``ds_min``, ``ds_max`` (first, smallest and largest
        step: in the parameter for ``"natural"``, in the scaled arclength
        (:mod:`hbgear.continuation`) for ``"arclength"``), ``max_steps`` and
        ``target_iter`` (corrector iterations the step adapts to); the arclength
        continuation also takes ``grow``, ``shrink``, ``corners`` and the norm bounds
        from it.  Its corrector tolerance, iteration limit, scale and fold location
        follow ``shooting``, ``detect`` and ``locate_tol``.  Default
        :func:`default_continuation`.
    ds, ds_min, ds_max, max_steps, target_iter
        Shorthands: given, they replace the field of ``continuation`` (and read back as
        properties).  A ``ds_max`` below the held first step also lowers ``ds`` to it.
    shooting : ShootingOptions
        Newton tolerance, integrator, stability tolerance, metrics.
    detect : tuple of str
        Special points to look for, among ``"sn", "pd", "ns", "grazing"``.
    locate_tol : float
        Special points are located to this accuracy in the parameter.
    switch : bool
        At each PD point start and continue the period-doubled branch
        (recursively, while the period stays <= ``pmax``).
    pmax : int
        Largest period followed by branch switching (the I/P maps of the papers
        reach 32).
    """

    method: str = "arclength"
    continuation: ContinuationOptions = field(default_factory=default_continuation)
    ds: InitVar[float | None] = None
    ds_min: InitVar[float | None] = None
    ds_max: InitVar[float | None] = None
    max_steps: InitVar[int | None] = None
    target_iter: InitVar[int | None] = None
    shooting: ShootingOptions = field(default_factory=ShootingOptions)
    detect: tuple = KINDS
    locate_tol: float = 1e-7
    switch: bool = False
    pmax: int = PMAX

    def __post_init__(self, ds, ds_min, ds_max, max_steps, target_iter):
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {self.method!r}")
        if not isinstance(self.continuation, ContinuationOptions):
            raise ValueError(f"continuation must be a ContinuationOptions, got {self.continuation!r}")
        given = dict(ds=ds, ds_min=ds_min, ds_max=ds_max, max_steps=max_steps,
                     target_iter=target_iter)
        for name in ("ds", "ds_min", "ds_max", "locate_tol"):
            v = self.locate_tol if name == "locate_tol" else given[name]
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"{name} must be finite and > 0, got {v!r}")
        for name in ("max_steps", "target_iter", "pmax"):
            v = self.pmax if name == "pmax" else given[name]
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        changes = {k: v for k, v in given.items() if v is not None}
        if changes:
            if ds is None:
                changes["ds"] = min(self.continuation.ds, changes.get("ds_max", self.continuation.ds_max))
            merged = {k: changes.get(k, getattr(self.continuation, k)) for k in STEP_FIELDS}
            if not merged["ds_min"] <= merged["ds"] <= merged["ds_max"]:
                raise ValueError(f"need ds_min <= ds <= ds_max, got {merged['ds_min']!r}, "
                                 f"{merged['ds']!r}, {merged['ds_max']!r}")
            object.__setattr__(self, "continuation", dataclasses.replace(self.continuation, **changes))
        object.__setattr__(self, "detect", tuple(self.detect))
        bad = [k for k in self.detect if k not in KINDS]
        if bad:
            raise ValueError(f"detect must be a subset of {KINDS}, got {self.detect!r}")
        if not isinstance(self.shooting, ShootingOptions):
            raise ValueError(f"shooting must be a ShootingOptions, got {self.shooting!r}")


def _step_property(name):
    return property(lambda self: getattr(self.continuation, name),
                    doc=f"``continuation.{name}`` (the shorthand read back).")


for _name in STEP_FIELDS:       # after the dataclass: the InitVars' defaults stay None
    setattr(CPNFOptions, _name, _step_property(_name))
del _name


def continue_orbit(system, start, end, *, param=OMEGA, omega=None, period=1, guess=None,
                   options=None, throw=True):
    """Continue a periodic orbit of ``system`` from ``p = start`` to ``p = end``.

    Parameters
    ----------
    system : System
        The model (for ``param != "omega"`` its other parameters stay fixed;
        each point rebuilds it with ``system.replace(param=p)``).
    start, end : float
        Parameter range, ``start != end`` (either order).
    param : str
        ``"omega"`` (default) or a field of ``system.params``.
    omega : float, optional
        Fixed excitation frequency, required when ``param`` is not ``"omega"``.
    period : int or None
        ``P`` of the orbit; None detects it after a transient at ``start``.  With ``P``
        and no ``guess`` the first orbit is solved at period ``P`` from the static state,
        even where the attractor there has another period.
    guess : array_like, shape (2n,), optional
        Initial state at ``start``; default the static equilibrium (or the
        end of the transient).
    options : CPNFOptions, optional
    throw : bool
        Raise :class:`~hbgear.errors.ShootingError` (``err.result`` the failed branch or
        first orbit) when the branch fails (``success=False``: the first orbit is not
        found, or the continuation stops before ``end``); ``False`` returns the branch
        with ``success=False``, its ``status`` and ``message``.

    Returns
    -------
    OrbitBranch
    """
    opts = CPNFOptions() if options is None else options
    if not isinstance(opts, CPNFOptions):
        raise ValueError(f"options must be a CPNFOptions, got {options!r}")
    for name, v in (("start", start), ("end", end)):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or not math.isfinite(v):
            raise ValueError(f"{name} must be a finite number, got {v!r}")
    if start == end:
        raise ValueError(f"end must differ from start, got start = end = {start!r}")
    if param == OMEGA and (start <= 0 or end <= 0):
        raise ValueError(f"omega range must be > 0, got {start!r} to {end!r}")
    family = ParameterFamily(system, param, omega if param != OMEGA else start,
                             period or 1, opts.shooting.integrator,
                             opts.shooting.jacobian_integrator())
    sys0, omega0 = family.system_at(start), family.omega_at(start)
    if period is not None and guess is None:
        # the branch of the requested period: Newton at P from the static state, whatever
        # the period of the attractor there (periodic_orbit without a guess would solve
        # the attractor a transient reaches instead)
        guess = static_state(sys0)
    first = periodic_orbit(sys0, omega0, period, guess, options=opts.shooting, throw=False)
    if not first.success:
        msg = f"initial orbit at {param}={start!r} not found: {first.message}"
        if throw:
            raise ShootingError(msg, empty_branch(param, first.period, msg, opts.method))
        return empty_branch(param, first.period, msg, opts.method)
    if first.period != family.period:
        family = family.with_period(first.period)
    branch = trace(family, first.x0, float(start), float(end), opts,
                   detect=detect_special_points, switch=switch_branches)
    if throw and not branch.success:
        raise ShootingError(f"continuation from {param}={start!r} to {end!r} failed: "
                            f"{branch.message}", branch)
    return branch


__all__ = ["CPNFOptions", "continue_orbit", "default_continuation"]
