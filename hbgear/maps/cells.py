"""Cell-stepping CPNF (continuation, Poincaré map, Newton-Raphson, Floquet) rows: one
continuation step per cell, the cell mapping of section 3.4 of *Parametric Solution Domain
Structures for Bifurcation and Non-Meshing Dynamic Characteristics of Miter Gear Systems*.

The cells of a row are visited in the sweep direction.  While a stable
periodic orbit is being followed (a *track*, period ``P``), the next cell
costs one continuation step at the cell's parameter value:

1. predict the orbit by extrapolating the last (up to three) cells of the
   track, quadratically in the parameter;
2. correct it by quasi-Newton on :math:`G(X) = X - \\Phi_{PT}(X)`
   (:meth:`hbgear.shooting.periodmap.PeriodMap.correct`: the inverse of
   :math:`G_X = I - M` from the previous cell, good-Broyden updates,
   state-only integrations), falling back to Newton;
3. integrate the monodromy once at the converged orbit: the Floquet
   multipliers, the stability and the inverse Jacobian for the next cell;
4. the metrics (I, NMDC, BMDC, DLC) from dense samples of the orbit.

The cell's label and metrics are then those of a converged shooting solve,
exactly as :func:`~hbgear.shooting.periodic_orbit` gives them.  With
``MapOptions(observed=True)`` (the default) the rows along ``Omega`` solve and step
their orbits on the model's observed system (:func:`hbgear.shooting.observed_system`,
4 states of the gear's 14): the observed coordinates' motion is closed, and the rest
of the state is a linear filter of it, so each cell's orbit is completed to the
model's state by one period of the model from its observed state, and its multipliers
by the unobservable modes' (:func:`_recorded`).

When the orbit turns unstable, the kind of the event is read from the
multiplier that left the unit circle (``pd`` through -1, ``sn`` through +1,
``ns`` a complex pair; a corrector that fails past a fold is an ``sn``).  At
a PD the period-``2P`` orbit is looked for next to the unstable one, along the
eigenvector of the multiplier below -1.  Otherwise, and when that fails, the
cell is seeded by a transient from the previous cell's state (the attractor a
sweep lands on) with period detection up to ``pmax``; a periodic seed starts a
new track, and a cell with no periodic attractor is labelled by its largest
Lyapunov exponent (adaptive length, on the grid propagators): ``QP``, ``C``,
or ``P`` when negative (periodic above ``pmax``).  A ``QP`` reading with a negative
exponent is checked first for a weakly attracting orbit (its exponent
``ln |mu| / (P T)`` inside the zero band): a Poincare section of ``2 pmax`` more
periods gives a period, a shooting solve an orbit, and a stable one labels the cell
and starts a track.  A motion that grows without bound (a parametric instability of
the stiffness modulation, its state past :func:`hbgear.timedomain.unbounded`'s bound)
is labelled ``unbounded``, and the next cell starts from rest.

Special points found between two cells (kind, position, bracket) are placed
by linear interpolation between the cells: of the critical multiplier's
modulus for ``pd``, ``sn`` and ``ns``, of ``lam_min`` for ``grazing``
(a change of the impact state), on every mesh of a gear train (each grazing point
names its mesh).  With ``MapOptions(locate=True)`` each is
located instead to ``CPNFOptions.locate_tol`` by a short pseudo-arclength
continuation over its bracket (:func:`hbgear.shooting.tracer.trace`).
"""
from __future__ import annotations

import copy
import dataclasses
import functools
from dataclasses import dataclass, field

import numpy as np

from ..hb.reduction import observable_split
from ..shooting.corrector import inverse_jacobian
from ..shooting.stepping import correct_step, predict
from ..shooting.tracer import trace
from ..shooting.bifurcations import (CELL_SWITCH_RUNGS, PERIOD_SEPARATION, SWITCH_AMPLITUDES,
                                      critical_kind, detect_special_points, pd_eigenvector)
