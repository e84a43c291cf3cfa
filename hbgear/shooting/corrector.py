"""The corrector of a continuation step of periodic orbits: quasi-Newton on
:math:`G(X) = X - \\Phi_{PT}(X)` from the inverse Jacobian of a nearby orbit, then the
linearisation at the corrected orbit (the corrector of the CPNF method; docs: Theory,
shooting).

:func:`correct` is what :meth:`hbgear.shooting.periodmap.PeriodMap.correct` runs: the
natural CPNF (:mod:`hbgear.shooting.cpnf`) and the cells of the state maps
(:mod:`hbgear.maps.cells`) take one such step per point.  Two implementations take the
same steps: :func:`quasi_newton` in numpy on the period map's integrations (the
reference, and the path for the scipy backend, tooth friction and the grid
propagators), and one compiled call of :func:`hbgear.shooting._corrector.correct`
(numba), which leaves out the Python between the integrations.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._backend import jit_functions
from ..timedomain import IntegrationError, backend, integration_error
from ..timedomain.integrate import MAX_STEPS_PER_PERIOD
from .values import OMEGA, MapValue

COMPILED_FUNCTIONS = ("_max_abs", "_state_map", "invert", "hermite_predict", "quasi_newton",
                      "tangent_run", "correct")
_COMPILED = []


def compiled_kernel():
    """The compiled continuation step (:mod:`hbgear.shooting._corrector`), jitted on first
    use after the integrator's kernel whose functions it calls."""
    if not _COMPILED:
        backend.kernel()
        from . import _corrector
        jit_functions(_corrector, COMPILED_FUNCTIONS, sources=backend.kernel_sources())
        _COMPILED.append(_corrector)
    return _COMPILED[0]

MAX_QN_ITER = 8  # quasi-Newton corrector iterations before the caller falls back to Newton
QN_STALL = 0.5   # an iteration that shrinks |G| by less than this has stalled
CERTIFY_STEP = 1e-7  # a correction below this (1 + |x|): the linear model at the new point decides


@dataclass
class Correction:
    """A corrected orbit (:func:`correct`).

    Attributes
    ----------
    x : ndarray, shape (2n,)
        The orbit's initial state, :math:`|G(x)| \\le tol\\,(1 + |x|)`.
    nit : int
        Corrector iterations (state-only integrations).
    value : MapValue
        The map at ``x`` with its monodromy (and ``dphi_dp`` for ``order = 2``), from the
        tangent run (``value.x1`` and the extremes to the tangent tolerance).
    H : ndarray, shape (2n, 2n) or None
        :math:`(I - M)^{-1}`; None where ``I - M`` is singular.
    certified : bool
        The last correction was accepted by the linear model at ``x`` (see
        :func:`quasi_newton`), not by an integration there.
    """

    x: np.ndarray
    nit: int
    value: MapValue
    H: np.ndarray | None
    certified: bool = False


def _norm(v):
    return float(np.max(np.abs(v)))


def inverse_jacobian(M):
    """:math:`(I - M)^{-1}`, or None where it is singular or not finite."""
    try:
        H = np.linalg.inv(np.eye(M.shape[0]) - M)
    except np.linalg.LinAlgError:
        return None
    return H if np.all(np.isfinite(H)) else None


def quasi_newton(pm, x, H, tol, order=2):
    """The corrector of :func:`correct`, in numpy (the reference of the compiled
    :func:`hbgear.shooting._corrector.correct`, which takes the same steps).

    Quasi-Newton ``x <- x - H G(x)`` from the inverse Jacobian ``H`` of a nearby orbit,
    with good-Broyden rank-one updates of ``H`` (Kelley 1995, 7.3) and state-only
    integrations.  The iterations must contract by at least ``QN_STALL`` each (else they
    are abandoned).  A correction ``d`` below ``tol (1 + |x|)`` is accepted without
    another integration.  Once ``d`` is below ``CERTIFY_STEP (1 + |x|)``, the tangent run
    the caller needs anyway is made at the corrected point ``x - d``: its monodromy gives
    the residual there by the linear model, :math:`G(x - d) = G - (I - M) d + O(|d|^2)`
    (the remainder, about 1e-14 at that size on the gear, is far below ``tol`` and below
    the integration's own noise in ``G``), and the point is accepted when that is below
    ``tol (1 + |x|)``.  It is, after one iteration from a good predictor and ``H``: the
    integration it saves is a third of a continuation step.  Otherwise ``H`` restarts
    from :math:`(I - M)^{-1}`.

    Returns a :class:`Correction` or None when the iterations stall.
    """
    g_old = np.inf
    H = H.copy()
    G_old = d = v = None
    tried = False
    for it in range(1, MAX_QN_ITER + 1):
        if not np.all(np.isfinite(x)):
            return None
        try:
            G = x - pm(x, 0).x1
        except IntegrationError:
            return None
        g = _norm(G)
        if not math.isfinite(g) or g > QN_STALL * g_old:
            return None
        if g <= tol * (1.0 + _norm(x)):
            break
        if G_old is not None:   # H y = s with s = -d, y = G - G_old
            y = G - G_old
            Hy = H @ y
            den = -d @ Hy
            if abs(den) > 1e-14 * np.linalg.norm(d) * np.linalg.norm(Hy):
                H += np.outer(-d - Hy, -d @ H) / den
        d = H @ G
        x = x - d
        scale = 1.0 + _norm(x)
        if _norm(d) <= tol * scale:
            break
        if not tried and _norm(d) <= CERTIFY_STEP * scale:
            tried = True
            v = pm(x, order, state=False)
            if _norm(G - d + v.monodromy @ d) <= tol * scale:
                return Correction(x, it, v, inverse_jacobian(v.monodromy), True)
            Hn = inverse_jacobian(v.monodromy)
            H = H if Hn is None else Hn
            v = None
        g_old, G_old = g, G
    else:
        return None
    v = pm(x, order, state=False)
    return Correction(x, it, v, inverse_jacobian(v.monodromy))


