"""One continuation step of a periodic orbit, shared by :func:`hbgear.continue_orbit`'s
natural steps and the state maps' cells: the predictor from the last points and their
tangents (:func:`predict`), the extrapolated inverse Jacobian
(:func:`extrapolate_inverse`), and the correction (:func:`correct_step`): the quasi-Newton
corrector with its tangent run (:meth:`~hbgear.shooting.periodmap.PeriodMap.correct`),
and Newton on the period map where it stalls.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dgesv

from .._backend import get_backend
from ..timedomain import IntegrationError
from .corrector import Correction, compiled_kernel
from .orbit import newton

PREDICTOR_POINTS = 3     # points (with their tangents) of the predictor: quintic Hermite
H_EXTRAPOLATION_MAX = 0.25  # the inverse Jacobian is extrapolated while a step changes it less


def hermite_extrapolation(ps, xs, ts, p):
    """The Hermite polynomial through the states ``xs`` and tangents ``ts = dX/dp`` at the
    parameters ``ps`` (m points: degree 2m - 1), evaluated at ``p``.  Its weights solve the
    confluent Vandermonde system in ``(p - ps[-1]) / h``; the error is O(h^(2m)).
    (Compiled on the numba backend: :func:`hbgear.shooting._corrector.hermite_predict`.)"""
    if get_backend() == "numba":
        out = np.empty(np.size(xs[-1]))
        if compiled_kernel().hermite_predict(np.asarray(ps, dtype=float), np.asarray(xs, dtype=float),
                                       np.asarray(ts, dtype=float), float(p), out):
            return out
    m = len(ps)
    h = ps[-1] - ps[-2]
    z = (np.asarray(ps, dtype=float) - ps[-1]) / h
    k = np.arange(2 * m)
    V = np.empty((2 * m, 2 * m))
    V[:m] = z[:, None] ** k                                   # values
    V[m:, 0] = 0.0                                            # derivatives
    V[m:, 1:] = k[1:] * z[:, None] ** (k[1:] - 1)
    e = ((p - ps[-1]) / h) ** k
    w = dgesv(V.T.copy(), e)[2]                               # LAPACK: no wrapper cost
    return w[:m] @ np.asarray(xs) + h * (w[m:] @ np.asarray(ts))


def extrapolate_inverse(H_prev, H, ratio):
    """The inverse Jacobian at the next point, extrapolated linearly from the last two
    (``ratio``: the next step over the last one): the quasi-Newton corrector's first
    correction is then off by O(dp^2) instead of O(dp), so that the linear model
    certifies it after one iteration (:func:`hbgear.shooting.corrector.quasi_newton`).
    Where the inverse changes fast (near a fold) the last one is kept."""
    dH = H - H_prev
    if not np.abs(dH).max() <= H_EXTRAPOLATION_MAX * np.abs(H).max():
        return H
    return H + ratio * dH


def predict(ps, xs, ts, p):
    """The orbit at ``p`` extrapolated from the points ``(ps, xs)`` and their tangents ``ts``
    (``dX/dp``, None where unknown): the Hermite polynomial (:func:`hermite_extrapolation`)
    of the last points whose tangents are known (two or more, at most
    :data:`PREDICTOR_POINTS`), the tangent line from the last point where only its tangent
    is known, else the Lagrange polynomial of the last (up to three) states."""
    k = 0
    while k < len(ts) and ts[-1 - k] is not None:
        k += 1
    k = min(k, len(ps), PREDICTOR_POINTS)
    if k >= 2:
        return hermite_extrapolation(ps[-k:], xs[-k:], ts[-k:], p)
    if k == 1:
        return xs[-1] + (p - ps[-1]) * ts[-1]
    ps, xs = ps[-3:], xs[-3:]
    out = np.zeros_like(xs[-1])
    for i, (pi, xi) in enumerate(zip(ps, xs)):
        w = 1.0
        for j, pj in enumerate(ps):
            if j != i:
                w *= (p - pj) / (pi - pj)
        out += w * xi
    return out


@dataclass
class Step:
    """A corrected orbit.

    Attributes
    ----------
    x : ndarray, shape (2n,)
    nit : int
        The corrector's (or the fallback Newton's) iterations.
    value : MapValue
        The period map at ``x``, with the monodromy (and ``dPhi/dp`` after the corrector).
    correction : Correction or None
        The quasi-Newton corrector's record (its new inverse Jacobian ``H``); None when
        the fallback Newton corrected the orbit.
    """

    x: np.ndarray
    nit: int
    value: object
    correction: Correction | None


def correct_step(pm, x_pred, H, tol, *, fallback_iter, line_search, fallback_map=None,
                 fallback_guess=None, order=2):
    """Correct the predicted orbit ``x_pred`` on the period map ``pm``.

    The quasi-Newton corrector from the inverse Jacobian ``H`` of the previous orbit runs
    first, with the monodromy and (``order = 2``) the parameter sensitivity at the
    corrected orbit (one compiled call on the numba backend).  Where it stalls (or ``H`` is None), Newton on
    the period map (:func:`hbgear.shooting.orbit.newton`, ``fallback_iter`` iterations,
    with or without ``line_search``) corrects from ``fallback_guess`` (default
    ``x_pred``) on ``fallback_map`` (default ``pm``).

    Returns
    -------
    Step or None
        None when neither converges (a failed integration counts as not converging).
    """
    if H is not None:
        try:
            out = pm.correct(x_pred, H, tol, order)
        except IntegrationError:
            out = None
        if out is not None:
            return Step(out.x, out.nit, out.value, out)
    res = newton(pm if fallback_map is None else fallback_map,
                 x_pred if fallback_guess is None else fallback_guess, tol, fallback_iter,
                 line_search=line_search)
    if not res.success:
        return None
    return Step(res.x, res.nit, res.value, None)


__all__ = ["PREDICTOR_POINTS", "Step", "correct_step", "extrapolate_inverse",
           "hermite_extrapolation", "predict"]