from ..shooting.lyapunov import estimate_exponent
from ..hb.observed import observed_system
from ..metrics import QUASI_PERIODIC_LABEL, UNBOUNDED_LABEL
from ..shooting.orbit import (CONVERGED, LOOSE_PERIOD_RTOL, NewtonOutcome, floquet, newton,
                              orbit_result, sorted_multipliers)
from ..shooting.periodmap import OMEGA, ParameterFamily, PeriodMap
from ..timedomain import (Flow, IntegrationError, IntegratorOptions, detect_period,
                          static_state, unbounded)

LOCATE_MAX_STEPS = 40       # steps of a locating continuation over one cell's bracket
LOCATE_DS_FRACTION = 0.02   # its largest (scaled arclength) step
GRID_PERIOD = 4             # orbits of this period and longer take the grid-propagator monodromy
SEED_NEWTON_ITER = 10       # Newton from a transient's section point: more means a loose guess
STEP_NEWTON_ITER = 5        # Newton fallback of a step: from a close predictor it converges in 2-3;
                            # more means the orbit is gone, and seeding is cheaper than insisting
QP_ORBIT_CHECK = True      # look for a weakly attracting orbit behind a QP reading with a
                           # negative exponent (_orbit_behind)
NAN = float("nan")


@dataclass
class Track:
    """The stable orbit being followed along the row."""

    period: int
    ps: list
    xs: list
    H: np.ndarray            # (I - M)^-1 at the last cell
    mu: np.ndarray           # its multipliers
    lam_min: float
    impact: int
    pmap: PeriodMap          # the last cell's period map (a template for the next frequency)
    cell: int = -1           # index of the last cell

    ts: list = field(default_factory=list)   # tangents dX/dp of the cells (None where unknown)
    meshes: tuple = ()       # per mesh of a train, (lam_min, impact) at the last cell

    def predict(self, p):
        """The orbit at ``p`` extrapolated from the last (up to three) cells
        (:func:`hbgear.shooting.stepping.predict`)."""
        return predict(self.ps, self.xs, self.ts, p)

    def push(self, p, orbit, pmap, cell, tangent=None, H=None):
        """Append the cell's orbit; ``H`` is its ``(I - M)^-1`` when known already."""
        self.cell = cell
        self.ps.append(p), self.xs.append(orbit.x0), self.ts.append(tangent)
        del self.ps[:-3], self.xs[:-3], self.ts[:-3]
        self.H = inverse_jacobian(orbit.monodromy) if H is None else H
        self.mu, self.lam_min, self.impact = orbit.multipliers, orbit.lam_min, orbit.impact_state
        self.meshes = _mesh_states(orbit)
        self.pmap = pmap


@dataclass
class RowState:
    """What one sweep of a row produces."""

    orbits: dict = field(default_factory=dict)      # cell index -> OrbitResult
    labels: dict = field(default_factory=dict)      # cell index -> "QP" | "C" | "P" | "failed"
    special: list = field(default_factory=list)     # (kind, p, period, lo, hi, from cell,
                                                    #  mesh of a grazing point or -1)
    counts: dict = field(default_factory=lambda: dict(steps=0, tracks=0, switches=0,
                                                      transients=0, lyapunov=0))
    model_flow: object = None    # the model's state flow that completes observed orbits


def _norm(v):
    return float(np.max(np.abs(v)))


def _work(task, xv):
    """``(system, red)``: the system the cell's orbits are solved on, and the model's
    :class:`~hbgear.hb.observed.ObservedSystem` where that is the observed one
    (``MapOptions(observed=True)``, the default, and a model that has one), else
    ``(model, None)``.  An orbit of the observed system is the model's, observed
    coordinates only: its multipliers are the model's but the unobservable modes' (the
    same along every motion, inside the unit circle), its metrics the model's (the meshes'
    ``lam`` are observed coordinates); :func:`_recorded` completes its state.  A row along
    another parameter than ``Omega`` solves on the model: its continuation needs the
    parameter sensitivity of the model's own parameters."""
    system = task.system(xv)
    red = observed_system(system) if task.options.observed and task.xname == OMEGA else None
    return (system if red is None else red.system), red


