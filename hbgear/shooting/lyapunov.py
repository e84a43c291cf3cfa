"""The largest Lyapunov exponent: quasi-periodic (``QP``) or chaotic (``C``).

One tangent vector :math:`v` of the variational equations :math:`v' = F_x v`
is integrated with the state, its growth read every excitation period
(Benettin, Galgani, Giorgilli & Strelcyn 1980):

.. math::

    \\lambda_1 = \\frac{1}{K T} \\sum_{k=1}^{K} \\ln \\frac{\\|v(kT)\\|}{\\|v((k-1)T)\\|},

and renormalised after stretches of periods whose growth stays far from overflow (the
logarithms telescope, so the stretches' length changes only the rounding).

The uncertainty is the standard error of the means of ``blocks`` consecutive
blocks of periods.  With ``min_periods`` the run is adaptive: it stops after
``min_periods`` when the label is already clear (the exponent is more than three
classification bands from zero, or less than a third of one), and otherwise goes
on, doubling, up to ``periods``.  On the compiled path the tangent rides on
the grid propagators (:mod:`hbgear.timedomain._propagator`), about three
times cheaper per period than the switching kernel. A state map labels a cell with no stable
periodic orbit ``QP`` when :math:`\\lambda_1` is 0 within tolerance and ``C`` when it is
positive; a clearly negative exponent means the motion settles on a periodic attractor
(``"P"``, e.g. of a period above ``pmax``).  The exponent is per unit of the dimensionless
time :math:`\\tau`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from ..hb.reduction import observable_split
from ..defaults import TRANSIENT   # periods discarded before the estimate
from ..metrics import CHAOTIC_LABEL, QUASI_PERIODIC_LABEL
from ..model.params import check_omega
from ..errors import INTEGRATION_FAILED, SUCCESS, LyapunovError
from ..timedomain import Flow, IntegrationError, IntegratorOptions, static_state

PERIODS = 2000         # periods averaged: the estimate of a zero exponent decays like 1/(K T)
BLOCKS = 20            # blocks for the standard error
ZERO_TOL = 2e-3        # |lambda| below this (per unit tau) counts as zero: a bounded, non-
                       # decaying tangent gives ~ln(growth)/(K T) ~ 1e-4 after 2000 periods
SIGMAS = 3.0           # ... or below this many standard errors
PERIODIC_LABEL = "P"
CLEAR_FACTOR = 3.0     # an adaptive run stops once |lambda| > 3 bands (C or P) or < band / 3 (QP)
RENORM = 10            # periods between renormalisations of the tangent at least ...
RENORM_TIME = 120.0    # ... or as many as fit in this time (tau; at most RENORM_MAX periods): the
RENORM_MAX = 50        # growth between renormalisations stays below e^(120 |lambda|), far from
                       # overflow for |lambda| < 5, and fewer, longer integrations cost less
RENORM_GROWTH = 120.0  # after the first stretch, the next ones last as long as the growth seen
RENORM_LONG = 200      # so far keeps below e^120 (at most this many periods): a near-zero
                       # exponent (QP, P) then takes one or two integrations instead of eight


@dataclass
class LyapunovResult:
    """Largest Lyapunov exponent of the motion from a given state.

    Attributes
    ----------
    exponent : float
        :math:`\\lambda_1` per unit time.
    stderr : float
        Standard error over the blocks.
    label : {"QP", "C", "P"}
    periods, blocks : int
    blocks_exponent : ndarray, shape (blocks,)
    state : ndarray, shape (2n,)
        The state at the end (phase 0).
    tangent : ndarray, shape (2n,)
        The normalised tangent vector at the end.
    clear : bool
        Whether the label is clear of the classification boundaries (the
        stopping test of an adaptive run).  Not a failure when False: the label is
        then the best estimate of the run.
    success, status, message
        ``False``, ``INTEGRATION_FAILED`` (:mod:`hbgear.errors`) when an integration
        failed (``throw=False``); else ``True``, ``SUCCESS``.
    """

    exponent: float
    stderr: float
    label: str
    periods: int
    blocks: int
    blocks_exponent: np.ndarray
    state: np.ndarray
    tangent: np.ndarray | None = None
    clear: bool = True
    success: bool = True
    status: int = SUCCESS
    message: str = "exponent estimated"

    def to_dict(self):
        return dict(exponent=float(self.exponent), stderr=float(self.stderr), label=self.label,
                    periods=int(self.periods), blocks=int(self.blocks),
                    success=bool(self.success), status=int(self.status), message=self.message)


def classify(exponent, stderr, zero_tol=ZERO_TOL, sigmas=SIGMAS):
    """``"C"``, ``"QP"`` or ``"P"`` from the exponent and its uncertainty."""
    band = max(zero_tol, sigmas * stderr)
    if exponent > band:
        return CHAOTIC_LABEL
    if exponent >= -band:
        return QUASI_PERIODIC_LABEL
    return PERIODIC_LABEL


def _count(name, value, low):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def _clear(exponent, stderr, zero_tol):
    """Whether the label of ``exponent`` is clear of the classification boundaries."""
    band = max(zero_tol, SIGMAS * stderr)
    return abs(exponent) > CLEAR_FACTOR * band or abs(exponent) < band / CLEAR_FACTOR


@dataclass(frozen=True)
class LyapunovOptions:
    """Options of :func:`lyapunov_exponent`.

    Parameters
    ----------
    transient : int
        Periods integrated (state only) before the estimate.
    periods : int
        Periods of the estimate, a multiple of ``blocks``.
    blocks : int
        Blocks for the standard error (>= 2).
    zero_tol : float
        Exponents within ``max(zero_tol, 3 stderr)`` of 0 are ``QP``.
    seed : int
        Seed of the random initial tangent vector.
    min_periods : int or None
        Make the run adaptive: stop after ``min_periods`` (a multiple of
        ``blocks``) if the label is clear, else double up to ``periods``.
        None: always ``periods``.
    integrator : IntegratorOptions
    """

    transient: int = TRANSIENT
    periods: int = PERIODS
    blocks: int = BLOCKS
    zero_tol: float = ZERO_TOL
    seed: int = 0
    min_periods: int | None = None
    integrator: IntegratorOptions = field(default_factory=IntegratorOptions)

    def __post_init__(self):
        _count("transient", self.transient, 0)
        blocks = _count("blocks", self.blocks, 2)
        periods = _count("periods", self.periods, blocks)
        if periods % blocks:
            raise ValueError(f"periods ({periods}) must be a multiple of blocks ({blocks})")
        if self.min_periods is not None:
            mp = _count("min_periods", self.min_periods, blocks)
            if mp % blocks or mp > periods:
                raise ValueError(f"min_periods ({mp}) must be a multiple of blocks ({blocks}) "
                                 f"and <= periods ({periods})")
        z = self.zero_tol
        if isinstance(z, bool) or not isinstance(z, (int, float)) or not (math.isfinite(z) and z >= 0):
            raise ValueError(f"zero_tol must be finite and >= 0, got {z!r}")
        _count("seed", self.seed, 0)
        if not isinstance(self.integrator, IntegratorOptions):
            raise ValueError(f"integrator must be an IntegratorOptions, got {self.integrator!r}")


_SHORTHANDS = ("transient", "periods", "blocks", "zero_tol", "seed", "min_periods")


def lyapunov_exponent(system, omega, x0=None, *, options=None, throw=True, transient=None,
                      periods=None, blocks=None, zero_tol=None, seed=None, min_periods=None):
    """The largest Lyapunov exponent of the motion of ``system`` at ``omega``.

    Parameters
    ----------
    system : System
    omega : float
    x0 : array_like, shape (2n,), optional
        Start state (default the static equilibrium).
    options : LyapunovOptions or IntegratorOptions, optional
        The run's settings; an ``IntegratorOptions`` stands for
        ``LyapunovOptions(integrator=...)``.
    throw : bool
        Raise :class:`~hbgear.errors.LyapunovError` when the integration fails;
        ``False`` returns the result with ``success=False`` (exponent NaN).
    transient, periods, blocks, zero_tol, seed, min_periods
        Shorthands for the fields of :class:`LyapunovOptions` (they override ``options``).

    Returns
    -------
    LyapunovResult
    """
    omega = check_omega(omega)
    if options is None:
        base = {}
    elif isinstance(options, IntegratorOptions):
        base = {"integrator": options}
    elif isinstance(options, LyapunovOptions):
        base = {f.name: getattr(options, f.name) for f in fields(LyapunovOptions)}
    else:
        raise ValueError(f"options must be a LyapunovOptions or IntegratorOptions, got {options!r}")
    loose = dict(transient=transient, periods=periods, blocks=blocks, zero_tol=zero_tol,
                 seed=seed, min_periods=min_periods)
    base.update({k: v for k, v in loose.items() if v is not None})
    opts = LyapunovOptions(**base)
    n2 = 2 * system.ndof
    x = static_state(system) if x0 is None else np.array(x0, dtype=float)
    if x.shape != (n2,) or not np.all(np.isfinite(x)):
        raise ValueError(f"x0 must be a finite array of shape ({n2},), got {np.shape(x0)}")
    min_p = opts.periods if opts.min_periods is None else opts.min_periods
    try:
        flow = Flow(system, omega, opts.integrator, ncol=1,
                    grid_tangents=True).use_split(observable_split(system))
        if opts.transient:
            flow0 = flow.with_columns(0)    # shares the grid propagators with the tangent flow
            x, _ = flow0.advance(x, 0.0, opts.transient * flow.period)
        return estimate_exponent(flow, x, periods=opts.periods, blocks=opts.blocks,
                                 zero_tol=opts.zero_tol, seed=opts.seed, min_periods=min_p)
    except IntegrationError as err:
        nan = float("nan")
        res = LyapunovResult(nan, nan, "", 0, opts.blocks, np.full(opts.blocks, nan),
                             np.full(n2, nan), None, False, success=False,
                             status=INTEGRATION_FAILED, message=f"the integration failed: {err}")
        if throw:
            raise LyapunovError(f"Lyapunov exponent at omega={omega:g}: {res.message}", res) from err
        return res


def estimate_exponent(flow, x, *, periods=PERIODS, blocks=BLOCKS, zero_tol=ZERO_TOL, seed=0,
                      min_periods=None, tangent=None, floor=None):
    """The exponent from state ``x`` (already on the attractor) on ``flow``.

    ``flow`` is a :class:`~hbgear.timedomain.Flow` with one tangent column
    (``ncol=1``); the arguments are those of :func:`lyapunov_exponent`, checked
    there.  Lets a caller reuse the flow (and its grid propagators) of its
    own transient.  ``tangent`` (shape (2n,), nonzero) starts the tangent
    vector instead of a random one: the final tangent of a neighbouring
    parameter value is already aligned with the most expanding direction.

    ``floor`` (None or a float) is the largest exponent of a part of the motion the flow
    does not carry: on the observed system of :func:`hbgear.shooting.observed_system`,
    the real parts of the unobservable eigenvalues (:attr:`ObservedSystem.floor`).  The
    full system's exponent is then the larger of the two, and so is each block's.
    """
    n2 = 2 * flow.n
    T = flow.period
    min_periods = periods if min_periods is None else min_periods
    v = None if tangent is None else np.asarray(tangent, dtype=float)
    if v is None or v.shape != (n2,) or not np.all(np.isfinite(v)) or not np.any(v):
        v = np.random.default_rng(seed).standard_normal(n2)
    y = np.concatenate([np.asarray(x, dtype=float), v / np.linalg.norm(v)])
    logs = np.empty(periods)
    renorm = min(RENORM_MAX, max(RENORM, int(RENORM_TIME / T)))
    done, target = 0, min_periods
    while True:
        while done < target:
            k = min(renorm, target - done)
            y, ys = flow.advance(y, 0.0, k * T, T * np.arange(1, k + 1))
            norms = np.linalg.norm(ys[:, n2:], axis=1)
            logs[done:done + k] = np.log(norms / np.concatenate([[1.0], norms[:-1]]))
            y[n2:] /= norms[-1]
            done += k
            rate = abs(float(np.log(norms[-1]))) / (k * T)      # this stretch's growth per tau
            renorm = max(RENORM, min(RENORM_LONG, int(RENORM_GROWTH / max(rate * T, 1e-300))))
        per_block = logs[:done].reshape(blocks, -1).sum(axis=1) / (done // blocks * T)
        exponent = float(logs[:done].sum() / (done * T))
        if floor is not None:
            per_block = np.maximum(per_block, floor)
            exponent = max(exponent, float(floor))
        stderr = float(np.std(per_block, ddof=1) / math.sqrt(blocks))
        if done >= periods or _clear(exponent, stderr, zero_tol):
            break
        target = min(periods, 2 * done)
        target -= target % blocks
    return LyapunovResult(exponent, stderr, classify(exponent, stderr, zero_tol), done, blocks,
                          per_block, y[:n2].copy(), y[n2:].copy(),
                          _clear(exponent, stderr, zero_tol))
