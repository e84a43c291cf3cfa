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
import math
from dataclasses import dataclass, field

import numpy as np

from . import metrics as _metrics
from .continuation import ContinuationOptions, SpecialPoint, continuation, point_between
from .frc_result import FRCResult
from .hb import DFProblem, HBProblem, hill
from .hb.hill import STABILITY_TOL
from .hb.reduction import invariant_split
from .model.params import check_omega
from .solve import SolverOptions, solve

GRAZING_BAND = 0.02     # relative distance of lam_min/lam_max to +-b within which steps shrink
GRAZING_FACTOR = 0.35   # step factor inside the band (the DF is only C1 there, SPEC 3)
DUPLICATE_TOL = 1e-3    # relative distance to the other branch below which a point is already on it
LARGE_RATIO = 3.0       # with unbounded_ratio: above 3x the start's |X| the step cap grows with
                        # |X| (ContinuationOptions.large_norm); the bounded curves of the hb
                        # planes stay below 2.7x
MONODROMY_RTOL = 1e-8    # the monodromy of stability="monodromy" (from the HB state, itself off
                         # the true orbit by the truncation): multipliers to ~1e-8 (BENCHMARKS.md,
                         # shooting), as ShootingOptions.jacobian_rtol
METHODS = ("df", "aft")
STABILITY_METHODS = ("hill", "monodromy", True, False, None)
CORRECTOR_TOL = 1e-12   # RMS residual of the corrector: near a resonance (|A^-1| ~ 1/(2 zeta))
                        # 1e-9 left points 2e-8 off the exact linear FRF
HILL_HARMONICS = 7      # truncation of Hill's matrix (see FRCOptions.hill_harmonics): on the
                        # 7-DOF gear its multipliers differ from the full H = 15 by < 3e-4
                        # (4 harmonics: 1.7e-3 on the middle branch); the reduced problem is
                        # 60-dimensional instead of 124 (about 2 ms per point instead of 7)


class FRCError(RuntimeError):
    """A frequency-response computation that failed (raised unless ``throw=False``)."""