@functools.lru_cache(maxsize=16)
def _integrators(shooting, grid):
    """``(state, tangent)`` integrator options of a cell's period map: ``shooting``'s,
    on the grid propagators with ``grid`` (made once per options)."""
    integ, jac = shooting.integrator, shooting.jacobian_integrator()
    if grid:
        integ = dataclasses.replace(integ, propagator=True)
        jac = dataclasses.replace(jac, propagator=True)
    return integ, jac


def _period_map(task, xv, period, shooting, template=None, sensitivity=False):
    """The period map at cell ``xv`` (on :func:`_work`'s system); long periods carry their
    monodromy on the grid propagators (:class:`~hbgear.shooting.periodmap.PeriodMap`,
    ``grid_tangents``)."""
    system = _work(task, xv)[0]
    if task.xname != OMEGA:
        template = None
    if template is not None:
        return PeriodMap(system, task.omega(xv), period, shooting.integrator,
                         template.param, template)
    grid = period >= GRID_PERIOD
    integ, jac = _integrators(shooting, grid)
    return PeriodMap(system, task.omega(xv), period, integ,
                     task.xname if sensitivity else None, None, grid, jac)


def _recorded(task, xv, orbit, st, shooting):
    """The model's orbit of a cell from ``orbit``, solved on :func:`_work`'s system.

    On the model that is ``orbit``.  On the observed system its state is completed: the
    model's map is affine in the unobservable part ``z`` of the state (coordinates
    ``Qn``), ``z(P T) = E z(0) + g`` with ``E = e^{A_nn P T}``
    (:class:`~hbgear.hb.reduction.ObservableSplit`), so one period of the model's state
    from the observed state (with ``z = 0``) gives ``g``, and the periodic ``z`` solves
    ``(I - E) z = g``.  Its multipliers get the unobservable modes'
    ``e^{lambda P T}`` (``lambda`` the eigenvalues of ``A_nn``); the model's monodromy is
    not formed (None).  Where the model's period fails to integrate, the state is not
    known: NaN (the label, the metrics and the multipliers stand)."""
    red = _work(task, xv)[1]
    if red is None:
        return orbit
    model = task.system(xv)
    split = observable_split(model)
    omega = task.omega(xv)
    flow = st.model_flow
    if flow is None or flow.system is not model:
        flow = st.model_flow = Flow(model, omega, shooting.integrator)
    elif flow.omega != omega:
        flow.retarget(omega)
    span = orbit.period * flow.period
    x = red.project.T @ orbit.x0
    flow.reset(x)
    try:
        x1, _ = flow.advance(x.copy(), 0.0, span)
        x = x + split.periodic_null(x1, span)
    except IntegrationError:
        x = np.full_like(x, np.nan)
    out = copy.copy(orbit)
    out.x0 = x
    out.multipliers = sorted_multipliers(np.concatenate([orbit.multipliers,
                                                         np.exp(split.null_exponents * span)]))
    out.monodromy, out.nfev = None, orbit.nfev + 1
    return out


def _minimal_period(orbit, T):
    """The smallest ``d`` dividing ``P`` with ``X(d T) = X(0)``, from the orbit's samples."""
    P = orbit.period
    if P == 1 or orbit.tau is None:
        return P
    x0 = orbit.x0
    tol = PERIOD_SEPARATION * (1.0 + _norm(x0))
    for d in range(1, P):
        if P % d:
            continue
        ok = True
        for k in range(d, P, d):
            i = int(np.argmin(np.abs(orbit.tau - k * T)))
            if _norm(orbit.x[i] - x0) > tol:
                ok = False
                break
        if ok:
            return d
    return P


