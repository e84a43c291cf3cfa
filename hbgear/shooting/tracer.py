"""Tracing a branch of periodic orbits: the natural CPNF steps (a Hermite predictor, a
quasi-Newton corrector on the period map, the monodromy and the sensitivity once per
point) or pseudo-arclength steps (:func:`hbgear.continuation.continuation` on the
shooting residual), then the point records, the special points and the branch
switching that the caller hands in (:func:`trace`).

:func:`hbgear.shooting.continue_orbit` and the state maps' cells both trace with it.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .. import continuation as _cont
from ..timedomain import IntegrationError
from .branch import Evaluator, assemble, point_data

from .corrector import MAX_QN_ITER, inverse_jacobian
from .periodmap import OMEGA, PeriodMap
from .stepping import PREDICTOR_POINTS, correct_step, extrapolate_inverse, predict

MAX_CORRECTOR_ITER = 10  # Newton iterations of the natural corrector
STEP_EXPONENT = 0.5      # step ratio = (target / iterations)^(1/2) (Seydel 2010, 4.6.1)
GROW, SHRINK = 2.0, 0.5  # step factor limits
END_TOL = 1e-9           # a step ending this close (relative) to p_end ends there: no sliver step
STATUS = {_cont.STOP_END_OF_RANGE: _cont.END_OF_RANGE, _cont.STOP_STEP_TOO_SMALL: _cont.STEP_TOO_SMALL,
          _cont.STOP_MAX_STEPS: _cont.MAX_STEPS}   # the stops of the natural method


def _norm(v):
    return float(np.max(np.abs(v)))


def _natural(ev, x0, p0, p_end, opts):
    """Natural-parameter CPNF: tangent predictor, quasi-Newton corrector, adaptive step.
    Returns ``(xs, ps, nits, stop_reason, message, values)``, ``values[i]`` the
    :class:`~hbgear.shooting.periodmap.MapValue` of point ``i`` with its monodromy
    (from the tangent run; None where the step fell back to Newton and the run was not
    needed)."""
    sh = opts.shooting
    sgn = 1.0 if p_end > p0 else -1.0
    xs, ps, nits = [np.asarray(x0, float)], [float(p0)], [0]
    tangents, inverses, values = [], [], [None]
    dp = opts.ds
    steps = 0

    def stop(reason, msg):
        return xs, ps, nits, reason, msg, values

    fam = ev.family
    own = []     # in Omega, one period map of our own moves along (no packing per step)

    def _moving_map(p_new):
        if fam.param != OMEGA:
            return fam.at(p_new)
        if not own:
            own.append(PeriodMap(fam.system, p_new, fam.period, fam.integrator, fam.param,
                                 template=fam.at(p0), jacobian=fam.jacobian))
        return own[0].retarget(p_new)

    while True:
        if steps >= opts.max_steps:
            return stop(_cont.STOP_MAX_STEPS, f"{steps} steps, last p={ps[-1]:.6g}")
        x, p = xs[-1], ps[-1]
        if len(tangents) < len(xs):
            v = ev.value(x, p, 2, state=False)    # the corrector converged on x already
            values[-1] = v
            H = inverse_jacobian(v.monodromy)
            if H is None:
                return stop(_cont.STOP_STEP_TOO_SMALL, f"I - M singular at p={p:.6g}")
            tangents.append(H @ v.dphi_dp)   # dX/dp = -G_X^{-1} G_p
            inverses.append(H)
        tangent, H = tangents[-1], inverses[-1]
        last = (p + sgn * dp - p_end) * sgn >= -END_TOL * (1.0 + abs(p_end))
        p_new = p_end if last else p + sgn * dp
        step = p_new - p
        # the Hermite polynomial through the last (up to) three points and their tangents
        x_pred = predict(ps[-PREDICTOR_POINTS:], xs[-PREDICTOR_POINTS:],
                         tangents[-PREDICTOR_POINTS:], p_new)
        if len(inverses) > 1 and len(inverses) == len(xs):
            H = extrapolate_inverse(inverses[-2], H, step / (p - ps[-2]))
        # quasi-Newton, then the monodromy and dPhi/dp at the corrected orbit; damped Newton
        # from the tangent's prediction where the quasi-Newton corrector stalls
        st = correct_step(_moving_map(p_new), x_pred, H, sh.tol, fallback_iter=MAX_CORRECTOR_ITER,
                          line_search=True, fallback_map=ev.family.at(p_new),
                          fallback_guess=x + tangent * step)
        nit = None
        out = st.correction if st is not None else None
        if st is not None and (out is not None
                               or _norm(st.x - x_pred) <= 10 * (1 + _norm(x_pred)) * dp):
            x_new, nit = st.x, st.nit if out is not None else MAX_QN_ITER + st.nit
        if nit is None:
            dp *= SHRINK
            if dp < opts.ds_min:
                return stop(_cont.STOP_STEP_TOO_SMALL,
                            f"corrector failed with dp < ds_min={opts.ds_min!r} at p={p:.6g} "
                            "(a fold? use method='arclength')")
            continue
        xs.append(x_new), ps.append(p_new), nits.append(nit)
        values.append(None)
        if out is not None and out.H is not None:
            values[-1] = out.value
            tangents.append(out.H @ out.value.dphi_dp)
            inverses.append(out.H)
        steps += 1
        if last:
            return stop(_cont.STOP_END_OF_RANGE, f"reached p_end={p_end!r} in {steps} steps")
        factor = min(max((opts.target_iter / max(nit, 1)) ** STEP_EXPONENT, SHRINK), GROW)
        dp = min(max(dp * factor, opts.ds_min), opts.ds_max)


def _arclength(ev, x0, p0, p_end, opts):
    """Pseudo-arclength continuation (:func:`hbgear.continuation.continuation`)."""
    sh = opts.shooting
    copts = dataclasses.replace(opts.continuation, tol=sh.tol,
                                max_corrector_iter=MAX_CORRECTOR_ITER,
                                scale=max(1.0, _norm(x0)), locate_folds="sn" in opts.detect,
                                fold_tol=min(opts.locate_tol, 1e-6))
    n = np.size(x0)

    def residual(x, p):
        # a predictor past a fold may leave the parameter's valid range (e.g. Omega <= 0):
        # a non-finite residual makes the corrector fail and the step shrink, instead of
        # an exception that would lose the branch
        try:
            return ev.residual(x, p)
        except ValueError:
            nan = np.full(n, np.nan)
            return nan, np.full((n, n), np.nan), nan

    return _cont.continuation(residual, x0, p0, p_end, options=copts)


def trace(family, x0, p0, p_end, opts, detect=None, switch=None):
    """Continue the solution ``x0`` at ``p0`` (already periodic) of ``family`` to ``p_end``."""
    ev = Evaluator(family)
    fold_points = []
    if opts.method == "natural":
        xs, ps, nits, reason, msg, values = _natural(ev, x0, p0, p_end, opts)
        xs, ps = np.array(xs), np.array(ps)
        status = STATUS[reason]
        nits = np.array(nits, dtype=int)
        scale = np.full(xs.shape[1], max(1.0, _norm(x0)))
    else:
        br = _arclength(ev, x0, p0, p_end, opts)
        xs, ps, nits, reason, msg, status = br.x, br.p, br.nit, br.stop_reason, br.message, br.status
        values = [None] * len(ps)
        fold_points = br.folds
        scale = br.scale
    data = []
    keep = len(ps)
    for i in range(len(ps)):
        try:
            data.append(point_data(ev, xs[i], ps[i], opts.shooting, values[i]))
        except IntegrationError:
            keep = i
            reason, status = _cont.STOP_STEP_TOO_SMALL, _cont.STEP_TOO_SMALL
            msg = f"integration failed at p={ps[i]:.6g}"
            break
    xs, ps, nits = xs[:keep], ps[:keep], nits[:keep]
    fold_points = [sp for sp in fold_points if sp.index < keep - 1]
    branch = assemble(family, xs, ps, nits, data, reason, msg, status, opts.method, scale)
    if detect is not None and len(ps) > 1:
        branch.special_points = detect(ev, branch, fold_points, opts)
    if switch is not None and opts.switch:
        branch.children = switch(ev, branch, p_end, opts)
    return branch
