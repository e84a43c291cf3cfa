"""Pseudo-arclength continuation of :math:`R(x, p) = 0`, :math:`x \\in \\mathbb{R}^n`.

Generic: the residual is any smooth map returning its Jacobians (Allgower & Georg 1990, "Numerical
Continuation Methods", chapters 2 and 6; Seydel 2010, "Practical Bifurcation
and Stability Analysis", section 4.6). The unknowns are scaled,
:math:`x = S x_s` with :math:`S = \\mathrm{diag}(\\text{scale})`, and a branch
point is :math:`y = (x_s, p) \\in \\mathbb{R}^{n+1}`.

From a point :math:`y_k` with unit tangent :math:`t_k` (the null vector of
:math:`[R_x S, R_p]`, of shape (n, n+1), oriented by :math:`t_k \\cdot t_{k-1} > 0`),
one step predicts :math:`\\hat y = y_k + \\Delta s\\, t_k` and corrects by
Newton's method on the bordered system, orthogonally to the tangent:

.. math::

    \\begin{bmatrix} R(S x_s, p) \\\\ t_k \\cdot (y - \\hat y) \\end{bmatrix} = 0,
    \\qquad J = \\begin{bmatrix} R_x S & R_p \\\\ t_k^T \\end{bmatrix}.

The next tangent solves :math:`J z = e_{n+1}`, :math:`t_{k+1} = z/\\|z\\|`. The
step adapts to the corrector's iteration count :math:`N_k` (Seydel 4.6.1):

.. math::

    \\Delta s_{k+1} = \\mathrm{clip}\\Big(\\Delta s_k\\,
    \\mathrm{clip}\\big(\\sqrt{N^*/\\max(N_k, 1)},\\ \\text{shrink},\\ \\text{grow}\\big),
    \\ \\Delta s_{\\min},\\ \\Delta s_{\\max}\\Big) \\cdot h(x, p),

with :math:`N^*` = ``target_iter`` and :math:`h` the optional ``step_hook``.
A failed corrector multiplies the step by ``shrink`` and retries, and so does a step
whose tangent turns by more than 53 degrees (angle control, :data:`MIN_TURN_COS`):
a larger turn in one step can leave the new tangent oriented back along the branch,
which then retraces itself.

A fold is a sign change of :math:`dp/ds = t_{n+1}` between consecutive points.
It is located by the Illinois method on :math:`\\sigma \\mapsto t_{n+1}(\\sigma)`,
where the point at :math:`\\sigma \\in (0, t_k \\cdot (y_{k+1} - y_k))` is
corrected from :math:`y_k + \\sigma t_k` as in a step.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from scipy.linalg.lapack import dgesv, dgetrf, dgetrs

from .solve import (ARMIJO_C, BACKTRACK_FACTOR, MAX_BACKTRACK, PIVOT_RTOL, SolverOptions,
                    _int_at_least, _real, _rms, solve)
from .solve import _finite as _all_finite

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
from .errors import (INITIAL_FAILED, LEFT_RANGE, MAX_STEPS, STEP_TOO_SMALL,  # noqa: E402
                     UNBOUNDED)
from .errors import SUCCESS as END_OF_RANGE  # noqa: E402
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


@dataclass(frozen=True)
class SpecialPoint:
    """A special point of a branch.

    Attributes
    ----------
    kind : str
        "fold" and "corner" here; other modules add "pd", "ns", "bp", "grazing".
    p : float
        Parameter at the point.
    index : int
        The point lies on the arc between ``branch[index]`` and ``branch[index + 1]``.
    x : ndarray, shape (n,)
        State at the point.
    bracket : tuple of float
        Parameters of the two neighbouring branch points. A fold is an
        extremum of p, so it brackets the fold in arclength, not in p.
    data : dict
        Extra data: for a fold the ``tangent``, ``dp_ds``, ``located``, and ``corner``
        (True where dp/ds jumps across zero instead of passing through it).
    """

    kind: str
    p: float
    index: int
    x: np.ndarray
    bracket: tuple
    data: dict = field(default_factory=dict)


@dataclass
class Branch:
    """A continued branch, unstable parts included.

    Attributes
    ----------
    x : ndarray, shape (m, n)
    p : ndarray, shape (m,)
    tangent : ndarray, shape (m, n+1)
        Unit tangents in scaled coordinates ``(x / scale, p)``, along the branch.
    nit : ndarray of int, shape (m,)
        Corrector iterations of each point (first point: Newton from x0).
    ds : ndarray, shape (m,)
        Step that led to each point (0 for the first).
    special_points : list of SpecialPoint
    success, status, message
        ``status`` is ``END_OF_RANGE`` or ``LEFT_RANGE`` (success),
        ``STEP_TOO_SMALL``, ``MAX_STEPS`` or ``INITIAL_FAILED``.
    stop_reason : str
        One of ``STOP_REASONS``.
    data : list of dict
        What ``point_hook`` returned at each point ({} without a hook).
    scale : ndarray, shape (n,)
    """

    x: np.ndarray
    p: np.ndarray
    tangent: np.ndarray
    nit: np.ndarray
    ds: np.ndarray
    special_points: list
    success: bool
    status: int
    message: str
    stop_reason: str
    data: list
    scale: np.ndarray

    @property
    def folds(self):
        """The special points of kind "fold"."""
        return [sp for sp in self.special_points if sp.kind == "fold"]


def _checked(residual, n):
    """Wrap ``residual`` with shape checks: ``(R (n,), R_x (n, n), R_p (n,))``."""
    shapes = ((n,), (n, n), (n,))

    def res(x, p):
        out = residual(x, p)
        if not (isinstance(out, tuple) and len(out) == 3):
            raise ValueError(f"residual(x, p) must return (R, dR/dx, dR/dp), got {type(out).__name__}")
        R, Rx, Rp = out
        if (type(R) is np.ndarray and type(Rx) is np.ndarray and type(Rp) is np.ndarray
                and R.dtype == Rx.dtype == Rp.dtype == np.float64
                and (R.shape, Rx.shape, Rp.shape) == shapes):
            return out                          # the common case, checked in one go
        arrays = [a if isinstance(a, np.ndarray) and a.dtype == np.float64 else np.asarray(a, dtype=float)
                  for a in out]
        for a, name, shape in zip(arrays, ("R", "dR/dx", "dR/dp"), shapes):
            if a.shape != shape:
                raise ValueError(f"residual(x, p) returned {name} of shape {a.shape}, expected {shape}")
        return tuple(arrays)
    return res


def fixed_parameter_solve(residual, x0, p, options=None):
    """Solve :math:`R(x, p) = 0` at fixed p by Newton's method with the given Jacobian.

    Parameters
    ----------
    residual : callable
        ``residual(x, p) -> (R, dR/dx, dR/dp)``, shapes (n,), (n, n), (n,).
    x0 : array_like, shape (n,)
    p : float
    options : SolverOptions, optional
        Default ``SolverOptions(method="newton")``.

    Returns
    -------
    SolveResult
    """
    opts = SolverOptions(method="newton") if options is None else options
    _finite("p", p)
    res = _checked(residual, np.size(x0))
    return solve(lambda x: res(x, p)[:2], x0, jac=True, options=opts)


def _null_vector(A, t_ref):
    """Unit null vector of A (n, n+1), oriented with t_ref (bordered solve, SVD fallback)."""
    n = A.shape[0]
    B = np.empty((n + 1, n + 1))
    B[:-1], B[-1] = A, t_ref
    e = np.zeros(n + 1)
    e[-1] = 1.0
    with np.errstate(all="ignore"):
        z, info = dgesv(B, e, overwrite_a=True, overwrite_b=True)[2:]  # LAPACK, no wrapper cost
    if info != 0 or not math.isfinite(float(z @ z)):
        z = np.linalg.svd(A)[2][-1]
    z = z / math.sqrt(float(z @ z))
    return -z if z @ t_ref < 0 else z


class _Arc:
    """Residual in scaled coordinates and the corrector of one step."""

    def __init__(self, res, scale, opts):
        self.res, self.scale = res, scale
        self.corrector = SolverOptions(method="newton", tol=opts.tol, max_iter=opts.max_corrector_iter)

    def x(self, y):
        return self.scale * y[:-1]

    def G(self, y, out=None):
        """Residual and ``[R_x S, R_p]``, written into the first n rows of ``out``
        (shape (n+1, n+1)) when given."""
        R, Rx, Rp = self.res(self.x(y), y[-1])
        Gy = np.empty((R.size + 1, R.size + 1)) if out is None else out
        np.multiply(Rx, self.scale, out=Gy[:-1, :-1])
        Gy[:-1, -1] = Rp
        return R, (Gy[:-1] if out is None else Gy)

    def correct(self, y_pred, t, max_move=None):
        """Corrected point and tangent ``(y, t_new, nit)``, or None on failure."""
        out = self._newton(y_pred, t)
        if out is None or (max_move is not None and np.linalg.norm(out[0] - y_pred) > max_move):
            return None
        y, J, nit = out
        return y, _null_vector(J[:-1], t), nit

    def _newton(self, y_pred, t):
        """Newton's method with backtracking on the bordered system ``[R; t . (y - y_pred)]``:
        :func:`hbgear.solve.solve` with ``method="newton"`` (the same steps, tests and
        line search), inlined for the continuation's inner loop.  ``(y, J, nit)`` with
        the bordered Jacobian ``J`` at ``y``, or None where ``solve`` would fail."""
        opts = self.corrector
        n1 = y_pred.size

        def bordered(y):
            J = np.empty((n1, n1))
            R, _ = self.G(y, out=J)
            J[-1] = t
            F = np.empty(n1)
            F[:-1] = R
            F[-1] = t @ (y - y_pred)
            return F, J

        y = np.array(y_pred, dtype=float)
        F, J = bordered(y)
        norm = _rms(F)
        if not math.isfinite(norm):
            return None
        if norm <= opts.tol:
            return y, J, 0
        for nit in range(1, opts.max_iter + 1):
            if not _all_finite(J):
                return None
            lu, piv, info = dgetrf(J)
            u = np.abs(np.diagonal(lu))
            umax = u.max()
            if info != 0 or not (umax > 0 and u.min() > PIVOT_RTOL * umax):
                return None
            d = -dgetrs(lu, piv, F)[0]
            # |d|_inf <= xtol (1 + |y|_inf) cannot hold while |d|_2 / sqrt(n) > xtol (1 + |y|_2)
            # (two dot products screen the exact test of the costlier max-abs reductions)
            if (math.sqrt(float(d @ d) / n1) <= opts.xtol * (1.0 + math.sqrt(float(y @ y)))
                    and np.abs(d).max() <= opts.xtol * (1.0 + np.abs(y).max())):
                Ft, Jt = bordered(y + d)
                if math.isfinite(_rms(Ft)):
                    return y + d, Jt, nit
            alpha = 1.0
            for _ in range(MAX_BACKTRACK + 1):
                yt = y + alpha * d
                Ft, Jt = bordered(yt)
                nt = _rms(Ft)
                if math.isfinite(nt) and nt <= (1.0 - ARMIJO_C * alpha) * norm:
                    break
                alpha *= BACKTRACK_FACTOR
            else:
                return None
            y, F, J, norm = yt, Ft, Jt, nt
            if norm <= opts.tol:
                return y, J, nit
        return None

    def tangent(self, y, t_ref):
        return _null_vector(self.G(y)[1], t_ref)


def _locate_fold(arc, i, ya, ta, yb, tb, tol):
    """Fold between points i (ya, ta) and i + 1 (yb, tb): root of dp/ds along the arc.

    The Illinois variant of regula falsi (Dahlquist & Bjorck 1974, section 6.2.2) on
    :math:`\\sigma \\mapsto t_{n+1}(\\sigma)`, bracketed by the two points' known values
    (the point at :math:`\\sigma_b = t_a \\cdot (y_b - y_a)` corrected from
    :math:`y_a + \\sigma_b t_a` is :math:`y_b` itself), so every iteration costs one
    corrector.  Converged when :math:`|t_{n+1}| \\le` ``tol``; p is extremal there, so its
    error is of second order in that of :math:`\\sigma`.

    Where the AFT samples a dead zone, the branch is only piecewise smooth and a fold can
    be a corner: :math:`t_{n+1}` jumps across zero (on the gear from +7.6e-3 to -6.6e-3).
    When the bracket has shrunk tenfold while the smaller :math:`|t_{n+1}|` at its ends has
    not halved (:data:`FOLD_JUMP_RATIO`), the fold is taken as a corner and bisected until the bound
    :math:`(\\sigma_b - \\sigma_a) \\max|t_{n+1}|` on the error in p is below
    :data:`FOLD_CORNER_P_TOL` :math:`\\max(1, |p|)`; the point with the extreme p is
    reported (``corner``).
    """
    a, fa = 0.0, float(ta[-1])
    b, fb = float(ta @ (yb - ya)), float(tb[-1])
    length, f_end = b - a, min(abs(fa), abs(fb))
    true_a, true_b = abs(fa), abs(fb)           # |dp/ds| at the ends (fa is halved by Illinois)
    sgn = 1.0 if fa > 0 else -1.0               # p is a maximum (+) or a minimum (-) at the fold
    best = (abs(fb), yb, tb) if abs(fb) < abs(fa) else (abs(fa), ya, ta)
    extreme = (sgn * yb[-1], yb, tb) if sgn * yb[-1] > sgn * ya[-1] else (sgn * ya[-1], ya, ta)
    corner = located = False
    for _ in range(FOLD_MAX_ITER):
        if corner and abs(b - a) * max(true_a, true_b) <= FOLD_CORNER_P_TOL * max(1.0, abs(ya[-1])):
            located = True
            break
        c = 0.5 * (a + b) if corner or fb == fa else b - fb * (b - a) / (fb - fa)
        out = arc.correct(ya + c * ta, ta)
        if out is None:
            break
        fc = float(out[1][-1])
        if abs(fc) < best[0]:
            best = (abs(fc), out[0], out[1])
        if sgn * out[0][-1] > extreme[0]:
            extreme = (sgn * out[0][-1], out[0], out[1])
        if abs(fc) <= tol:
            located = True
            break
        if corner:              # bisection: keep the sign change
            if fc * fb < 0:
                a, fa, true_a = c, fc, abs(fc)
            else:
                b, fb, true_b = c, fc, abs(fc)
            continue
        if fc * fb < 0:
            a, fa, true_a = b, fb, true_b
        else:
            fa *= 0.5           # Illinois: halve the retained end's value
        b, fb, true_b = c, fc, abs(fc)
        # a jump: the bracket shrank tenfold and |dp/ds| did not fall at either end
        if abs(b - a) <= FOLD_JUMP_SHRINK * length:
            # a jump: the bracket shrank tenfold and |dp/ds| at its ends did not fall by half
            corner = min(true_a, true_b) > FOLD_JUMP_RATIO * f_end
            length, f_end = abs(b - a), min(true_a, true_b)
    _, y, t = extreme if corner else best
    return SpecialPoint(kind="fold", p=float(y[-1]), index=i, x=arc.x(y),
                        bracket=(float(ya[-1]), float(yb[-1])),
                        data={"tangent": t, "dp_ds": float(t[-1]), "located": located,
                              "corner": corner})


def _polyline_distance(V, z):
    """Distance of the point ``z`` to the polyline through the rows of ``V``."""
    if V.shape[0] == 1:
        return float(np.linalg.norm(z - V[0]))
    a, d = V[:-1], np.diff(V, axis=0)
    t = np.clip(np.einsum("ij,ij->i", z - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300),
                0.0, 1.0)
    return float(np.min(np.linalg.norm(z - a - t[:, None] * d, axis=1)))


def _corner_step(arc, y, t, ds_fail, ds_try, previous=None):
    """A step across a corner of the branch at ``y`` (see :data:`CORNER_TRIGGER`).

    The prediction ``y + ds_fail t`` of the failed step lies past the corner, so the null
    vector of the Jacobian there is the tangent of the outgoing leg.  It is tried in both
    orientations (first the one against ``t``: a turn of more than 90 degrees, the case
    the ordinary corrector cannot pass), with steps from ``ds_try`` down to ``ds_fail``.
    The new point must leave by ``CORNER_MIN_SINE`` of its distance both the incoming
    tangent line and the incoming leg as traced (``previous``: the last points, ``y``
    last): on a bend the tangent line test alone lets a step that retraces the branch
    backwards pass for a corner.

    Returns
    -------
    ((y_new, t_new, nit), ds, cos_turn) or None
        ``cos_turn`` is the cosine between ``t`` and the direction of the step taken.
    """
    try:
        t_out = arc.tangent(y + ds_fail * t, -t)
    except (ValueError, np.linalg.LinAlgError):
        return None
    if not np.all(np.isfinite(t_out)) or abs(float(t_out @ t)) > CORNER_MAX_COS:
        return None
    for c in (t_out, -t_out):
        ds_c = max(ds_try, ds_fail)
        while ds_c >= ds_fail:
            out = arc.correct(y + ds_c * c, c, max_move=MAX_CORRECTION * ds_c)
            if out is not None:
                d = out[0] - y
                length = float(np.linalg.norm(d))
                if (length > 0 and np.linalg.norm(d - (d @ t) * t) >= CORNER_MIN_SINE * length
                        and (previous is None
                             or _polyline_distance(previous, out[0]) >= CORNER_MIN_SINE * length)):
                    return out, ds_c, float(c @ t)
            ds_c *= 0.25
    return None


def point_between(residual, branch, i, fraction, options=None):
    """A branch point between points ``i`` and ``i + 1`` of ``branch``: the corrector of a
    step of ``fraction`` of the chord's projection on the tangent at ``i``.

    Used to refine a branch where something changes between two points (a stability
    change located by bisection, :func:`hbgear.frc.frequency_response`).

    Parameters
    ----------
    residual : callable
        The residual the branch was continued with.
    branch : Branch
    i : int
        ``0 <= i < len(branch.p) - 1``.
    fraction : float
        In (0, 1).
    options : ContinuationOptions, optional
        Corrector tolerance and iterations.

    Returns
    -------
    (x, p, tangent) or None
        None when the corrector fails (e.g. across a corner).
    """
    opts = ContinuationOptions() if options is None else options
    m = branch.p.size
    if not (isinstance(i, (int, np.integer)) and 0 <= i < m - 1):
        raise ValueError(f"i must be an index in [0, {m - 2}], got {i!r}")
    if not 0 < fraction < 1:
        raise ValueError(f"fraction must be in (0, 1), got {fraction!r}")
    n = branch.x.shape[1]
    arc = _Arc(_checked(residual, n), branch.scale, opts)
    ya = np.append(branch.x[i] / branch.scale, branch.p[i])
    yb = np.append(branch.x[i + 1] / branch.scale, branch.p[i + 1])
    ta = branch.tangent[i]
    sigma = fraction * float(ta @ (yb - ya))
    if sigma <= 0:
        return None
    out = arc.correct(ya + sigma * ta, ta, max_move=MAX_CORRECTION * sigma)
    if out is None:
        return None
    y, t, _ = out
    return arc.x(y), float(y[-1]), t


def _corner_point(ya, ta, yb, tb):
    """The corner between the legs through ``ya`` (tangent ``ta``) and ``yb`` (``tb``): the
    midpoint of the shortest segment between the two lines (exact for straight legs)."""
    A = np.column_stack([ta, -tb])
    s = np.linalg.lstsq(A, yb - ya, rcond=None)[0]
    yc = 0.5 * (ya + s[0] * ta + yb + s[1] * tb)
    # a corner lies between the two points; otherwise keep the last point before it
    return yc if np.linalg.norm(yc - ya) <= np.linalg.norm(yb - ya) else ya


def _scales(scale, x):
    """Scales (n,) from the option ("auto": common scale |x|_inf, or 1 if x = 0)."""
    n = x.size
    if scale == "auto":
        amax = float(np.max(np.abs(x)))
        return np.full(n, amax if amax > 0 else 1.0)
    if len(scale) not in (1, n):
        raise ValueError(f"scale must have 1 or {n} entries like x0, got {len(scale)}")
    return np.broadcast_to(np.asarray(scale), (n,)).copy()


def _call_hooks(step_hook, point_hook, x, p):
    """Validated ``(step factor in (0, 1], point data dict)`` of the hooks at (x, p)."""
    f = 1.0 if step_hook is None else step_hook(x, p)
    if isinstance(f, bool) or not isinstance(f, numbers.Real) or not 0 < f <= 1:
        raise ValueError(f"step_hook must return a factor in (0, 1], got {f!r}")
    d = {} if point_hook is None else point_hook(x, p)
    if not isinstance(d, Mapping):
        raise ValueError(f"point_hook must return a dict, got {type(d).__name__}")
    return float(f), dict(d)


def continuation(residual, x0, p0, p_end, *, options=None, step_hook=None, point_hook=None):
    """Continue the solutions of :math:`R(x, p) = 0` from ``p0`` towards ``p_end``.

    Parameters
    ----------
    residual : callable
        ``residual(x, p) -> (R, dR/dx, dR/dp)`` with shapes (n,), (n, n), (n,).
    x0 : array_like, shape (n,)
        Guess of the solution at ``p0``, refined by :func:`fixed_parameter_solve`.
    p0, p_end : float
        Start and end of the parameter range, ``p0 != p_end``.
    options : ContinuationOptions, optional
    step_hook : callable, optional
        ``step_hook(x, p) -> factor in (0, 1]``, called at every point,
        multiplies the step that leaves it (e.g. to shrink it near grazing);
        the result is kept >= ``ds_min``.
    point_hook : callable, optional
        ``point_hook(x, p) -> dict`` attached to each point (e.g. stability).

    Returns
    -------
    Branch
        Stops at "end of range" when a step passes ``p_end``: that point is
        replaced by a Newton solve at fixed ``p = p_end`` from the linear
        interpolation of the last two points, so the last point is exactly at
        ``p_end``. "left the range" when the branch returns beyond ``p0``
        (the last point is the first one outside the range). "step too
        small" when a step below ``ds_min`` fails, "max steps" after
        ``max_steps`` steps.

    Raises
    ------
    ValueError
        On invalid arguments or residual shapes.
    """
    opts = ContinuationOptions() if options is None else options
    if not isinstance(opts, ContinuationOptions):
        raise ValueError(f"options must be a ContinuationOptions, got {options!r}")
    _finite("p0", p0)
    _finite("p_end", p_end)
    if p0 == p_end:
        raise ValueError(f"p_end must differ from p0, got p0 = p_end = {p0!r}")
    sgn = 1.0 if p_end > p0 else -1.0
    if opts.direction is not None and opts.direction != sgn:
        raise ValueError(f"direction {opts.direction!r} points away from p_end={p_end!r} (p0={p0!r})")
    x0 = np.asarray(x0, dtype=float)
    if x0.ndim != 1 or x0.size == 0 or not np.all(np.isfinite(x0)):
        raise ValueError(f"x0 must be a finite non-empty 1-D array, got {x0!r}")
    n = x0.size
    res = _checked(residual, n)
    first = fixed_parameter_solve(res, x0, p0, SolverOptions(
        method="newton", tol=opts.tol, max_iter=max(INITIAL_MAX_ITER, opts.max_corrector_iter)))
    scale = _scales(opts.scale, first.x)
    arc = _Arc(res, scale, opts)
    ys, ts, nits, dss, data, special = [], [], [], [], [], []

    def finish(reason, detail):
        m = len(ys)
        Y = np.array(ys).reshape(m, n + 1)
        return Branch(x=Y[:, :-1] * scale, p=Y[:, -1].copy(), tangent=np.array(ts).reshape(m, n + 1),
                      nit=np.array(nits, dtype=int), ds=np.array(dss), special_points=special,
                      success=_STATUS[reason] >= 0, status=_STATUS[reason],
                      message=f"{reason}: {detail}", stop_reason=reason, data=data, scale=scale)

    def accept(y, t, nit, ds, corner=None):
        """Append a point (locating a fold before it); return the step_hook factor.
        ``corner``: the cosine of the turn when the step crossed a corner at ``ys[-1]``."""
        if corner is not None:
            i = len(ys) - 1
            yc = _corner_point(ys[-1], ts[-1], y, t)
            bracket = (float(ys[-1][-1]), float(y[-1]))
            special.append(SpecialPoint(kind="corner", p=float(yc[-1]), index=i, x=arc.x(yc),
                                        bracket=bracket, data={"cos_turn": corner}))
            if opts.locate_folds and ts[-1][-1] * t[-1] < 0:   # the corner is the fold
                special.append(SpecialPoint(kind="fold", p=float(yc[-1]), index=i, x=arc.x(yc),
                                            bracket=bracket,
                                            data={"tangent": ts[-1], "dp_ds": float(ts[-1][-1]),
                                                  "located": True, "corner": True}))
        elif ys and opts.locate_folds and ts[-1][-1] * t[-1] < 0:
            special.append(_locate_fold(arc, len(ys) - 1, ys[-1], ts[-1], y, t, opts.fold_tol))
        ys.append(y), ts.append(t), nits.append(nit), dss.append(ds)
        factor, d = _call_hooks(step_hook, point_hook, arc.x(y), float(y[-1]))
        data.append(d)
        return factor

    if not first.success:
        return finish(STOP_INITIAL_FAILED, f"at p0={p0!r}: {first.message}")
    y0 = np.append(first.x / scale, p0)
    hook = accept(y0, arc.tangent(y0, np.r_[np.zeros(n), sgn]), first.nit, 0.0)
    ds, steps = max(opts.ds * hook, opts.ds_min), 0
    corner_tried = False
    while True:
        if steps >= opts.max_steps:
            return finish(STOP_MAX_STEPS, f"{steps} steps, last p={ys[-1][-1]:.6g}")
        y, t = ys[-1], ts[-1]
        out = arc.correct(y + ds * t, t, max_move=MAX_CORRECTION * ds)
        corner = None
        if out is None and opts.corners and not corner_tried and ds <= CORNER_TRIGGER * opts.ds_max:
            corner_tried = True             # once per point: the step below keeps shrinking
            found = _corner_step(arc, y, t, ds, dss[-1] if dss[-1] > 0 else opts.ds,
                                 np.array(ys[-CORNER_LEG_POINTS:]))
            if found is not None:
                out, ds, corner = found
        if out is not None and (out[0][-1] - p_end) * sgn >= 0:  # passed p_end
            ya, yb = y, out[0]
            w = (p_end - ya[-1]) / (yb[-1] - ya[-1])
            guess = arc.x(ya + w * (yb - ya))
            end = fixed_parameter_solve(res, guess, p_end, arc.corrector)
            if end.success:
                y_end = np.append(end.x / scale, p_end)
                accept(y_end, arc.tangent(y_end, out[1]), end.nit, float(np.linalg.norm(y_end - y)),
                       corner)
                return finish(STOP_END_OF_RANGE, f"reached p_end={p_end!r} in {steps + 1} steps")
            out = None
        if (out is not None and corner is None and ds > CORNER_TRIGGER * opts.ds_max
                and float(out[1] @ t) < MIN_TURN_COS):
            out = None          # the tangent turned too far in one step: shrink (angle control)
        if out is None:
            ds *= opts.shrink
            if ds < opts.ds_min:
                return finish(STOP_STEP_TOO_SMALL, f"corrector failed with ds < ds_min={opts.ds_min!r} "
                                                   f"at p={y[-1]:.6g}")
            continue
        y_new, t_new, nit = out
        hook = accept(y_new, t_new, nit, ds, corner)
        corner_tried = False
        steps += 1
        if (y_new[-1] - p0) * sgn < 0:
            return finish(STOP_LEFT_RANGE, f"the branch returned beyond p0={p0!r} to p={y_new[-1]:.6g}")
        if opts.max_norm is not None and np.max(np.abs(arc.x(y_new))) > opts.max_norm:
            return finish(STOP_UNBOUNDED, f"|x| = {np.max(np.abs(arc.x(y_new))):.4g} > max_norm="
                                          f"{opts.max_norm!r} at p={y_new[-1]:.6g}")
        factor = min(max((opts.target_iter / max(nit, 1)) ** STEP_EXPONENT, opts.shrink), opts.grow)
        cap = opts.ds_max
        if opts.large_norm is not None:
            cap *= max(1.0, float(np.max(np.abs(arc.x(y_new)))) / opts.large_norm) ** 2
        ds = max(min(max(ds * factor, opts.ds_min), cap) * hook, opts.ds_min)
