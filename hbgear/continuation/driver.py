"""The continuation loop: :func:`continuation` steps along the branch with adaptive
step length and angle control, locates the folds between points and assembles the
:class:`~hbgear.continuation.Branch`."""
from __future__ import annotations

import numbers
from collections.abc import Mapping

import numpy as np

from ..solve import SolverOptions
from .corrector import _Arc, _checked, fixed_parameter_solve
from .folds import _corner_point, _corner_step, _locate_fold
from .options import (CORNER_LEG_POINTS, CORNER_TRIGGER, ContinuationOptions, INITIAL_MAX_ITER,
                      MAX_CORRECTION, MIN_TURN_COS, STEP_EXPONENT, STOP_END_OF_RANGE,
                      STOP_INITIAL_FAILED, STOP_LEFT_RANGE, STOP_MAX_STEPS, STOP_STEP_TOO_SMALL,
                      STOP_UNBOUNDED, _STATUS, _finite)
from .records import Branch, SpecialPoint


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
