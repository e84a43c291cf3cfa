"""Frequency-response curves by harmonic balance and pseudo-arclength continuation.

``frequency_response(model, omega=(lo, hi), method="df"|"aft", ...)`` builds the
HB residual (:mod:`hbgear.hb`), solves the first point with the Broyden solver
(:mod:`hbgear.solve`), continues the branch through its folds
(:mod:`hbgear.continuation`) from *both* ends of the range, merges the two, and
evaluates at every point the extremes of ``lam`` (from the reconstructed
signal), the impact state and the Hill multipliers (:func:`hbgear.hb.hill`).

Where the two continuations do not join (a branch stopped early: a failed step, or
``unbounded`` growth towards an asymptote with ``FRCOptions.unbounded_ratio``), the
Omega interval between their stop points is seeded from the attractor of a transient
at its middle and continued both ways; what stays uncovered, and the sliver between an
unbounded branch's last point and its asymptote, is ``FRCResult.unresolved`` (the
result then has ``success=False`` and its message says why).  With
``FRCOptions.locate_stability`` the stability and impact-state changes between points
are bisected on the branch.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..continuation import continuation
from ..defaults import FRC_AFT, FRC_HARMONICS, FRC_SUBHARMONIC
from .._memory import check_memory
from ..hb import DFProblem, HBProblem
from ..hb.aft import JACOBIAN_COPIES
from ..hb.fourier import default_samples, fourier_bytes
from ..hb.hill import hill_bytes
from ..solve import solve
from .branches import DUPLICATE_TOL, _asymptote, _joined, _merge, _open_intervals, _subtract
from .options import GRAZING_FACTOR, LARGE_RATIO, METHODS, FRCError, FRCOptions, _check_range
from .points import _assemble, _lam_extremes, corrector_residual
from .result import FRCResult

def check_frc_memory(model, method="aft", harmonics=FRC_HARMONICS, samples=None,
                     stability="hill"):
    """Refuse up front the sizes whose dense arrays would not fit in memory.

    Counts the Fourier tables and the uncondensed Jacobian
    (:func:`hbgear.hb.aft.hb_bytes`, an upper bound for a condensed problem) and,
    with ``stability="hill"``, the Hill matrices (:func:`hbgear.hb.hill.hill_bytes`)
    against :func:`hbgear._memory.memory_limit`.

    Raises
    ------
    ValueError
        Naming ``harmonics`` (or ``samples``), its value and the estimate.
    """
    if method != "aft":
        return
    if isinstance(harmonics, bool) or int(harmonics) != harmonics or harmonics < 1:
        raise ValueError(f"harmonics must be an integer >= 1, got {harmonics!r}")
    H = int(harmonics)
    N = default_samples(H) if samples is None else int(samples)
    S, n = 2 * H + 1, model.ndof
    jac = JACOBIAN_COPIES * 8.0 * (S * n) ** 2 + fourier_bytes(H, N)
    if samples is not None and 16.0 * N * S > jac / 2:
        check_memory("samples", N, jac, f"the AFT tables of H = {H}, N = {N}")
    check_memory("harmonics", H, jac, f"the Fourier tables and the dense Jacobian of the "
                 f"{S * n} harmonic coefficients, with N = {N} samples")
    if stability == "hill":
        check_memory("harmonics", H, hill_bytes(H, n) + jac,
                     f"the Hill matrices of side {S * n} for stability='hill', the Jacobian "
                     "and the Fourier tables")


def make_problem(model, method="aft", harmonics=FRC_HARMONICS, subharmonic=FRC_SUBHARMONIC,
                 samples=None, condense=None, aft=FRC_AFT):
    """The HB problem for ``model``: DF (mean + first harmonic) or AFT.

    ``aft`` is the form of the AFT's nonlinear force (:class:`~hbgear.hb.aft.HBOptions`):
    ``"exact"`` between the located contact crossings (:mod:`hbgear.hb.exact`),
    ``"sampled"`` from ``samples`` time samples, or ``"auto"``: exact where every element
    is piecewise linear and there is no friction.

    A model with tooth friction (``mu > 0``) needs ``method="aft"``; its default
    ``samples`` is :func:`hbgear.hb.fourier.default_samples`, as without friction
    (the friction's factors are cell averages, :func:`hbgear.hb.friction.cell_averages`).

    Raises
    ------
    ValueError
        For ``method="df"`` on a model with friction
        (:data:`hbgear.hb.describing.DF_FRICTION_UNSUPPORTED`).
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if method == "df":
        if subharmonic != 1:
            raise ValueError(f"subharmonic must be 1 for method 'df', got {subharmonic!r}")
        return DFProblem(model)
    if isinstance(harmonics, bool) or int(harmonics) != harmonics or harmonics < 1:
        raise ValueError(f"harmonics must be an integer >= 1, got {harmonics!r}")
    if samples is not None and (isinstance(samples, bool) or int(samples) != samples
                                or samples < 1):
        raise ValueError(f"samples must be an integer >= 1, got {samples!r}")
    check_frc_memory(model, method, harmonics, samples, stability=None)
    if condense is None:
        condense = model.mesh is not None and model.ndof > 1
    return HBProblem(model, int(harmonics), nu=subharmonic, N=samples, condense=condense, aft=aft)


def _embed(start, problem, omega):
    """A starting vector for ``problem`` from an FRC result (DF -> AFT seeding)."""
    X = np.asarray(start, dtype=float)
    fo = problem.fourier
    n = problem.system.ndof
    rows = X.size // n
    Xf = np.zeros((fo.size, n))
    Q = X.reshape(rows, n)
    k = min(rows, fo.size)
    Xf[:k] = Q[:k]
    Xf = Xf.ravel()
    options = getattr(problem, "options", None)
    return problem.restrict(Xf) if getattr(options, "condense", False) else Xf


def _seed_from(start, p0, from_low):
    """The harmonic vector of ``start`` at ``p0``: on the first branch segment (in
    branch order) that brackets ``p0`` for the start at the low end, on the last
    one for the start at the high end -- as if ``start`` had been continued from
    the same end -- interpolated linearly; the nearest point when none brackets it."""
    w = np.asarray(start.omega)
    br = np.asarray(start.branch)
    order = range(w.size - 1) if from_low else range(w.size - 2, -1, -1)
    for i in order:
        if br[i] == br[i + 1] and min(w[i], w[i + 1]) <= p0 <= max(w[i], w[i + 1]) and w[i] != w[i + 1]:
            t = (p0 - w[i]) / (w[i + 1] - w[i])
            return (1 - t) * start.X[i] + t * start.X[i + 1]
    return start.X[int(np.argmin(np.abs(w - p0)))]


def _first_point(problem, omega, guess, options):
    """Solve the first point; from the linear solution, then (for AFT) from the DF solution
    (not with friction, which the DF refuses), then from a transient's attractor."""
    fun = lambda X: problem.residual(X, omega)[:2]     # noqa: E731
    X0 = problem.linear_solution(omega) if guess is None else guess
    res = solve(fun, X0, jac=True, options=options.solver)
    if res.success or guess is not None or not isinstance(problem, HBProblem):
        return res
    seed = None
    if problem._fric is None:           # the DF refuses friction: no DF seed then
        df = DFProblem(problem.system)
        seed = solve(lambda X: df.residual(X, omega)[:2], df.linear_solution(omega), jac=True,
                     options=options.solver)
    if seed is not None and seed.success:
        retry = solve(fun, _embed(seed.x, problem, omega), jac=True, options=options.solver)
        if retry.success:
            return retry
    guess = _time_domain_guess(problem, omega)
    if guess is not None:
        retry = solve(fun, guess, jac=True, options=options.solver)
        if retry.success:
            return retry
    return res


TRANSIENT_GUESS_PERIODS = 400   # transient behind the last-resort starting guess


def _time_domain_guess(problem, omega):
    """Harmonics of the attractor reached by a transient from the static state: the
    last-resort guess for a start that the linear and DF guesses miss."""
    # here: the time domain loads only where an FRC needs it (a cheap first start)
    from ..timedomain import Flow, IntegrationError, static_state
    try:
        flow = Flow(problem.system, omega)
    except ValueError:          # an element the time integrator does not support
        return None
    fo = problem.fourier
    T = flow.period * fo.nu
    try:
        x, _ = flow.advance(static_state(problem.system), 0.0, TRANSIENT_GUESS_PERIODS * flow.period)
        _, samples = flow.advance(x, 0.0, T, T * np.arange(fo.N) / fo.N)
    except IntegrationError:
        return None
    Q = fo.coefficients(samples[:, :problem.system.ndof])
    return _embed(Q.ravel(), problem, omega)


def _continue(problem, X0, p0, p_end, options, b):
    residual = corrector_residual(problem)

    inside = [False]
    sampled = [None, None]        # the last point's sampled lam_min, for the point data

    def step_hook(x, p):
        """Shrink the step once on entering the grazing band (the DF is only C1 there)."""
        if b is None or options.grazing_band == 0:
            return 1.0
        lo, hi = _lam_extremes(problem, x)
        sampled[:] = [x, lo]
        d = min(abs(lo - b), abs(lo + b), abs(hi - b), abs(hi + b)) / b
        entering = d < options.grazing_band and not inside[0]
        inside[0] = d < options.grazing_band
        return GRAZING_FACTOR if entering else 1.0

    copts = options.continuation
    if options.unbounded_ratio is not None:
        x0 = max(float(np.max(np.abs(X0))), np.finfo(float).tiny)
        copts = dataclasses.replace(copts, max_norm=options.unbounded_ratio * x0,
                                    large_norm=min(LARGE_RATIO, options.unbounded_ratio) * x0)
    def point_hook(x, p):
        """The full vector, recovered right after the corrector's last residual (cached),
        and the sampled ``lam_min`` the step hook found at the same point."""
        d = {"X_full": problem.expand(x, p)} if condensed else {}
        if sampled[0] is x:
            d["lam_min_sampled"] = sampled[1]
        return d

    condensed = getattr(problem, "full", problem) is not problem
    return continuation(residual, X0, p0, p_end, options=copts, step_hook=step_hook,
                        point_hook=point_hook)


def frequency_response(model, omega=(0.2, 2.5), *, method="aft", harmonics=FRC_HARMONICS,
                       subharmonic=FRC_SUBHARMONIC,
                       samples=None, condense=None, aft=FRC_AFT, start=None, options=None,
                       throw=True, verify=None, verify_every=1):
    """Frequency-response curve of ``model`` over ``omega = (lo, hi)``.

    Parameters
    ----------
    model : System
    omega : (float, float)
        The range, ``0 < lo < hi``.
    method : {"df", "aft"}
        Describing function (mean + first harmonic) or multi-harmonic AFT.
    harmonics : int
        ``H`` for AFT.
    subharmonic : int
        ``nu``: harmonics of ``Omega / nu`` (solutions of period ``nu T``).
    samples : int, optional
        AFT time samples per period, ``N >= 4H + 1``.
    aft : {"auto", "exact", "sampled"}
        The AFT's nonlinear force: exact between the located contact crossings
        (:mod:`hbgear.hb.exact`; piecewise-linear elements, no friction), from ``samples``
        time samples, or ``"auto"`` (the default): exact where it applies, else sampled.
    condense : bool, optional
        Condense the linear DOFs onto ``lam``'s harmonics (default for gears).
    start : FRCResult, optional
        A previous result (e.g. a DF curve) whose first point seeds this one.
    options : FRCOptions, optional
    throw : bool
        Raise :class:`~hbgear.errors.FRCError` (``err.result`` the failed
        :class:`FRCResult`) when the result has ``success=False``: no start converged
        (``status`` ``INITIAL_FAILED``), or part of the range is missing
        (``INCOMPLETE``).  ``False`` returns the result with ``success=False``.
    verify : {None, "shooting"}
        Solve every ``verify_every``-th point again by shooting
        (:func:`hbgear.periodic_orbit`, period ``nu``), starting from the HB
        state, and report the disagreement (``FRCResult.verification``).
    verify_every : int

    Returns
    -------
    FRCResult
    """
    if verify not in (None, "shooting"):
        raise ValueError(f"verify must be None or 'shooting', got {verify!r}")
    if isinstance(verify_every, bool) or int(verify_every) != verify_every or verify_every < 1:
        raise ValueError(f"verify_every must be an integer >= 1, got {verify_every!r}")
    lo, hi = _check_range(omega)
    opts = options or FRCOptions()
    check_frc_memory(model, method, harmonics, samples, opts.stability)
    problem = make_problem(model, method, harmonics, subharmonic, samples, condense, aft)
    b = model.mesh.b if model.mesh is not None else None
    branches, failed = [], []
    for p0, p1 in ([(lo, hi), (hi, lo)] if opts.both_ends else [(lo, hi)]):
        guess = None
        if start is not None:
            guess = _embed(_seed_from(start, p0, from_low=p0 < p1), problem, p0)
        first = _first_point(problem, p0, guess, opts)
        if not first.success:
            branches.append(None)
            failed.append(f"the start at Omega = {p0:g} did not converge ({first.message})")
            continue
        up = branches[0] if branches else None
        if (up is not None and up.stop_reason == "end of range"
                and np.max(np.abs(first.x - up.x[-1])) <= DUPLICATE_TOL * (1.0 + np.max(np.abs(up.x)))):
            break   # the start at hi is where the first branch ended: continuing would retrace it
        branches.append(_continue(problem, first.x, p0, p1, opts, b))
    if all(br is None for br in branches):
        msg = f"the first point did not converge at Omega = {lo:g} (nor at {hi:g})"
        empty = FRCResult.empty(model, method, problem, msg)
        if throw:
            raise FRCError(msg, empty)
        return empty
    starts = [(lo, hi), (hi, lo)][:len(branches)]
    runs = [(br, p0, p1) for br, (p0, p1) in zip(branches, starts)]
    gaps = _open_intervals(runs, lo, hi)
    extra, notes, unresolved = [], [], []
    for a, c in gaps:
        found, left, note = _fill_gap(problem, a, c, opts, b)
        extra += found
        joined = _joined(runs, found)
        unresolved += left if joined else [(a, c)]
        notes.append(note if joined else note + "; the stopped branches' missing arcs were not "
                     f"found: Omega in ({a:.6g}, {c:.6g}) unresolved")
    kept = [br for br in branches if br is not None] + extra
    unresolved += [_asymptote(br) for br in kept if br.stop_reason == "unbounded"]
    up = kept[0]
    scale = 1.0 + max(np.max(np.abs(up.x)), 1.0)
    segments = [(up, np.ones(up.x.shape[0], dtype=bool))]
    for br in kept[1:]:
        keep = _merge([sg[0] for sg in segments], br, scale)
        if keep is not None:
            segments.append((br, keep))
    result = _assemble(model, problem, method, segments, opts, b)
    result.unresolved = [(float(a), float(c)) for a, c in unresolved]
    if failed or notes:      # part of the curve may be missing: say so
        result.success = False
        result.message = "; ".join([result.message] + failed + notes)
    if throw and not result.success:
        raise FRCError(f"frequency response over Omega in [{lo:g}, {hi:g}]: {result.message}",
                       result)
    if verify == "shooting":
        from .verify import verify_by_shooting   # here: shooting loads only to verify
        result.verification = verify_by_shooting(model, result, every=int(verify_every))
    return result


GAP_MIN = 1e-3          # gaps narrower than this fraction of the range are not seeded: the
                        # slivers left at an asymptote, where any seed climbs the same wall




def _fill_gap(problem, a, c, opts, b):
    """Seed a branch inside the uncovered interval ``(a, c)`` from the attractor a transient
    reaches at its middle, and continue it to both ends of the interval.

    Returns
    -------
    branches : list of Branch
    unresolved : list of (float, float)
        What is still uncovered: ``(a, c)`` less the Omega spans of the new branches.
    note : str
        What was done, for the result's message.
    """
    span = f"({a:.6g}, {c:.6g})"
    if c - a < GAP_MIN * max(abs(c), abs(a), 1.0):
        return [], [(a, c)], f"Omega in {span} not covered"
    mid = 0.5 * (a + c)
    guess = _time_domain_guess(problem, mid)
    seed = None
    if guess is not None:
        seed = solve(lambda X: problem.residual(X, mid)[:2], guess, jac=True, options=opts.solver)
    if seed is None or not seed.success:
        return [], [(a, c)], f"Omega in {span} not covered (no seed at {mid:.6g})"
    found = [_continue(problem, seed.x, mid, end, opts, b) for end in (a, c)]
    found = [br for br in found if br.p.size]
    covered = [(float(np.min(br.p)), float(np.max(br.p))) for br in found]
    left = _subtract((a, c), covered)
    reasons = ", ".join(br.stop_reason for br in found)
    tail = (f"; not covered: {', '.join(f'({u:.6g}, {v:.6g})' for u, v in left)}" if left
            else "; covered")
    return found, left, f"gap {span} seeded at {mid:.6g} ({reasons}){tail}"
