"""The corrector of a continuation step: Newton on the bordered system in scaled
coordinates (:class:`_Arc`), the tangent as the null vector of the Jacobian, and the
solve at a fixed parameter."""
from __future__ import annotations

import math

import numpy as np

from ..solve import (ARMIJO_C, BACKTRACK_FACTOR, MAX_BACKTRACK, SolverOptions, _rms,
                     newton_direction, solve)
from ..solve import _finite as _all_finite
from .options import _finite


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
    # a compiled Newton of the corrector that the residual offers (see _Arc._newton)
    res.bordered_newton = getattr(residual, "bordered_newton", None)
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
    z = newton_direction(B, e)
    if z is None:
        z = np.linalg.svd(A)[2][-1]
    return _oriented(z, t_ref)


def _oriented(z, t_ref):
    """``z`` normalised, its sign that of ``t_ref``."""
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
        y, J, nit = out[:3]
        z = out[3] if len(out) > 3 else None     # the compiled corrector's tangent solve
        return y, (_null_vector(J[:-1], t) if z is None else _oriented(z, t)), nit

    def _newton(self, y_pred, t):
        """Newton's method with backtracking on the bordered system ``[R; t . (y - y_pred)]``:
        :func:`hbgear.solve.solve` with ``method="newton"`` (the same steps, tests and
        line search), inlined for the continuation's inner loop.  ``(y, J, nit)`` with
        the bordered Jacobian ``J`` at ``y``, or None where ``solve`` would fail.

        A residual with a ``bordered_newton(y_pred, t, scale, tol, xtol, max_iter)``
        attribute (the condensed HB problem with its compiled kernels:
        :meth:`hbgear.hb.HBProblem.bordered_newton`) runs this iteration compiled; it
        returns ``NotImplemented`` where it cannot, and this loop serves.  It may add a
        fourth element: the solve of :func:`_null_vector` at ``y``, unnormalised (or None).
        """
        opts = self.corrector
        fast = getattr(self.res, "bordered_newton", None)
        if fast is not None:        # the same iteration compiled, where the residual has one
            out = fast(y_pred, t, self.scale, opts.tol, opts.xtol, opts.max_iter)
            if out is not NotImplemented:
                return out
        n1 = y_pred.size
        res, scale = self.res, self.scale

        def bordered(y):            # self.G inlined: the same operations
            R, Rx, Rp = res(scale * y[:-1], y[-1])
            J = np.empty((n1, n1))
            np.multiply(Rx, scale, out=J[:-1, :-1])
            J[:-1, -1] = Rp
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
            d = newton_direction(J, F)
            if d is None:                      # singular to working precision
                return None
            d = -d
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