def _finish(pm, out, shooting):
    """The OrbitResult of a converged Newton outcome, with its minimal period: an orbit
    solved at period ``P`` that is periodic with a divisor ``d`` of ``P`` is solved
    again at period ``d``.  Returns ``(orbit, pmap)``."""
    orbit = orbit_result(pm.system, pm, out, shooting, samples=pm.period > 1)
    d = _minimal_period(orbit, pm.span / pm.period)
    if d < pm.period:
        pmd = PeriodMap(pm.system, pm.omega, d, pm.flow(0).options, None, None,
                        pm.flow(pm.n2).grid_tangents, pm.flow(pm.n2).options)
        res = newton(pmd, out.x, shooting.tol, shooting.max_iter)
        if res.success:
            return orbit_result(pm.system, pmd, res, shooting), pmd
    orbit.tau = orbit.x = None       # the samples were only for the period check
    return orbit, pm


def _solve(task, xv, period, guess, shooting):
    """Newton at ``period`` from ``guess``: ``(orbit, pmap)``, orbit None if it fails."""
    pm = _period_map(task, xv, period, shooting)
    res = newton(pm, guess, shooting.tol, SEED_NEWTON_ITER, line_search=False)
    if not res.success:
        return None, pm
    if not _may_be_stable(res, period, shooting):   # not the cell's attractor: no metrics
        return None, pm
    return _finish(pm, res, shooting)


def _screen(task, xv, period, x, red, shooting):
    """A guess of a possibly stable orbit of ``period`` from ``x``, or None.

    Most motions sent here are tori, whose Newton converges to the unstable orbit inside.
    The screening Newton runs on the observed system where the model has one: its orbit is
    the full one's observed coordinates and its multipliers are the full ones but for the
    unobservable modes' (inside the unit circle), at a fraction of the cost.  With ``red``
    (a seed run on the observed system) ``x`` and the guess are observed coordinates and
    the Newton runs on the grid propagators the seed's runs built.  Else ``x`` and the
    guess are full states, the Newton on the observed system's kernel (without an observed
    system, on the full system's grid, which the seed's Lyapunov run built).  Only a guess
    that may be stable is solved, as every seed is (:func:`_solve`)."""
    system, omega = task.system(xv), task.omega(xv)
    grid = red is not None
    base = red if grid else observed_system(system)
    if base is None:
        base, grid = None, True
    integ, jac = _integrators(shooting, grid)
    pm = PeriodMap(system if base is None else base.system, omega, period, integ, None, None,
                   grid, jac)
    lifted = base is not None and red is None
    res = newton(pm, base.reduce(x) if lifted else x, shooting.tol, SEED_NEWTON_ITER,
                 line_search=False)
    if not (res.success and _may_be_stable(res, period, shooting)):
        return None
    return base.lift(res.x, x) if lifted else res.x


def _solve_seed(task, xv, period, x, red, lift, shooting, screen):
    """``(orbit, pmap)`` of the orbit of ``period`` a seed's state ``x`` leads to (orbit None
    if none): :func:`_solve` on :func:`_work`'s system.  ``x`` is a state of the seed's
    system (the observed one with ``red``; ``lift`` makes a full state of an observed one).
    A seed on the observed system screens its guess there first (:func:`_screen`), but for
    a period of ``GRID_PERIOD`` or more solved on that system, whose solve runs on the same
    grid propagators; a seed on the model screens with ``screen``."""
    if red is not None:
        work = _work(task, xv)[1]
        if work is None or period < GRID_PERIOD:
            x = _screen(task, xv, period, x, red, shooting)
        if x is not None and work is None:
            x = lift(x)
    elif screen:
        x = _screen(task, xv, period, x, None, shooting)
    if x is None:
        return None, None
    return _solve(task, xv, period, x, shooting)


def _may_be_stable(res, period, shooting):
    """Whether the orbit of a converged Newton outcome at ``period`` may be stable at its
    minimal period ``d``: ``M_P = M_d^(P/d)``, so ``|mu_P| > (1 + tol)^P`` rules it out."""
    mu = floquet(res.value.monodromy)
    return not (mu.size and np.max(np.abs(mu)) > (1.0 + shooting.stability_tol) ** period)


