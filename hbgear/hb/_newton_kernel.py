"""Compiled Newton iteration of a continuation step on a condensed HB residual (the optional
numba path of the corrector, :meth:`hbgear.continuation.corrector._Arc.correct`).

:func:`bordered_newton` is the loop form of the corrector's Newton on the bordered system
``[R(scale * y[:-1], y[-1]); t . (y - y_pred)] = 0``: the same steps, tests and line search
(:func:`hbgear.solve.newton_direction` for the step and its singularity bound, the xtol
test on the step, Armijo backtracking on the residual's root mean square), with the
residual evaluated by the compiled condensed kernels (:mod:`hbgear.hb._aft_kernel`, and
:mod:`hbgear.hb._exact_kernel` for the exact AFT) and no Python between the iterations.
It is plain Python (and numpy) that numba compiles; the corrector's Python loop stays the
reference, and a test holds the two to rounding.
"""
from __future__ import annotations

import math

import numpy as np

from . import _aft_kernel, _exact_kernel


def evaluate(exact, y, y_pred, t, scale, nu, Wt, one, first, eargs, cargs, fh, v, X, R, J, dR,
             F, Jb):
    """The bordered residual ``F`` and Jacobian ``Jb`` at ``y`` (and the full harmonics ``X``
    of the condensed problem), by the exact AFT (``exact``: the force harmonics from
    :func:`hbgear.hb._exact_kernel.harmonics` with ``eargs``, then
    :func:`~hbgear.hb._aft_kernel.condensed_harmonics`) or the sampled one
    (:func:`~hbgear.hb._aft_kernel.condensed`); ``cargs`` the sampled kernel's arguments
    either way (the exact path takes its share).  One signature for both, so that numba
    compiles and caches one function."""
    n = y.shape[0] - 1
    ns = Wt.shape[0]
    x = scale * y[:n]
    Q = x.reshape(n // ns, ns)
    if exact:
        U = Q @ Wt                                              # (2H+1, E)
        if one >= 0:
            Ug = U[:, one:one + 1].copy()
        else:
            Ug = np.empty((U.shape[0], first.shape[0]))
            for j in range(first.shape[0]):
                Ug[:, j] = U[:, first[j]]
        _exact_kernel.harmonics(Ug, *eargs, fh, v)
        _aft_kernel.condensed_harmonics(Q, y[n], nu, fh, v, cargs[3], cargs[4], cargs[5],
                                        cargs[11], cargs[12], cargs[13], cargs[14], cargs[15],
                                        cargs[16], cargs[17], cargs[18], cargs[19], cargs[20],
                                        cargs[21], cargs[22], X, R, J, dR)
    else:
        _aft_kernel.condensed(Q, y[n], nu, *cargs, X, R, J, dR)
    _border(y, y_pred, t, scale, R, J, dR, F, Jb)


def _border(y, y_pred, t, scale, R, J, dR, F, Jb):
    n = R.shape[0]
    for i in range(n):
        for j in range(n):
            Jb[i, j] = J[i, j] * scale[j]
        Jb[i, n] = dR[i]
        F[i] = R[i]
    acc = 0.0
    for j in range(n + 1):
        Jb[n, j] = t[j]
        acc += t[j] * (y[j] - y_pred[j])
    F[n] = acc


def _rms(F):
    return math.sqrt((F @ F) / F.shape[0])


def _tangent(Jb, rcond, z):
    """``z = Jb^{-1} e_n``, the unnormalised tangent of the corrected point (the bordered
    Jacobian's last row is the border ``t``: :func:`hbgear.continuation.corrector._null_vector`
    solves the same system), with :func:`hbgear.solve.newton_direction`'s singularity test;
    NaN in ``z[0]`` where it fails (the caller then takes the Python path, with its SVD)."""
    n1 = Jb.shape[0]
    e = np.zeros(n1)
    e[n1 - 1] = 1.0
    z[0] = np.nan
    if not np.isfinite(Jb).all():
        return
    try:
        d = np.linalg.solve(Jb, e)
    except Exception:       # noqa: BLE001 -- LAPACK met a zero pivot
        return
    dd = d @ d
    if not math.isfinite(dd) or (dd > 0.0 and np.vdot(Jb.ravel(), Jb.ravel()) * dd * rcond * rcond
                                 > n1):
        return
    z[:] = d


def bordered_newton(exact, y_pred, t, scale, tol, xtol, max_iter, max_backtrack, armijo,
                    factor, rcond, nu, Wt, one, first, eargs, cargs, fh, v, X, R, J, dR, F, Jb,
                    Ft, Jt, Xt, y_out, z):
    """Newton's method with backtracking on the bordered system; the number of iterations,
    or -1 where the corrector's Python loop would return None.

    On success ``y_out`` holds the corrected point, ``Jb`` the bordered Jacobian there,
    ``X`` its full harmonics and ``z`` the unnormalised tangent there (:func:`_tangent`).
    ``exact`` and the arguments after ``rcond`` are :func:`evaluate`'s; ``F``, ``Jb``,
    ``Ft``, ``Jt`` (n+1,), (n+1, n+1) and ``X``, ``Xt`` the buffers of the current and the
    trial point.
    """
    n1 = y_pred.shape[0]
    y = y_pred.copy()
    evaluate(exact, y, y_pred, t, scale, nu, Wt, one, first, eargs, cargs, fh, v, X, R, J, dR,
             F, Jb)
    norm = _rms(F)
    if not math.isfinite(norm):
        return -1
    if norm <= tol:
        y_out[:] = y
        _tangent(Jb, rcond, z)
        return 0
    for nit in range(1, max_iter + 1):
        if not np.isfinite(Jb).all():
            return -1
        try:
            d = np.linalg.solve(Jb, F)
        except Exception:       # noqa: BLE001 -- LAPACK met a zero pivot
            return -1
        dd = d @ d
        if not math.isfinite(dd):
            return -1
        if dd > 0.0 and np.vdot(Jb.ravel(), Jb.ravel()) * dd * rcond * rcond > n1 * (F @ F):
            return -1           # singular to working precision (solve.newton_direction)
        d = -d
        if (math.sqrt(dd / n1) <= xtol * (1.0 + math.sqrt(y @ y))
                and np.abs(d).max() <= xtol * (1.0 + np.abs(y).max())):
            yt = y + d
            evaluate(exact, yt, y_pred, t, scale, nu, Wt, one, first, eargs, cargs, fh, v, Xt,
                     R, J, dR, Ft, Jt)
            if math.isfinite(_rms(Ft)):
                y_out[:] = yt
                Jb[:, :] = Jt
                X[:, :] = Xt
                _tangent(Jb, rcond, z)
                return nit
        alpha = 1.0
        accepted = False
        nt = 0.0
        yt = y
        for _ in range(max_backtrack + 1):
            yt = y + alpha * d
            evaluate(exact, yt, y_pred, t, scale, nu, Wt, one, first, eargs, cargs, fh, v, Xt,
                     R, J, dR, Ft, Jt)
            nt = _rms(Ft)
            if math.isfinite(nt) and nt <= (1.0 - armijo * alpha) * norm:
                accepted = True
                break
            alpha *= factor
        if not accepted:
            return -1
        y = yt
        F[:] = Ft
        Jb[:, :] = Jt
        X[:, :] = Xt
        norm = nt
        if norm <= tol:
            y_out[:] = y
            _tangent(Jb, rcond, z)
            return nit
    return -1