def correct(pm, x, H, tol, order=2):
    """Correct the predicted orbit ``x`` of the period map ``pm`` and linearise the map at
    the result.

    :func:`quasi_newton` from ``x`` with the inverse Jacobian ``H`` of a nearby orbit,
    and one tangent run at the corrected orbit: its monodromy, with ``order = 2`` its
    ``dPhi/dp``, and the new inverse Jacobian.  On the compiled backend (models
    without tooth friction, switching kernel) all of it is one call of
    :func:`hbgear.shooting._corrector.correct`, which takes the same steps.

    Returns
    -------
    Correction or None
        None when the corrector stalls (the caller falls back to Newton).

    Raises
    ------
    hbgear.timedomain.IntegrationError
        When the tangent run fails.
    """
    if order not in (1, 2):
        raise ValueError(f"order must be 1 or 2, got {order!r}")
    if order == 2 and pm.param is None:
        raise ValueError("this period map was built without a parameter sensitivity")
    x = np.array(x, dtype=float)
    H = np.array(H, dtype=float)
    if x.shape != (pm.n2,) or H.shape != (pm.n2, pm.n2):
        raise ValueError(f"x and H must have shapes ({pm.n2},) and ({pm.n2}, {pm.n2}), "
                         f"got {x.shape} and {H.shape}")
    flow = pm.flow(pm.n2 + 1 if order == 2 else pm.n2)
    state = pm.flow(0)
    if not _compiled(state, flow):
        return quasi_newton(pm, x, H, tol, order)
    return _correct_compiled(pm, x, H, tol, order, state, flow)


def _compiled(state, flow):
    """Whether the compiled corrector applies: the numba backend on the switching kernel
    (not the grid propagators), no tooth friction."""
    return (state.backend == "numba" and flow.backend == "numba" and not state._grid_ok
            and not flow._grid_ok and not backend.has_friction(flow.I))


def _correct_compiled(pm, x, H, tol, order, state, flow):
    kern = compiled_kernel()
    n2 = pm.n2
    N, basis = pm._null_part()
    hbox = np.array([state.h, flow.h])
    hmax = np.array([state.options.max_step_fraction * state.period,
                     flow.options.max_step_fraction * flow.period])
    ext = np.array([np.inf, -np.inf])
    x1, dphi = np.empty(n2), np.zeros(n2)
    M, Hn = np.empty((n2, n2)), np.empty((n2, n2))
    status = np.zeros(3, dtype=np.int64)
    max_steps = int(MAX_STEPS_PER_PERIOD * pm.period)
    omega_term = pm.span / pm.omega if (order == 2 and pm.param == OMEGA) else 0.0
    nit = kern.correct(state.P, state.I, flow.P, flow.I, state.sw_w, state.sw_gap, x, H,
                       pm.span, state.options.rtol, state.options.atol, flow.options.rtol,
                       flow.options.atol, hbox, hmax, max_steps, state.counters,
                       flow.counters, float(tol), MAX_QN_ITER, QN_STALL, CERTIFY_STEP,
                       basis.shape[1], order == 2, basis, N, flow.obs, ext, x1, M, dphi,
                       omega_term, Hn, status)
    state.h, flow.h = float(hbox[0]), float(hbox[1])
    state._fresh = flow._fresh = False
    if nit == kern.STALLED:
        return None
    if nit == kern.TANGENT_FAILED:
        raise integration_error(int(status[0]), 0.0)
    pm.nfev += nit + 1
    v = MapValue(x1, M, dphi if order == 2 else None, float(ext[0]), float(ext[1]),
                 not pm.split)
    return Correction(x, int(nit), v, None if status[1] else Hn, bool(status[2]))


__all__ = ["CERTIFY_STEP", "Correction", "MAX_QN_ITER", "QN_STALL", "correct", "inverse_jacobian",
           "quasi_newton"]