def _step(task, track, xv, shooting):
    """The track's orbit at ``xv``: ``(OrbitResult or None, pmap, tangent dX/dp or None,
    (I - M)^-1 of the orbit or None)``.

    A track of period ``GRID_PERIOD`` or longer steps without the parameter sensitivity:
    its tangent run then rides on the grid propagators (a sensitivity column cannot), and
    its predictor is the polynomial through the last cells instead of the Hermite one."""
    sens = track.period < GRID_PERIOD
    template = track.pmap if track.pmap is not None and track.pmap.param == (
        task.xname if sens else None) else None
    pm = _period_map(task, xv, track.period, shooting, template, sensitivity=sens)
    x_pred = track.predict(xv)
    # the corrector's residual is integrated accurately; the tangent run gives M, dPhi/dp
    st = correct_step(pm, x_pred, track.H, shooting.tol, fallback_iter=STEP_NEWTON_ITER,
                      line_search=False, order=2 if sens else 1)
    if st is None:
        return None, pm, None, None
    out, x, v, nit = st.correction, st.x, st.value, st.nit
    res = NewtonOutcome(x, v, True, CONVERGED, f"converged by continuation in {nit} "
                        "iterations", nit, float("nan"))
    try:
        orbit, pm2 = _finish(pm, res, shooting)
    except IntegrationError:
        return None, pm, None, None
    tangent = H = None
    if pm2 is pm and v.dphi_dp is not None:
        H = out.H if out is not None else inverse_jacobian(v.monodromy)
        tangent = H @ v.dphi_dp if H is not None else None
    return orbit, pm2, tangent, H


def _critical(mu_old, mu_new):
    """``(kind, position fraction)`` of the multiplier that left the unit circle."""
    mu = np.asarray(mu_new)
    r_new = float(np.max(np.abs(mu)))
    r_old = float(np.max(np.abs(mu_old))) if np.size(mu_old) else 0.0
    frac = (1.0 - r_old) / (r_new - r_old) if r_new > r_old else 0.5
    return critical_kind(mu), min(max(frac, 0.0), 1.0)


def _doubled(task, xv, orbit, shooting):
    """The stable period-2P orbit next to the period-P orbit just past a PD, or None: the
    rungs :data:`~hbgear.shooting.bifurcations.CELL_SWITCH_RUNGS` of the PD-switching
    ladder along the -1 eigenvector, both signs."""
    _, v = pd_eigenvector(orbit.monodromy, real_only=True)
    if v is None:
        return None, None
    v /= _norm(v)
    scale = 1.0 + _norm(orbit.x0)
    # most rungs fall back onto the period-P orbit or fail: screened on the observed system
    # first where the model has one (a fraction of the full solve's cost), unless the cells
    # are solved there already (_work)
    screen = _work(task, xv)[1] is None and observed_system(task.system(xv)) is not None
    for amp in SWITCH_AMPLITUDES[CELL_SWITCH_RUNGS]:
        for sign in (1.0, -1.0):
            guess = orbit.x0 + sign * amp * scale * v
            if screen:
                guess = _screen(task, xv, 2 * orbit.period, guess, None, shooting)
                if guess is None:
                    continue
            found, pm2 = _solve(task, xv, 2 * orbit.period, guess, shooting)
            # (one that fell back onto the period-P orbit comes out with period P, unstable)
            if found is not None and found.stable and found.period == 2 * orbit.period:
                return found, pm2
    return None, None