@dataclass(frozen=True)
class FRCOptions:
    r"""Options of :func:`frequency_response`.

    Parameters
    ----------
    continuation : ContinuationOptions
        Step control of the pseudo-arclength continuation.
    solver : SolverOptions
        The Broyden solver of the first point.
    stability : {"hill", "monodromy", False}
        Multipliers at every point: Hill's method on the linearisation about the HB
        solution (``True`` means ``"hill"``; :mod:`hbgear.hb.reduction` makes it about
        2.5 ms per point on the 7-DOF gear), or the monodromy matrix of one period
        integrated from the HB state by the time integrator (about 2 ms per point there;
        for models the integrator cannot run, Hill is used), or none.  Both handle
        tooth friction (Hill through the friction couplings of
        :func:`hbgear.hb.reduction.coupling_pairs`).
    both_ends : bool
        Continue from both ends of the range and merge.
    grazing_band : float
        Steps shrink when ``lam_min`` or ``lam_max`` is within this fraction of
        ``b`` from a boundary.
    hill_harmonics : int or None
        Harmonics of Hill's matrix (None: all of the solution's).  The central
        exponents converge fast: at 7 harmonics the 7-DOF gear's multipliers
        agree with the time-domain monodromy to 3e-4.
    unbounded_ratio : float or None
        Stop a branch (reason "unbounded") where :math:`\|X\|_\infty` exceeds this
        multiple of its first point's: a branch that grows without bound towards an
        asymptote (a forced response at the edge of a parametric-instability tongue
        of the full-contact linear system, where the dead zone no longer matters).
        The Omega interval the curve then leaves uncovered is
        :attr:`FRCResult.unresolved`.  None: no bound.
    locate_stability : float or None
        Bisect the branch between consecutive points whose stability or impact state
        differ until they are at most this far apart in Omega (new points are corrected
        on the branch, with their multipliers), so that :meth:`FRCResult.state_at` places
        the change within it.  None: no refinement.
    monodromy_rtol : float
        Relative tolerance of the integration of ``stability="monodromy"`` (its
        absolute tolerance is 1e-2 of it); the multipliers are about this accurate.
    """

    continuation: ContinuationOptions = field(default_factory=lambda: ContinuationOptions(
        ds=0.02, ds_min=1e-7, ds_max=0.08, max_steps=4000, tol=CORRECTOR_TOL))
    solver: SolverOptions = field(default_factory=lambda: SolverOptions(tol=1e-10, max_iter=60))
    stability: object = "hill"
    both_ends: bool = True
    grazing_band: float = GRAZING_BAND
    hill_harmonics: int | None = HILL_HARMONICS
    unbounded_ratio: float | None = None
    locate_stability: float | None = None
    monodromy_rtol: float = MONODROMY_RTOL

    def __post_init__(self):
        if self.stability not in STABILITY_METHODS:
            raise ValueError(f"stability must be one of {STABILITY_METHODS}, got {self.stability!r}")
        if self.hill_harmonics is not None and (isinstance(self.hill_harmonics, bool)
                                                or int(self.hill_harmonics) != self.hill_harmonics
                                                or self.hill_harmonics < 1):
            raise ValueError(f"hill_harmonics must be an integer >= 1 or None, got {self.hill_harmonics!r}")
        if not isinstance(self.continuation, ContinuationOptions):
            raise ValueError(f"continuation must be a ContinuationOptions, got {self.continuation!r}")
        if not isinstance(self.solver, SolverOptions):
            raise ValueError(f"solver must be a SolverOptions, got {self.solver!r}")
        if self.unbounded_ratio is not None and not (
                isinstance(self.unbounded_ratio, (int, float)) and not isinstance(self.unbounded_ratio, bool)
                and math.isfinite(self.unbounded_ratio) and self.unbounded_ratio > 1):
            raise ValueError(f"unbounded_ratio must be None or a finite number > 1, "
                             f"got {self.unbounded_ratio!r}")
        if self.locate_stability is not None and not (
                isinstance(self.locate_stability, (int, float)) and not isinstance(self.locate_stability, bool)
                and math.isfinite(self.locate_stability) and self.locate_stability > 0):
            raise ValueError(f"locate_stability must be None or a finite number > 0, "
                             f"got {self.locate_stability!r}")
        if not (math.isfinite(self.grazing_band) and self.grazing_band >= 0):
            raise ValueError(f"grazing_band must be finite and >= 0, got {self.grazing_band!r}")
        if not (isinstance(self.monodromy_rtol, (int, float)) and not isinstance(self.monodromy_rtol, bool)
                and 1e-14 <= self.monodromy_rtol <= 1e-3):
            raise ValueError(f"monodromy_rtol must be a number in [1e-14, 1e-3], got {self.monodromy_rtol!r}")


def _check_range(omega):
    try:
        lo, hi = (float(v) for v in omega)
    except (TypeError, ValueError):
        raise ValueError(f"omega must be a pair (lo, hi), got {omega!r}") from None
    check_omega(lo, "omega lo")
    check_omega(hi, "omega hi")
    if not hi > lo:
        raise ValueError(f"omega range must have lo < hi, got ({lo}, {hi})")
    return lo, hi


