"""The options of :func:`~hbgear.continuation.continuation`, its stop reasons and status
codes, and the constants of its step control, fold location and corner steps."""
from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np

from ..solve import _int_at_least, _real


# ------------------------------------------------------------- stop reasons
STOP_END_OF_RANGE = "end of range"
STOP_LEFT_RANGE = "left the range"
STOP_STEP_TOO_SMALL = "step too small"
STOP_MAX_STEPS = "max steps"
STOP_INITIAL_FAILED = "initial point did not converge"
STOP_UNBOUNDED = "unbounded"
STOP_REASONS = (STOP_END_OF_RANGE, STOP_LEFT_RANGE, STOP_STEP_TOO_SMALL, STOP_MAX_STEPS,
                STOP_INITIAL_FAILED, STOP_UNBOUNDED)
# Status codes: >= 0 is success.  "unbounded" (|x| passed max_norm) is not: the branch
# goes on beyond the bound, so the range is not covered.
# The codes are hbgear.errors' (the package's one table).
from ..errors import (INITIAL_FAILED, LEFT_RANGE, MAX_STEPS, STEP_TOO_SMALL,  # noqa: E402
                     UNBOUNDED)
from ..errors import SUCCESS as END_OF_RANGE  # noqa: E402
_STATUS = dict(zip(STOP_REASONS, (END_OF_RANGE, LEFT_RANGE, STEP_TOO_SMALL, MAX_STEPS,
                                   INITIAL_FAILED, UNBOUNDED)))

# ---------------------------------------------------------------- constants
# Newton's error after N_k iterations scales like a power of the step, so the
# step ratio is a root of the iteration ratio; 1/2 is Seydel's (2010, 4.6.1).
STEP_EXPONENT = 0.5
# A corrected point farther than this many step lengths from the prediction
# has most likely jumped to another branch: reject the step (shrink, retry).
MAX_CORRECTION = 1.0
# Newton iterations for the first point, where x0 may be a rough guess.
INITIAL_MAX_ITER = 50
# Regula-falsi (Illinois) iterations when locating a fold: superlinear, 3-6 on smooth
# branches; the cap bounds the work where the AFT makes dp/ds only piecewise smooth.
FOLD_MAX_ITER = 30
# A bracket shrunk to FOLD_JUMP_SHRINK of its length while the smaller |dp/ds| at its ends
# stayed above FOLD_JUMP_RATIO of its value means dp/ds jumps across zero (near a simple
# root |dp/ds| falls with the distance): a corner of a piecewise-smooth branch.
FOLD_JUMP_RATIO = 0.5
FOLD_JUMP_SHRINK = 0.1
# Bisect a corner until the bracket times max |dp/ds| (a bound on the error in p) is below
# this times max(1, |p|): the sampling that makes the corner moves the fold by far more
# (the one-DOF gear's AFT at N = 128 puts it at 0.4505 where the physical one is at 0.4550).
FOLD_CORNER_P_TOL = 1e-5
# Corners turning by more than 90 degrees.  A piecewise-smooth branch (the AFT of a dead
# zone: its Jacobian jumps where a sample crosses the backlash) can turn so sharply that
# the hyperplane orthogonal to the incoming tangent never meets the outgoing leg: every
# step longer than the distance to the corner fails, the accepted points pile up on the
# corner and the step shrinks below ds_min (the miter7 preset at alpha = 0.6, Omega = 0.4509:
# a 92-degree turn).  Once a failed step is below CORNER_TRIGGER * ds_max, the tangent of
# the leg beyond the corner (the null vector at the failed prediction, which lies past it)
# is tried as the new direction.
CORNER_TRIGGER = 1e-2
# The outgoing tangent is a new direction only if it is not (anti)parallel to the incoming
# one within this cosine; the accepted point must leave the incoming line by at least
# CORNER_MIN_SINE of its distance (it is not the incoming leg retraced).
CORNER_MAX_COS = 0.95
CORNER_MIN_SINE = 0.3
CORNER_LEG_POINTS = 4   # the incoming leg the corner step must not retrace: the last points
# Angle control: a step whose tangent turns by more than acos(MIN_TURN_COS) (53 degrees) is
# redone shorter, down to the corner trigger (a corner turns abruptly at any step).  A
# bigger turn in one step can leave the new tangent oriented back along the branch (the
# orientation keeps the sign of its product with the old one): on the miter7 preset at
# alpha = 0.313 a 69-degree turn at a fold made the branch retrace itself (the steps that
# stay below 53 degrees are the rest: 0.8, 37 degrees, cost the hb rows 10 % more steps).
MIN_TURN_COS = 0.6