def _seed(task, xv, start, transient, opts, tangent=None, lyapunov_first=False):
    """A transient from ``start``, period detection, and a shooting solve or a Lyapunov label.

    With ``lyapunov_first`` (a cell after a non-periodic one) the exponent comes before the
    period detection: a ``C`` or non-negative ``QP`` exponent rules out a stable periodic
    orbit, so such a cell needs no Poincare section (a negative ``QP`` one is checked by
    :func:`_orbit_behind`).

    With ``MapOptions(observed=True)`` (the default) the transients, sections and Lyapunov
    runs are integrated on the observed system (:func:`hbgear.shooting.observed_system`)
    where the model has one: its motion
    is the full one's observed coordinates, exactly, at a fraction of the cost; the
    exponent is the full system's (the larger of the observed one and
    :attr:`~hbgear.shooting.ObservedSystem.floor`).  The orbit is solved on
    :func:`_work`'s system; the end state handed on is ``start`` with its observed
    coordinates replaced.

    A motion that grows past any bounded one (:func:`hbgear.timedomain.unbounded`, a
    parametric instability) is labelled ``unbounded``.

    Returns ``((orbit, pmap) or None, label or None, end state (None with an orbit),
    Lyapunov tangent)``; the orbit is one of :func:`_work`'s system, the tangent one of
    the integrated system (the observed one with ``observed``)."""
    shooting = opts.cpnf.shooting
    system, omega = task.system(xv), task.omega(xv)
    integ = shooting.integrator
    start = np.asarray(start, dtype=float)
    red = observed_system(system) if opts.observed else None
    iopts = IntegratorOptions(rtol=integ.rtol, atol=integ.atol)
    if red is None:
        flow = Flow(system, omega, iopts, ncol=1, grid_tangents=True).use_split(
            observable_split(system))
        floor, x = None, start

        def full(a):
            return a
    else:
        flow = Flow(red.system, omega, iopts, ncol=1, grid_tangents=True)
        floor, x = red.floor, red.reduce(start)

        def full(a):
            return red.lift(a, start)
    f0 = flow.with_columns(0)
    T = flow.period
    R = 2 * shooting.pmax
    try:
        # the transient in chunks of 2 pmax periods, ending early once a chunk's Poincare
        # section repeats to the tight tolerance (the attractor is then periodic and reached)
        done = 0
        while done < transient:
            k = min(R, transient - done)
            x, section = f0.advance(x, 0.0, k * T, T * np.arange(k + 1))
            done += k
            if k == R and detect_period(section[1:], shooting.pmax, shooting.period_rtol):
                break
        if unbounded(flow.system, x):
            return None, UNBOUNDED_LABEL, None, None
        ly = None
        if lyapunov_first:
            # a short run first: a clear QP or C needs nothing else; a negative or unclear
            # exponent sends the cell to the period detection, then to the full run
            short = opts.lyapunov_min_periods
            ly = estimate_exponent(flow, x, periods=short, min_periods=short, tangent=tangent,
                                   floor=floor)
            x, tangent = ly.state, ly.tangent
            if unbounded(flow.system, x):
                return None, UNBOUNDED_LABEL, None, None
            if ly.label != "P" and ly.clear:
                found, x = _orbit_behind(task, xv, f0, x, ly, full, red, shooting)
                if found is not None:
                    return found, None, None, None
                return None, ly.label, full(x), ly.tangent
            ly = None
        for attempt in range(2):
            x, section = f0.advance(x, 0.0, R * T, T * np.arange(R + 1))
            P = detect_period(section[1:], shooting.pmax, shooting.period_rtol) or \
                detect_period(section[1:], shooting.pmax, LOOSE_PERIOD_RTOL)
            if P:
                orbit, pm = _solve_seed(task, xv, P, x, red, full, shooting, False)
                if orbit is not None and orbit.stable:
                    return (orbit, pm), None, None, None
            if attempt:
                break
            ly = estimate_exponent(flow, x, periods=opts.lyapunov_periods,
                                   min_periods=opts.lyapunov_min_periods, tangent=tangent,
                                   floor=floor)
            x = ly.state
            if unbounded(flow.system, x):
                return None, UNBOUNDED_LABEL, None, None
            if ly.label != "P":   # a negative exponent: converging, look for the period again
                found, x = _orbit_behind(task, xv, f0, x, ly, full, red, shooting)
                if found is not None:
                    return found, None, None, None
                return None, ly.label, full(x), ly.tangent
    except IntegrationError:
        return None, None, None, None
    return None, ly.label, full(x), ly.tangent