def make_problem(model, method="aft", harmonics=15, subharmonic=1, samples=None, condense=None):
    """The HB problem for ``model``: DF (mean + first harmonic) or AFT.

    A model with tooth friction (``mu > 0``) needs ``method="aft"``; its default
    ``samples`` is :func:`hbgear.hb.aft.friction_samples`.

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
    if condense is None:
        condense = model.mesh is not None and model.ndof > 1
    return HBProblem(model, int(harmonics), nu=subharmonic, N=samples, condense=condense)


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


def _full(problem, X, omega):
    return problem.expand(X, omega) if hasattr(problem, "expand") else np.asarray(X, float)


def _lam_extremes(problem, X):
    """Sampled ``(lam_min, lam_max)`` of one solution (no Newton polish: the grazing
    step hook needs them to about 1e-5 of ``b``; the result's come from :func:`_all_extremes`)."""
    lo, hi = problem.extrema(X, refine=False)
    return float(lo), float(hi)


def _all_extremes(problem, Xs):
    """``(lam_min, lam_max)`` of every solution, arrays of shape (m,), in one batched call."""
    lo, hi = problem.extrema(np.asarray(Xs, dtype=float).reshape(len(Xs), -1))
    return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)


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
    from .timedomain import Flow, IntegrationError, static_state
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
    def residual(x, p):
        return problem.residual(x, p)

    inside = [False]

    def step_hook(x, p):
        """Shrink the step once on entering the grazing band (the DF is only C1 there)."""
        if b is None or options.grazing_band == 0:
            return 1.0
        lo, hi = _lam_extremes(problem, x)
        d = min(abs(lo - b), abs(lo + b), abs(hi - b), abs(hi + b)) / b
        entering = d < options.grazing_band and not inside[0]
        inside[0] = d < options.grazing_band
        return GRAZING_FACTOR if entering else 1.0

    copts = options.continuation
    if options.unbounded_ratio is not None:
        x0 = max(float(np.max(np.abs(X0))), np.finfo(float).tiny)
        copts = dataclasses.replace(copts, max_norm=options.unbounded_ratio * x0,
                                    large_norm=min(LARGE_RATIO, options.unbounded_ratio) * x0)
    def expand_hook(x, p):
        """The full vector, recovered right after the corrector's last residual (cached)."""
        return {"X_full": problem.expand(x, p)}

    condensed = getattr(problem, "full", problem) is not problem
    return continuation(residual, X0, p0, p_end, options=copts, step_hook=step_hook,
                        point_hook=expand_hook if condensed else None)


MERGE_CHUNK = 2_000_000  # elements of the point-to-chord array formed at once (16 MB)