def _finite(name, value):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not np.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")


@dataclass(frozen=True)
class ContinuationOptions:
    """Options of :func:`continuation`. Lengths are in scaled units of ``(x_s, p)``.

    Parameters
    ----------
    ds, ds_min, ds_max : float
        Initial, smallest and largest step, ``0 < ds_min <= ds <= ds_max``.
    max_steps : int
        Maximum number of accepted steps.
    target_iter : int
        Corrector iteration count :math:`N^*` the step adapts to.
    grow, shrink : float
        Step factor limits per step, ``grow >= 1``, ``0 < shrink < 1``;
        ``shrink`` is also the factor after a failed corrector.
    tol : float
        RMS residual tolerance of the corrector (bordered system).
    max_corrector_iter : int
        Newton iterations allowed per corrector.
    scale : "auto", float or array_like of shape (n,)
        Scales :math:`S` of the unknowns, > 0. "auto": one common scale
        :math:`\\|x_0\\|_\\infty` of the first point (1 if :math:`x_0 = 0`).
    direction : {None, +1, -1}
        Initial direction of p; None: towards ``p_end`` (the only consistent
        value, checked by :func:`continuation`).
    locate_folds : bool
        Locate the folds (sign changes of dp/ds) along the branch.
    corners : bool
        Step across corners that turn by more than 90 degrees (see
        :data:`CORNER_TRIGGER`); the corner is a special point of kind "corner".
    large_norm : float or None
        Above this :math:`\\|x\\|_\\infty` the step cap grows with the square of the
        ratio, ``ds_max (|x| / large_norm)^2``, so that a branch climbing towards
        ``max_norm`` (nearly linear there: the corrector takes one or two iterations)
        gets there in a few tens of steps instead of hundreds (the relative growth of
        ``|x|`` per step then rises with ``|x|``).  None: a fixed cap.
    max_norm : float or None
        Stop ("unbounded") at the first point with :math:`\\|x\\|_\\infty` above this
        (a branch growing without bound towards an asymptote in p).
    fold_tol : float
        Arclength tolerance of the fold location (the error in p is of second
        order in it, since p is extremal at a fold).
    """

    ds: float = 0.01
    ds_min: float = 1e-6
    ds_max: float = 0.2
    max_steps: int = 2000
    target_iter: int = 4
    grow: float = 2.0
    shrink: float = 0.5
    tol: float = 1e-10
    max_corrector_iter: int = 12
    scale: object = "auto"
    direction: int | None = None
    locate_folds: bool = True
    fold_tol: float = 1e-8
    corners: bool = True
    large_norm: float | None = None
    max_norm: float | None = None

    def __post_init__(self):
        for name in ("ds", "ds_min", "ds_max", "tol", "fold_tol"):
            _real(name, getattr(self, name), 0.0, strict=True)
        if not self.ds_min <= self.ds <= self.ds_max:
            raise ValueError(f"need ds_min <= ds <= ds_max, got ds_min={self.ds_min!r}, "
                             f"ds={self.ds!r}, ds_max={self.ds_max!r}")
        for name in ("max_steps", "target_iter", "max_corrector_iter"):
            _int_at_least(name, getattr(self, name), 1)
        _real("grow", self.grow, 1.0, strict=False)
        _real("shrink", self.shrink, 0.0, strict=True)
        if self.shrink >= 1:
            raise ValueError(f"shrink must be in (0, 1), got {self.shrink!r}")
        if self.direction not in (None, 1, -1) or isinstance(self.direction, bool):
            raise ValueError(f"direction must be None, +1 or -1, got {self.direction!r}")
        if not isinstance(self.locate_folds, bool):
            raise ValueError(f"locate_folds must be a bool, got {self.locate_folds!r}")
        if not isinstance(self.corners, bool):
            raise ValueError(f"corners must be a bool, got {self.corners!r}")
        for name in ("large_norm", "max_norm"):
            if getattr(self, name) is not None:
                _real(name, getattr(self, name), 0.0, strict=True)
        if not (isinstance(self.scale, str) and self.scale == "auto"):
            s = np.asarray(self.scale, dtype=float) if not isinstance(self.scale, str) else None
            if s is None or s.ndim > 1 or s.size == 0 or not np.all(np.isfinite(s)) or np.any(s <= 0):
                raise ValueError(f"scale must be 'auto' or positive finite numbers, got {self.scale!r}")
            object.__setattr__(self, "scale", tuple(np.atleast_1d(s).tolist()))