def _orbit_behind(task, xv, f0, x, ly, full, red, shooting):
    """The stable periodic orbit a motion read as ``QP`` with a negative exponent settles on.

    The exponent of a weakly attracting orbit (``ln |mu| / (P T)`` of its leading multiplier
    ``mu``) lies inside the zero band when ``|mu|`` is close to 1, next to a Neimark-Sacker
    point, or when its period ``P`` is long; the estimate alone then reads ``QP``.  Where the
    estimate is negative, ``2 pmax`` more periods give a Poincare section, its period (to the
    loose tolerance, else 1) a screening Newton from the section's end (:func:`_screen`) and
    a shooting solve: a converged, stable orbit is the cell's attractor.  ``f0`` is the
    state-only flow of the run (on the observed system ``red`` with
    ``MapOptions(observed=True)``, else ``red`` is None), ``x`` its state, ``full`` lifts its
    states (:func:`_solve_seed`).  Returns ``((orbit, pmap) or None, end state)``; not
    applied (``None``) for a ``C`` reading or a non-negative exponent.
    """
    if not (ly.label == QUASI_PERIODIC_LABEL and ly.exponent < 0.0 and QP_ORBIT_CHECK):
        return None, x
    T = f0.period
    R = 2 * shooting.pmax
    x, section = f0.advance(x, 0.0, R * T, T * np.arange(R + 1))
    P = detect_period(section[1:], shooting.pmax, LOOSE_PERIOD_RTOL) or 1
    orbit, pm = _solve_seed(task, xv, P, x, red, full, shooting, True)
    if orbit is not None and orbit.stable:
        return (orbit, pm), x
    return None, x


def _mesh_states(orbit):
    """``(lam_min, impact)`` of every mesh of the orbit (the orbit's own when it has no
    per-mesh metrics)."""
    m = orbit.metrics
    if m is None:
        return ((orbit.lam_min, orbit.impact_state),)
    return tuple((x.lam_min, x.impact) for x in (m.meshes or (m,)))


def _grazing(gaps, track, xv, orbit, lo, hi):
    """The grazing points between the last cell and ``orbit``: one for every mesh whose
    impact state changed, at the crossing of its ``lam_min`` (linear interpolation)."""
    out = []
    new = _mesh_states(orbit)
    if not gaps or len(new) != len(track.meshes):
        return out
    p0 = track.ps[-1]
    for m, (gap, (la, a), (lb, b)) in enumerate(zip(gaps, track.meshes, new)):
        if a == b or a < 0 or b < 0:
            continue
        level = gap if {a, b} <= {0, 1} else -gap
        frac = (level - la) / (lb - la) if lb != la else 0.5
        frac = min(max(frac, 0.0), 1.0)
        out.append(("grazing", p0 + frac * (xv - p0), orbit.period, lo, hi, track.cell, m))
    return out