def _chord_distance(U, D):
    """Distance of every row of ``D`` (k, d) to the polyline through the rows of ``U``,
    in chunks of ``D`` (two max_steps branches would otherwise need an array of
    k x m x d doubles: 95 GB for 20 000-point branches)."""
    if U.shape[0] == 1:
        return np.max(np.abs(D - U[0]), axis=1)
    a, d = U[:-1], U[1:] - U[:-1]                      # chords
    dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    out = np.empty(D.shape[0])
    step = max(1, MERGE_CHUNK // max(1, a.size))
    for k in range(0, D.shape[0], step):
        Dk = D[k:k + step]
        t = np.clip(np.einsum("kij,ij->ki", Dk[:, None, :] - a[None], d) / dd, 0.0, 1.0)
        near = a[None] + t[..., None] * d[None]
        out[k:k + step] = np.min(np.linalg.norm(Dk[:, None, :] - near, axis=2), axis=1)
    return out


MERGE_SAG = 0.25         # a chord whose Hermite midpoint sags by more than this fraction of the
MERGE_REFINE = 8         # duplicate tolerance from it is replaced by this many Hermite sub-chords


def _polyline(br, tol):
    """The points ``(x, p)`` of a branch as a polyline close to the curve: a long chord on
    a bend (the continuation's steps reach 0.08 in scaled arclength, and a chord's sag
    grows with the square of its length) is replaced by sub-chords of the cubic Hermite
    through its ends and their tangents, so that a point of the other continuation on the
    same curve is recognised within ``tol``."""
    U = np.column_stack([br.x, br.p])
    tangent = getattr(br, "tangent", None)
    if U.shape[0] < 2 or tangent is None or tangent.shape != U.shape:
        return U
    sc = np.append(np.broadcast_to(br.scale, (U.shape[1] - 1,)), 1.0)
    T = tangent * sc                                  # d(x, p)/ds, s the scaled arclength
    L = np.linalg.norm(np.diff(U / sc, axis=0), axis=1)[:, None]
    a, b, ta, tb = U[:-1], U[1:], L * T[:-1], L * T[1:]
    sag = np.linalg.norm((ta - tb) / 8.0, axis=1)     # Hermite midpoint - chord midpoint
    bent = np.flatnonzero(sag > MERGE_SAG * tol)
    if bent.size == 0:
        return U
    s = np.arange(1, MERGE_REFINE)[:, None] / MERGE_REFINE
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    pieces = np.split(U, bent + 1)
    out = [pieces[0]]
    for i, piece in zip(bent, pieces[1:]):
        out.append(h00 * a[i] + h10 * ta[i] + h01 * b[i] + h11 * tb[i])
        out.append(piece)
    return np.vstack(out)


def _merge(up, down, scale):
    """Mask of the points of ``down`` that are not on ``up`` (None if there are none).

    ``up`` may be one branch or a list of branches (the points must be on none of them).
    A point is on a branch when it lies within ``DUPLICATE_TOL * scale`` of the
    chord between two consecutive points (so the two continuations'
    different step sequences along one curve do not count as new points); on a bend
    the chords follow the curve's Hermite interpolant (:func:`_polyline`).
    """
    if down is None or down.x.shape[0] == 0:
        return None
    D = np.column_stack([down.x, down.p])
    keep = np.ones(D.shape[0], dtype=bool)
    for br in (up if isinstance(up, list) else [up]):
        tol = DUPLICATE_TOL * scale * max(1.0, float(np.sqrt(D.shape[1])))
        keep &= _chord_distance(_polyline(br, tol), D) > tol
    return keep if keep.any() else None


def frequency_response(model, omega=(0.2, 2.5), *, method="aft", harmonics=15, subharmonic=1,
                       samples=None, condense=None, start=None, options=None, throw=True,
                       verify=None, verify_every=1):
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
    condense : bool, optional
        Condense the linear DOFs onto ``lam``'s harmonics (default for gears).
    start : FRCResult, optional
        A previous result (e.g. a DF curve) whose first point seeds this one.
    options : FRCOptions, optional
    throw : bool
        Raise :class:`FRCError` when the first point does not converge.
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
    problem = make_problem(model, method, harmonics, subharmonic, samples, condense)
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
        if throw:
            raise FRCError(msg)
        return FRCResult.empty(model, method, problem, msg)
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
    if verify == "shooting":
        result.verification = verify_by_shooting(model, result, every=int(verify_every))
    return result


CLOSED = ("end of range", "left the range")   # stop reasons of a branch that joins the range's ends
GAP_MIN = 1e-3          # gaps narrower than this fraction of the range are not seeded: the
                        # slivers left at an asymptote, where any seed climbs the same wall


def _open_intervals(runs, lo, hi):
    """The Omega intervals the continuations from the ends leave uncovered.

    ``runs`` holds ``(branch or None, p0, p_end)``.  A branch that reached ``p_end`` or
    returned beyond ``p0`` is closed.  Two open ends (a branch stopped at ``p``, or a
    start that did not converge, at ``p0``) leave the arc between them, at least the
    interval between their parameters; one open end leaves the interval from it to the
    end of the range it was heading for.
    """
    ends = []
    for br, p0, p1 in runs:
        if br is None:
            ends.append((p0, 1.0 if p1 > p0 else -1.0))
        elif br.stop_reason not in CLOSED:
            heading = float(np.sign(br.tangent[-1][-1])) or (1.0 if p1 > p0 else -1.0)
            ends.append((float(br.p[-1]), heading))
    if not ends:
        return []
    if len(ends) == 1:
        p, heading = ends[0]
        return [(p, hi) if heading > 0 else (lo, p)]
    ps = [p for p, _ in ends]
    return [(min(ps), max(ps))] if max(ps) > min(ps) else []


JOIN_TOL = 1e-2         # relative distance below which a seeded branch passes through a stop point


def _joined(runs, found):
    """Whether the branches ``found`` in a gap account for the open ends of ``runs``.

    An end that stopped "unbounded" climbs an asymptote: its missing arc is the sliver up
    to it (:func:`_asymptote`), so it needs nothing from the gap.  Any other open end (a
    step too small, max steps, a start that did not converge) is accounted for only when
    a found branch passes through its stop point (or, for a failed start, reaches it):
    otherwise the arc that continues it may lie anywhere in the gap and the gap's states
    stay unknown, whatever else the seed found.
    """
    for br, p0, _ in runs:
        if br is not None and br.stop_reason in CLOSED + ("unbounded",):
            continue
        if br is None:
            ok = any(np.any(np.isclose(f.p, p0, rtol=0, atol=1e-12)) for f in found)
        else:
            y = np.append(br.x[-1], br.p[-1])[None]
            scale = 1.0 + float(np.max(np.abs(br.x[-1])))
            ok = any(_chord_distance(np.column_stack([f.x, f.p]), y)[0] <= JOIN_TOL * scale
                     for f in found if f.p.size)
        if not ok:
            return False
    return True


def _asymptote(br):
    r"""The Omega interval between where an unbounded branch stopped and its asymptote,
    estimated from the last two points with :math:`\|x\| \approx c / |p^* - p|`
    (a pole of the full-contact linear response): it holds solutions not computed."""
    p1, p2 = float(br.p[-2]), float(br.p[-1])
    n1, n2 = float(np.max(np.abs(br.x[-2]))), float(np.max(np.abs(br.x[-1])))
    p_star = (p2 * n2 - p1 * n1) / (n2 - n1) if n2 > n1 else p2
    if not np.isfinite(p_star) or abs(p_star - p2) > 10 * abs(p2 - p1) + 1e-12:
        p_star = p2 + 10 * (p2 - p1)    # no pole-like growth: a wider, conservative interval
    return (min(p2, p_star), max(p2, p_star))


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


def _subtract(interval, covered):
    """``interval`` less the union of the closed intervals ``covered`` (a list of pairs)."""
    out = [interval]
    for u, v in covered:
        nxt = []
        for a, c in out:
            if v <= a or u >= c:
                nxt.append((a, c))
                continue
            if u > a:
                nxt.append((a, u))
            if v < c:
                nxt.append((v, c))
        out = nxt
    return out


def verify_by_shooting(model, result, every=1):
    """Re-solve points of an FRC by shooting from the HB state; the disagreement.

    Returns
    -------
    dict
        ``index``, ``omega``, ``converged``, ``stable_hb``, ``stable_shooting``,
        ``d_lam_min``, ``d_lam_max`` (HB minus shooting), ``max_abs_mu_hb``,
        ``max_abs_mu_shooting`` (lists, one entry per checked point), plus the
        summary ``stability_mismatches`` and ``max_d_lam``.
    """
    from .shooting import periodic_orbit
    nu = result.subharmonic
    out = {k: [] for k in ("index", "omega", "converged", "stable_hb", "stable_shooting",
                           "d_lam_min", "d_lam_max", "max_abs_mu_hb", "max_abs_mu_shooting")}
    for i in range(0, result.omega.size, every):
        w = float(result.omega[i])
        orb = periodic_orbit(model, w, period=nu, guess=_state_at_zero(model, result.X[i], w, nu),
                             throw=False)
        out["index"].append(i)
        out["omega"].append(w)
        out["converged"].append(bool(orb.success))
        out["stable_hb"].append(bool(result.stable[i]))
        out["stable_shooting"].append(bool(orb.stable) if orb.success else None)
        ok = orb.success and orb.lam_min is not None
        out["d_lam_min"].append(float(result.lam_min[i] - orb.lam_min) if ok else float("nan"))
        out["d_lam_max"].append(float(result.lam_max[i] - orb.lam_max) if ok else float("nan"))
        out["max_abs_mu_hb"].append(float(np.max(np.abs(result.multipliers[i]))))
        out["max_abs_mu_shooting"].append(float(np.max(np.abs(orb.multipliers))) if orb.success
                                          else float("nan"))
    checked = [j for j, c in enumerate(out["converged"]) if c]
    out["stability_mismatches"] = int(sum(out["stable_hb"][j] != out["stable_shooting"][j]
                                          for j in checked))
    d = [max(abs(out["d_lam_min"][j]), abs(out["d_lam_max"][j])) for j in checked]
    out["max_d_lam"] = float(max(d)) if d else float("nan")
    out["not_converged"] = len(out["converged"]) - len(checked)
    return out


def _assemble(model, problem, method, segments, opts, b):
    omegas, Xs, Xfull, branch, specials, mults, stabs = [], [], [], [], [], [], []
    stability = _stability_function(model, problem, opts)
    n2 = 2 * model.ndof
    no_mult = np.full(n2, np.nan + 0j)
    offset = 0
    for k, (br, keep) in enumerate(segments):
        idx = np.flatnonzero(keep)
        pts = []
        for i in idx:
            d = br.data[i] if i < len(br.data) else {}
            xf = d["X_full"] if "X_full" in d else _full(problem, br.x[i], br.p[i])
            mu, st = stability(br.x[i], xf, float(br.p[i])) if stability else (no_mult, False)
            pts.append(_Pt(br.x[i], float(br.p[i]), br.tangent[i], xf, mu, st, int(i)))
        if stability and opts.locate_stability is not None:
            pts = _refine(problem, br, pts, opts, b, stability)
        remap = {}
        for j, pt in enumerate(pts):
            omegas.append(pt.p)
            Xs.append(pt.x)
            Xfull.append(pt.xf)
            mults.append(pt.mu)
            stabs.append(pt.stable)
            branch.append(k)
            if pt.orig is not None:
                remap[pt.orig] = offset + j
        for sp in br.special_points:
            if sp.index in remap:
                specials.append(SpecialPoint(kind=sp.kind, p=sp.p, index=remap[sp.index],
                                             x=sp.x, bracket=sp.bracket, data=sp.data))
        offset += len(pts)
    omegas = np.array(omegas)
    m = omegas.size
    lam_min, lam_max = _all_extremes(problem, Xs)
    mult = np.array(mults).reshape(m, n2)
    stable = np.array(stabs, dtype=bool).reshape(m)
    impact = np.array([int(_metrics.impact_state(v, b)[0]) if b is not None else -1 for v in lam_min])
    branch = np.array(branch)
    fold_idx = {sp.index for sp in specials if sp.kind == "fold"}
    specials += [sp for sp in _stability_changes(omegas, branch, stable, mult, opts.stability)
                 if not (sp.kind == "sn" and fold_idx & {sp.index - 1, sp.index, sp.index + 1})]
    specials += _grazing_points(omegas, branch, lam_min, lam_max, b)
    specials.sort(key=lambda s: (s.index, s.p))
    success = all(br.success for br, _ in segments)
    messages = "; ".join(f"branch {k}: {br.stop_reason}" for k, (br, _) in enumerate(segments))
    return FRCResult(omega=omegas, X=np.array(Xfull), lam_min=lam_min, lam_max=lam_max,
                     stable=stable, multipliers=mult, impact_state=impact, branch=branch,
                     special_points=specials, method=method,
                     harmonics=getattr(getattr(problem, "fourier", None), "H", 1),
                     subharmonic=getattr(getattr(problem, "fourier", None), "nu", 1),
                     dof_names=tuple(model.dof_names), b=b, success=success, message=messages,
                     system_name=model.name)


@dataclass
class _Pt:
    """One point of a segment being assembled (``orig``: its index on the branch, None if
    inserted by :func:`_refine`)."""

    x: np.ndarray
    p: float
    t: np.ndarray
    xf: np.ndarray
    mu: np.ndarray
    stable: bool
    orig: int | None


MAX_BISECTIONS = 12     # per stability or impact-state change: 2^-12 of a segment


def _refine(problem, br, pts, opts, b, stability):
    """Bisect every pair of consecutive branch points whose stability or impact state
    differ until they are at most ``opts.locate_stability`` apart in Omega.

    ``state_at`` interpolates between the points, and where a pair of multipliers
    collides on the real axis and leaves the unit circle, ``max |mu|`` grows like a square
    root: linear interpolation across a long segment puts the change far off (0.03 in
    Omega on the hb preset at alpha = 0.2).  Inserted points are corrected on the branch
    (:func:`hbgear.continuation.point_between`)."""
    tol = float(opts.locate_stability)
    residual = problem.residual

    def key(pt):
        lo = _lam_extremes(problem, pt.x)[0]
        return pt.stable, (_metrics.impact_state(lo, b)[0] if b is not None else None)

    out = [pts[0]] if pts else []
    keys = [key(pts[0])] if pts else []
    for nxt in pts[1:]:
        a, ka = out[-1], keys[-1]
        kc = key(nxt)
        adjacent = a.orig is not None and nxt.orig == a.orig + 1
        inserted = []
        c, kcur = nxt, kc
        for _ in range(MAX_BISECTIONS if adjacent else 0):
            if ka == kcur or abs(c.p - a.p) <= tol:
                break
            pair = _Pair(np.array([a.x, c.x]), np.array([a.p, c.p]), np.array([a.t, c.t]), br.scale)
            got = point_between(residual, pair, 0, 0.5, opts.continuation)
            if got is None:
                break
            x, p, t = got
            xf = _full(problem, x, p)
            mu, st = stability(x, xf, p)
            mid = _Pt(x, p, t, xf, mu, st, None)
            km = key(mid)
            inserted.append(mid)
            if km != ka:
                c, kcur = mid, km
            else:
                a, ka = mid, km
        if inserted:
            y0 = np.append(out[-1].x / br.scale, out[-1].p)
            t0 = out[-1].t
            inserted.sort(key=lambda q: float(t0 @ (np.append(q.x / br.scale, q.p) - y0)))
            for q in inserted:
                out.append(q)
                keys.append(key(q))
        out.append(nxt)
        keys.append(kc)
    return out


@dataclass
class _Pair:
    """Two consecutive points in the form :func:`~hbgear.continuation.point_between` reads."""

    x: np.ndarray
    p: np.ndarray
    tangent: np.ndarray
    scale: np.ndarray


def _stability_function(model, problem, opts):
    """``f(X, X_full, omega) -> (multipliers, stable)`` of one point (see
    FRCOptions.stability), or None without stability."""
    if not opts.stability:
        return None
    nu = getattr(getattr(problem, "fourier", None), "nu", 1)
    if opts.stability == "monodromy":
        from .timedomain import Flow, IntegratorOptions
        split = invariant_split(model)
        try:
            # one packed model for the whole curve, re-targeted to each frequency (at_omega)
            base = Flow(model, 1.0, IntegratorOptions(rtol=opts.monodromy_rtol,
                                                      atol=opts.monodromy_rtol * 1e-2),
                        ncol=2 * model.ndof if split is None else split.basis.shape[1])
        except ValueError:          # an element the time integrator does not support
            pass
        else:
            def monodromy(X, Xf, omega):
                mu = _monodromy_multipliers(model, Xf, float(omega), nu, base, split)
                return mu, bool(np.max(np.abs(mu)) < 1 + STABILITY_TOL)
            return monodromy

    def by_hill(X, Xf, omega):
        hr = hill(problem, X, omega, harmonics=opts.hill_harmonics)
        return hr.multipliers, hr.stable
    return by_hill


def _state_at_zero(model, X, omega, nu):
    """``[q(0), q'(0)]`` of a harmonic-major solution vector."""
    Q = np.asarray(X).reshape(-1, model.ndof)      # [q0, qc1, qs1, ...] at theta = 0:
    c = np.zeros(Q.shape[0])                       # q(0) = q0 + sum qc_k,
    c[0] = 1.0                                     # q'(0) = w sum k qs_k
    c[1::2] = 1.0
    s = np.zeros(Q.shape[0])
    s[2::2] = (omega / nu) * np.arange(1, (Q.shape[0] - 1) // 2 + 1)
    return np.concatenate([c @ Q, s @ Q])


def _monodromy_multipliers(model, X, omega, nu, base=None, split=None):
    """Eigenvalues of the monodromy of the period ``nu T`` from the HB state, sorted by
    modulus.  ``base``: a flow of the model to re-target, with 2n tangent columns, or with
    one per basis vector of ``split`` (:func:`hbgear.hb.reduction.invariant_split`: the
    columns then start along the invariant subspace, and the other multipliers are
    those of the time-invariant quotient)."""
    n2 = 2 * model.ndof
    if base is None:
        from .timedomain import Flow, IntegratorOptions
        base = Flow(model, 1.0, IntegratorOptions(rtol=MONODROMY_RTOL, atol=MONODROMY_RTOL * 1e-2),
                    ncol=n2 if split is None else split.basis.shape[1])
    flow = base.retarget(omega)            # the curve's one flow, moved in place
    start = np.eye(n2) if split is None else split.basis.T          # one column per row
    y0 = np.concatenate([_state_at_zero(model, X, omega, nu), start.ravel()])
    y1, _ = flow.advance(y0, 0.0, nu * flow.period)
    cols = y1[n2:].reshape(start.shape[0], n2).T                     # Phi @ start.T
    mu = np.linalg.eigvals(cols) if split is None else \
        split.multipliers(split.basis.T @ cols, nu * flow.period)
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def _stability_changes(omega, branch, stable, mult, computed):
    """Stability changes between consecutive points, classified by the multiplier
    that crosses the unit circle: real > 0 (SN / fold), real < 0 (PD), complex (NS)."""
    if not computed:
        return []
    out = []
    for i in range(omega.size - 1):
        if branch[i] != branch[i + 1] or stable[i] == stable[i + 1]:
            continue
        j = i + 1 if stable[i] else i       # the unstable side holds the crossing multiplier
        mu = mult[j][np.argmax(np.abs(mult[j]))]
        if abs(mu.imag) > 1e-6 * max(1.0, abs(mu)):
            kind = "ns"
        elif mu.real < 0:
            kind = "pd"
        else:
            kind = "sn"
        out.append(SpecialPoint(kind=kind, p=0.5 * (omega[i] + omega[i + 1]), index=i, x=None,
                                bracket=(float(omega[i]), float(omega[i + 1])),
                                data={"multiplier": [float(mu.real), float(mu.imag)]}))
    return out


def _grazing_points(omega, branch, lam_min, lam_max, b):
    """``lam_min`` or ``lam_max`` crossing ``+-b`` between consecutive points (linear interpolation)."""
    if b is None:
        return []
    out = []
    for i in range(omega.size - 1):
        if branch[i] != branch[i + 1]:
            continue
        for name, v in (("lam_min", lam_min), ("lam_max", lam_max)):
            for level in (b, -b):
                a, c = v[i] - level, v[i + 1] - level
                if a == 0 or a * c < 0:
                    t = a / (a - c) if a != c else 0.0
                    w = omega[i] + t * (omega[i + 1] - omega[i])
                    out.append(SpecialPoint(kind="grazing", p=float(w), index=i, x=None,
                                            bracket=(float(omega[i]), float(omega[i + 1])),
                                            data={"extreme": name, "level": float(level)}))
    return out
