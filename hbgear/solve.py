"""Quasi-Newton (good Broyden) and Newton solver for a square system ``r(x) = 0``.

The solver knows nothing about harmonic balance: ``fun`` is any residual
:math:`r : \\mathbb{R}^n \\to \\mathbb{R}^n`.

Each iteration takes the quasi-Newton direction :math:`d_k = -H_k r_k`,
:math:`H_k \\approx J(x_k)^{-1}`, then a backtracking line search on the norm
of the residual (Armijo condition on :math:`\\|r\\|`, Dennis & Schnabel 1996,
section 6.3). The Jacobian :math:`J_0` of the last refresh is inverted (LAPACK's
``gesv`` through :mod:`numpy.linalg`) and the good-Broyden rank-one updates (Broyden 1965)

.. math::

    J_{k+1} = J_k + \\frac{(y_k - J_k s_k)\\, s_k^T}{s_k^T s_k},
    \\qquad s_k = x_{k+1} - x_k, \\quad y_k = r_{k+1} - r_k,

are applied to the inverse by Sherman-Morrison in product form (Kelley 1995,
section 7.3): :math:`H_{k+1} = (I + a_k b_k^T) H_k` with
:math:`b_k = H_k^T s_k` and :math:`a_k = (s_k - H_k y_k)/(s_k^T H_k y_k)`, so

.. math:: H_k = (I + a_{k-1} b_{k-1}^T) \\cdots (I + a_0 b_0^T)\\, J_0^{-1}.

Applying :math:`H_k` costs one product with :math:`J_0^{-1}` plus :math:`O(k n)`. The
Jacobian is refreshed (re-evaluated and re-inverted) when convergence stalls, i.e. when
:math:`\\|r_{k+1}\\| > \\rho \\|r_k\\|` (``stall_ratio``), when the line search
fails along a Broyden direction, when the update is ill-defined, or every
``refresh_every`` updates. After ``max_refresh`` stall refreshes the solver
falls back to Newton's method (a fresh Jacobian at every iteration).
``method="newton"`` uses Newton from the start.

The residual norm is the root mean square :math:`\\|r\\|_2 / \\sqrt{n}`.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from . import _lapack

# --------------------------------------------------------------- status codes
# (defined in hbgear.errors, the package's one table of status codes)
from .errors import (LINE_SEARCH_FAILED, MAX_ITER_REACHED, NON_FINITE,  # noqa: E402
                     SINGULAR_JACOBIAN, STEP_CONVERGED)
from .errors import SUCCESS as CONVERGED  # noqa: E402  residual norm <= tol
# STEP_CONVERGED: full Newton step <= xtol (1 + |x|), the round-off floor reached;
# MAX_ITER_REACHED: max_iter iterations without convergence; NON_FINITE: a non-finite
# residual or Jacobian; SINGULAR_JACOBIAN: a fresh Jacobian singular in double precision;
# LINE_SEARCH_FAILED: no decrease of |r| along a fresh Newton direction

METHODS = ("broyden", "newton")

# ------------------------------------------------------------------ constants
# Residual ratio above which an iteration counts as stalled: a Broyden
# Jacobian that no longer gives at least linear convergence with rate 1/2 is
# too stale to be worth keeping (Kelley 2003, "Solving nonlinear equations
# with Newton's method", section 1.9: chord/Broyden restart heuristics).
STALL_RATIO = 0.5
# Default cap on stall refreshes before the Newton fallback.
MAX_REFRESH = 5
# Armijo constant of the sufficient decrease |r(x + a d)| <= (1 - c a)|r(x)|:
# the customary 1e-4 (Dennis & Schnabel 1996, section 6.3).
ARMIJO_C = 1e-4
# Backtracking halves the step at most this many times: a >= 2**-10 ~ 1e-3.
# A smaller step along a Newton direction means the model is useless there.  (The
# shooting Newton allows fewer: hbgear.shooting.orbit.SHOOTING_MAX_BACKTRACK.)
MAX_BACKTRACK = 10
BACKTRACK_FACTOR = 0.5
# Forward-difference step relative to max(|x_j|, 1): sqrt(eps) balances the
# O(h) truncation error with the O(eps/h) round-off (Dennis & Schnabel 5.4).
FD_REL_STEP = float(np.sqrt(np.finfo(float).eps))
# A reciprocal condition number (infinity norm) below this means J is singular to working
# precision (a few ulp of relative information left).
SINGULAR_RCOND = 10 * float(np.finfo(float).eps)
# |s^T H y| <= this * |s| |H y| makes the Sherman-Morrison update blow up:
# refresh the Jacobian instead of dividing by round-off.
BROYDEN_DENOM_RTOL = 1e-12


def _int_at_least(name, value, low):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")


def _real(name, value, low, strict):
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool) and np.isfinite(value)
    if not ok or value < low or (strict and value == low):
        rel = ">" if strict else ">="
        raise ValueError(f"{name} must be a finite number {rel} {low}, got {value!r}")


@dataclass(frozen=True)
class SolverOptions:
    """Options of :func:`solve`.

    Parameters
    ----------
    tol : float
        Convergence when the RMS residual :math:`\\|r\\|_2/\\sqrt{n}` <= tol.
    xtol : float
        Also convergence (status ``STEP_CONVERGED``) when a full Newton step
        taken with a fresh Jacobian satisfies
        :math:`\\|d\\|_\\infty \\le \\mathrm{xtol}\\,(1 + \\|x\\|_\\infty)`:
        the residual is then at its round-off floor. 0 disables it.
    max_iter : int
        Maximum number of iterations (each one direction and one line search).
    method : {"broyden", "newton"}
        Good Broyden with refreshes, or Newton (fresh Jacobian every iteration).
    refresh_every : int or None
        A Jacobian serves at most this many iterations (``refresh_every - 1``
        Broyden updates) before a refresh; 1 is Newton. None: refresh only
        on stall or line-search failure.
    stall_ratio : float in (0, 1]
        A step with :math:`\\|r_{k+1}\\| > \\rho \\|r_k\\|` stalls and triggers a refresh.
    max_refresh : int
        Stall refreshes allowed before falling back to Newton.
    """

    tol: float = 1e-10
    xtol: float = 1e-12
    max_iter: int = 50
    method: str = "broyden"
    refresh_every: int | None = None
    stall_ratio: float = STALL_RATIO
    max_refresh: int = MAX_REFRESH

    def __post_init__(self):
        _real("tol", self.tol, 0.0, strict=True)
        _real("xtol", self.xtol, 0.0, strict=False)
        _int_at_least("max_iter", self.max_iter, 1)
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {self.method!r}")
        if self.refresh_every is not None:
            _int_at_least("refresh_every", self.refresh_every, 1)
        _real("stall_ratio", self.stall_ratio, 0.0, strict=True)
        if self.stall_ratio > 1:
            raise ValueError(f"stall_ratio must be in (0, 1], got {self.stall_ratio!r}")
        _int_at_least("max_refresh", self.max_refresh, 0)


@dataclass
class SolveResult:
    """Outcome of :func:`solve`.

    Attributes
    ----------
    x : ndarray, shape (n,)
        Last iterate (the root if ``success``).
    success : bool
    status : int
        One of ``CONVERGED``, ``STEP_CONVERGED`` (success) or
        ``MAX_ITER_REACHED``, ``NON_FINITE``, ``SINGULAR_JACOBIAN``,
        ``LINE_SEARCH_FAILED``.
    message : str
    nit, njev, nfev : int
        Iterations, Jacobians evaluated and factored (analytic, callable or
        finite-difference), residual evaluations (finite differences included).
    residual_norm : float
        RMS residual at ``x``.
    fun : ndarray, shape (n,)
        Residual at ``x``.
    jacobian : ndarray, shape (n, n) or None
        With ``jac=True``, the Jacobian returned by ``fun`` at ``x``; otherwise
        the last Jacobian evaluated (at the last refresh point).
    newton_fallback : bool
        True if Broyden gave up after ``max_refresh`` refreshes.
    """

    x: np.ndarray
    success: bool
    status: int
    message: str
    nit: int
    njev: int
    nfev: int
    residual_norm: float
    fun: np.ndarray
    jacobian: np.ndarray | None
    newton_fallback: bool = False


def _rms(r):
    return math.sqrt(float(r @ r) / r.size)


def _finite(a):
    # a finite sum means every entry is finite; a non-finite one may be an overflow
    return math.isfinite(float(a.sum())) or bool(np.isfinite(a).all())


class _Problem:
    """Residual and Jacobian evaluations with shape checks and counters."""

    def __init__(self, fun, jac, n):
        if not (jac is None or jac is False or jac is True or callable(jac)):
            raise ValueError(f"jac must be None, True or a callable, got {jac!r}")
        self.fun, self.jac, self.n = fun, (None if jac is False else jac), n
        self.nfev = self.njev = 0

    def _matrix(self, J, where):
        if not (isinstance(J, np.ndarray) and J.dtype == np.float64):
            J = np.asarray(J, dtype=float)
        if J.shape != (self.n, self.n):
            raise ValueError(f"{where} must be of shape ({self.n}, {self.n}), got {J.shape}")
        return J

    def residual(self, x):
        """Return ``(r, J)``; J is None unless ``jac is True``."""
        out = self.fun(x)
        self.nfev += 1
        J = None
        if self.jac is True:
            if not (isinstance(out, tuple) and len(out) == 2):
                raise ValueError(f"with jac=True, fun must return (r, J), got {type(out).__name__}")
            out, J = out[0], self._matrix(out[1], "the Jacobian returned by fun")
        r = out if isinstance(out, np.ndarray) and out.dtype == np.float64 else np.asarray(out, dtype=float)
        if r.shape != (self.n,):
            raise ValueError(f"fun(x) must return shape ({self.n},) like x0, got {r.shape}")
        return r, J

    def jacobian(self, x, r, J_here):
        """Jacobian at ``x`` (``r = fun(x)``, ``J_here`` from fun if jac is True)."""
        self.njev += 1
        if self.jac is True:
            return J_here
        if callable(self.jac):
            return self._matrix(self.jac(x), "jac(x)")
        J = np.empty((self.n, self.n))
        for j in range(self.n):  # forward differences, step FD_REL_STEP max(|x_j|, 1)
            h = FD_REL_STEP * max(abs(x[j]), 1.0)
            xh = x.copy()
            xh[j] += h
            J[:, j] = (self.residual(xh)[0] - r) / (xh[j] - x[j])
        return J


def _norm_inf(J):
    """The infinity norm of a matrix (the largest row sum of ``|J|``)."""
    return float(np.add.reduce(np.abs(J), axis=1).max())


def newton_direction(J, r):
    """The solution ``d`` of ``J d = r`` by LAPACK's ``gesv`` (:func:`hbgear._lapack.solve`),
    or None where ``J`` (n, n) is singular to working precision.

    Singular means: LAPACK meets a zero pivot, ``d`` is not finite, or ``d`` proves the
    reciprocal condition number of ``J`` below :data:`SINGULAR_RCOND`:
    :math:`\\|J\\|_F \\|d\\|_2 / (\\sqrt{n}\\, \\|r\\|_2)` is a lower bound of
    :math:`\\kappa_2(J) = \\|J\\|_2 \\|J^{-1}\\|_2`, since
    :math:`\\|J\\|_F \\le \\sqrt{n}\\, \\|J\\|_2` and :math:`\\|d\\|_2 \\le \\|J^{-1}\\|_2 \\|r\\|_2`.
    Such a step is not to be trusted, whatever the residual.
    """
    try:
        d = _lapack.solve(J, r)
    except np.linalg.LinAlgError:
        return None
    dd = float(d @ d)
    if not math.isfinite(dd):
        return None
    if dd > 0.0 and float(np.vdot(J, J)) * dd * SINGULAR_RCOND ** 2 > J.shape[0] * float(r @ r):
        return None
    return d


class _InverseJacobian:
    """:math:`H = (I + a_{k-1} b_{k-1}^T) \\cdots (I + a_0 b_0^T) J_0^{-1}`, with
    :math:`J_0^{-1}` from LAPACK (:func:`numpy.linalg.inv`).  ``singular``: the inversion
    met a zero pivot, or :math:`1/\\kappa_\\infty(J_0)` is below :data:`SINGULAR_RCOND`."""

    def __init__(self, J0):
        try:
            with np.errstate(all="ignore"):
                self.inv = np.linalg.inv(J0)
            rcond_bad = _norm_inf(J0) * _norm_inf(self.inv) * SINGULAR_RCOND
            self.singular = not (math.isfinite(rcond_bad) and rcond_bad < 1.0)
        except np.linalg.LinAlgError:
            self.inv, self.singular = None, True
        self.a, self.b = [], []

    def apply(self, v):
        w = self.inv @ v
        for a, b in zip(self.a, self.b):
            w = w + a * (b @ w)
        return w

    def apply_transpose(self, v):
        w = v
        for a, b in zip(reversed(self.a), reversed(self.b)):
            w = w + b * (a @ w)
        return w @ self.inv

    def update(self, s, y):
        """Good-Broyden update; return False if ill-defined (refresh instead)."""
        hy = self.apply(y)
        denom = s @ hy
        if not math.isfinite(denom) or abs(denom) <= BROYDEN_DENOM_RTOL * math.sqrt((s @ s) * (hy @ hy)):
            return False
        b = self.apply_transpose(s)
        self.a.append((s - hy) / denom)
        self.b.append(b)
        return True


def _line_search(prob, x, norm, d):
    """Backtracking on :math:`\\|r\\|`. Return (x, r, J, norm, ok, saw_finite)."""
    alpha, saw_finite = 1.0, False
    for _ in range(MAX_BACKTRACK + 1):
        xt = x + alpha * d
        rt, Jt = prob.residual(xt)
        if _finite(rt):
            saw_finite = True
            nt = _rms(rt)
            if nt <= (1.0 - ARMIJO_C * alpha) * norm:
                return xt, rt, Jt, nt, True, True
        alpha *= BACKTRACK_FACTOR
    return x, None, None, norm, False, saw_finite


def solve(fun, x0, jac=None, *, options=None):
    """Solve :math:`r(x) = 0` by good Broyden (or Newton) with line search.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> r``, x and r of shape (n,); if ``jac is True``,
        ``fun(x) -> (r, J)`` with J of shape (n, n) (the residual returns its
        Jacobian, as NLvib's ``HB_residual``).
    x0 : array_like, shape (n,)
        Finite initial guess.
    jac : None, True or callable, optional
        None: forward-difference Jacobian, column j with the step
        ``FD_REL_STEP * max(|x_j|, 1)`` (``FD_REL_STEP = sqrt(eps)``), n extra
        residual calls. True: returned by ``fun``. Callable: ``jac(x) -> J``.
    options : SolverOptions, optional

    Returns
    -------
    SolveResult
        Never raises for non-convergence: ``success`` is False and
        ``message`` says why (iterations, non-finite values, singular Jacobian,
        line-search failure). The work is bounded by ``max_iter`` iterations.

    Raises
    ------
    ValueError
        If x0 is not a finite 1-D array, or fun / jac return wrong shapes.
    """
    opts = SolverOptions() if options is None else options
    if not isinstance(opts, SolverOptions):
        raise ValueError(f"options must be a SolverOptions, got {options!r}")
    x = np.array(x0, dtype=float)
    if x.ndim != 1 or x.size == 0:
        raise ValueError(f"x0 must be a non-empty 1-D array, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"x0 must be finite, got {x0!r}")
    n = x.size
    prob = _Problem(fun, jac, n)
    r, J_here = prob.residual(x)
    J_last = J_here
    newton = opts.method == "newton"
    fallback = False
    state = dict(nit=0)

    def result(status, message):
        success = status >= 0
        jac_out = J_here if prob.jac is True else J_last
        nrm = _rms(r) if _finite(r) else float("nan")
        return SolveResult(x=x, success=success, status=status, message=message, nit=state["nit"],
                           njev=prob.njev, nfev=prob.nfev, residual_norm=nrm, fun=r,
                           jacobian=jac_out, newton_fallback=fallback)

    if not _finite(r):
        return result(NON_FINITE, "non-finite residual at x0")
    norm = _rms(r)
    if norm <= opts.tol:
        return result(CONVERGED, f"converged: residual norm {norm:.3g} <= tol {opts.tol:g} at x0")
    H, fresh, refreshes, since_refresh, need_refresh = None, False, 0, 0, True
    while state["nit"] < opts.max_iter:
        state["nit"] += 1
        if need_refresh or newton:
            J_last = prob.jacobian(x, r, J_here)
            if not _finite(J_last):
                return result(NON_FINITE, f"non-finite Jacobian at iteration {state['nit']}")
            if newton:          # a fresh Jacobian every iteration: one solve, no inverse
                d = newton_direction(J_last, r)
                singular = d is None
            else:
                H = _InverseJacobian(J_last)
                singular = H.singular
            if singular:
                return result(SINGULAR_JACOBIAN, f"singular Jacobian at iteration {state['nit']}")
            fresh, need_refresh, since_refresh = True, False, 0
        d = -d if newton else -H.apply(r)
        if fresh and np.max(np.abs(d)) <= opts.xtol * (1.0 + np.max(np.abs(x))):
            xt = x + d
            rt, Jt = prob.residual(xt)
            if _finite(rt):
                x, r, J_here = xt, rt, Jt
                return result(STEP_CONVERGED, f"converged: Newton step below xtol {opts.xtol:g} "
                                              f"(residual norm {_rms(r):.3g}) after {state['nit']} iterations")
        xn, rn, Jn, nn, ok, saw_finite = _line_search(prob, x, norm, d)
        if not ok:
            if fresh:
                if not saw_finite:
                    return result(NON_FINITE, "non-finite residual at every line-search trial "
                                              f"of iteration {state['nit']}")
                return result(LINE_SEARCH_FAILED, "line search failed to decrease the residual "
                                                  f"norm {norm:.3g} along a Newton direction at "
                                                  f"iteration {state['nit']}")
            need_refresh = True
            continue
        s, y, ratio = xn - x, rn - r, nn / norm
        x, r, J_here, norm = xn, rn, Jn, nn
        if norm <= opts.tol:
            tail = " (Newton fallback)" if fallback else ""
            return result(CONVERGED, f"converged: residual norm {norm:.3g} <= tol {opts.tol:g} after "
                                     f"{state['nit']} iterations, {prob.njev} Jacobians{tail}")
        if newton:
            continue
        fresh = False
        if ratio > opts.stall_ratio:
            need_refresh = True
            refreshes += 1
            if refreshes > opts.max_refresh:
                newton = fallback = True
        elif opts.refresh_every is not None and since_refresh + 1 >= opts.refresh_every:
            need_refresh = True
        elif H.update(s, y):
            since_refresh += 1
        else:
            need_refresh = True
    return result(MAX_ITER_REACHED, f"not converged after max_iter={opts.max_iter} iterations: "
                                    f"residual norm {norm:.3g} > tol {opts.tol:g}")