def sweep_row(task, order):
    """One sweep of a ``shooting`` row over the cells ``order``; returns a :class:`RowState`."""
    opts = task.options
    shooting = opts.cpnf.shooting
    grid = np.asarray(task.xgrid, dtype=float)
    st = RowState()
    track = None
    row_system = task.system()
    gaps = [mesh.b for mesh in row_system.meshes]
    prev = static_state(row_system)
    transient = shooting.transient
    tangent = None     # the last Lyapunov tangent, carried to the next non-periodic cell
    for j in order:
        xv = float(grid[j])
        orbit = None
        if track is not None:
            st.counts["steps"] += 1
            p0 = track.ps[-1]
            lo, hi = min(p0, xv), max(p0, xv)
            cand, pm, tangent_x, H_x = _step(task, track, xv, shooting)
            if cand is not None and cand.success:
                st.special.extend(_grazing(gaps, track, xv, cand, lo, hi))
            if cand is not None and cand.stable:
                orbit = cand
                if orbit.period != track.period:    # it became periodic with a divisor
                    track = Track(orbit.period, [], [], None, None, NAN, -1, pm)
                track.push(xv, orbit, pm, j, tangent_x, H_x)
            else:
                if cand is None:
                    st.special.append(("sn", 0.5 * (p0 + xv), track.period, lo, hi, track.cell,
                                       -1))
                else:
                    kind, frac = _critical(track.mu, cand.multipliers)
                    st.special.append((kind, p0 + frac * (xv - p0), track.period, lo, hi,
                                       track.cell, -1))
                    if kind == "pd" and 2 * track.period <= shooting.pmax:
                        orbit, pm2 = _doubled(task, xv, cand, shooting)
                        if orbit is not None:
                            st.counts["switches"] += 1
                            track = Track(orbit.period, [], [], None, None, NAN, -1, pm2)
                            track.push(xv, orbit, pm2, j)
                if orbit is None:
                    track = None
        if orbit is None:
            st.counts["transients"] += 1
            found, label, end, tangent = _seed(task, xv, prev, transient, opts, tangent,
                                               lyapunov_first=tangent is not None)
            if found is None and label is None:   # the integration failed: again from rest
                found, label, end, tangent = _seed(task, xv, static_state(task.system(xv)),
                                                   shooting.transient, opts)
            if found is not None:
                orbit, pm = found
                st.counts["tracks"] += 1
                track = Track(orbit.period, [], [], None, None, NAN, -1, pm)
                track.push(xv, orbit, pm, j)
            else:
                st.counts["lyapunov"] += label is not None
                st.labels[j] = label if label is not None else "failed"
                if end is not None and np.all(np.isfinite(end)):
                    prev = end
                    transient = opts.carry_transient   # already on (or near) an attractor
                elif label == UNBOUNDED_LABEL:          # the next cell from rest
                    prev, transient = static_state(task.system(xv)), shooting.transient
                continue
        record = st.orbits[j] = _recorded(task, xv, orbit, st, shooting)
        # (a state not completed: the next seeds, on the observed system, read its observed part)
        prev = record.x0 if np.all(np.isfinite(record.x0)) else \
            observed_system(task.system(xv)).project.T @ orbit.x0
        transient, tangent = shooting.transient, None
    if opts.locate:
        st.special = _locate(task, st, opts)
    return st


def _locate(task, st, opts):
    """Locate each interpolated special point by a short pseudo-arclength continuation
    from the track's last cell across the bracket (at most ``LOCATE_MAX_STEPS`` steps:
    past a fold the branch turns back and never reaches the far cell)."""
    out = []
    shooting = opts.cpnf.shooting
    copts = dataclasses.replace(opts.cpnf, max_steps=LOCATE_MAX_STEPS, switch=False,
                                ds_max=min(opts.cpnf.ds_max, LOCATE_DS_FRACTION))
    grid = np.asarray(task.xgrid, dtype=float)
    for sp in st.special:
        kind, p, period, lo, hi, cell, mesh = sp
        orbit = st.orbits.get(cell)
        if orbit is None or orbit.period != period:
            out.append(sp)
            continue
        start = float(grid[cell])
        end = hi if start == lo else lo
        system = task.system() if task.xname == OMEGA else task.system(start)
        fam = ParameterFamily(system, task.xname, task.omega(start), period, shooting.integrator,
                              shooting.jacobian_integrator())
        try:
            br = trace(fam, orbit.x0, start, end, copts, detect=detect_special_points)
        except (ValueError, IntegrationError):
            out.append(sp)
            continue
        found = [q for q in br.special_points if q.kind == kind and lo <= q.p <= hi
                 and (mesh < 0 or q.data.get("mesh", 0) == mesh)]
        if found:
            out.extend((kind, float(q.p), period, lo, hi, cell, mesh) for q in found)
        else:
            out.append(sp)
    return out


__all__ = ["RowState", "Track", "sweep_row"]
