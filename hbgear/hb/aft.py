"""Multi-harmonic balance with alternating frequency-time (AFT), SPEC 3.

For :math:`M q'' + C q' + K q + \\sum_e n_e m_e(\\tau) g_e(w_e\\cdot q) = F(\\tau)`
and the truncation of :mod:`hbgear.hb.fourier` (``H`` harmonics of
:math:`w = \\Omega/\\nu`, harmonic-major unknown ``X``), the residual is

.. math::

    R(X, \\Omega) = A(w) X + \\sum_e (E^{-1} f_e) \\otimes n_e - F(\\Omega),
    \\qquad f_e(\\theta_j) = m_e(\\theta_j)\\, g_e\\big(w_e \\cdot (E Q)_j\\big),

with :math:`A(w)` and :math:`F` from :mod:`hbgear.hb.linear`.  Its Jacobian is
analytic (the AFT of :math:`m_e g_e'`, Cameron & Griffin 1989):

.. math::

    \\frac{\\partial R}{\\partial X} = A(w) + \\sum_e
        \\big(E^{-1} \\operatorname{diag}(m_e g_e'(u_e)) E\\big) \\otimes (n_e w_e^T),
    \\qquad
    \\frac{\\partial R}{\\partial \\Omega} = \\frac{1}{\\nu}\\frac{dA}{dw} X
        - \\frac{\\partial F}{\\partial \\Omega} .

The modulation of order ``l`` is :math:`\\cos(l \\nu \\theta + \\phi)` in the phase
:math:`\\theta`, so the nonlinear part does not depend on :math:`\\Omega`.

**Condensation** (``condense=True``).  The nonlinear elements read only the DOFs
``S`` in the support of their directions (the gear: ``lam``); the other DOFs ``L``
enter linearly.  Per harmonic the Schur complement

.. math::

    R_c(X_S) = R_S - A_{SL} A_{LL}^{-1} R_L , \\qquad
    X_L = -A_{LL}^{-1}\\,\\big(A_{LS} X_S + R^{nl}_L(X_S) - F_L\\big)

eliminates ``X_L`` exactly; :meth:`HBProblem.expand` recovers the full vector.
The same Schur complement applied to the full Jacobian and to
:math:`\\partial R/\\partial\\Omega` (implicit function theorem, with ``R_L = 0``
at the recovered ``X_L``) gives the condensed derivatives.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fourier import Fourier, _check_int, default_samples
from .linear import dynamic_stiffness, excitation_vector, modulation_samples


@dataclass(frozen=True)
class HBOptions:
    """Truncation of the multi-harmonic balance.

    Parameters
    ----------
    H : int
        Harmonics of ``Omega / nu`` (>= 1).
    nu : int
        Sub-harmonic index (>= 1): period ``nu T``.
    N : int or None
        Time samples per base period (``>= 4H + 1``); ``None`` takes
        :func:`hbgear.hb.fourier.default_samples`.
    condense : bool
        Eliminate the DOFs the nonlinear elements do not read.
    """

    H: int = 5
    nu: int = 1
    N: int | None = None
    condense: bool = False

    def __post_init__(self):
        H = _check_int("H", self.H, 1, "number of harmonics")
        nu = _check_int("nu", self.nu, 1, "sub-harmonic index")
        N = default_samples(H) if self.N is None else self.N
        N = Fourier(H, N, nu).N  # validates N against 4H + 1
        for name, value in (("H", H), ("nu", nu), ("N", N)):
            object.__setattr__(self, name, value)
        if not isinstance(self.condense, (bool, np.bool_)):
            raise ValueError(f"condense must be a bool, got {self.condense!r}")


def _element_arrays(system, dofs):
    W = np.array([e.direction[dofs] for e in system.elements]).reshape(-1, len(dofs))
    V = np.array([e.vector for e in system.elements]).reshape(-1, system.ndof)
    return W, V


class HBProblem:
    """The AFT harmonic-balance residual of a :class:`~hbgear.model.system.System`.

    Parameters
    ----------
    system : System
    H : int
        Harmonics of ``Omega / nu``.
    nu : int, optional
        Sub-harmonic index.
    N : int, optional
        Time samples per base period.
    condense : bool, optional
        Solve for the harmonics of the nonlinear DOFs only (exact Schur complement).

    Attributes
    ----------
    dofs : ndarray of int
        The system DOFs held in ``X`` (all of them, or ``S`` when condensed).
    size : int
        ``(2H+1) len(dofs)``: the length of ``X``.
    full : HBProblem
        The uncondensed problem (``self`` when not condensed).
    """

    def __init__(self, system, H=5, *, nu=1, N=None, condense=False):
        if getattr(system, "friction", None) is not None:
            raise ValueError("harmonic balance does not handle a model with friction (see "
                             "hbgear.frc.FRICTION_UNSUPPORTED)")
        self.options = HBOptions(H=H, nu=nu, N=N, condense=condense)
        self.system = system
        self.fourier = Fourier(self.options.H, self.options.N, self.options.nu)
        self.n = system.ndof
        all_dofs = np.arange(self.n)
        if condense:
            if not system.elements:
                raise ValueError("condense=True needs at least one nonlinear element, got none")
            W, _ = _element_arrays(system, all_dofs)
            self.dofs = np.flatnonzero(np.any(W != 0.0, axis=0))
            self._L = np.setdiff1d(all_dofs, self.dofs)
            self.full = HBProblem(system, H, nu=nu, N=self.options.N)
        else:
            self.dofs, self._L, self.full = all_dofs, all_dofs[:0], self
        self.size = self.fourier.size * self.dofs.size
        self._W, self._V = _element_arrays(system, self.dofs)
        self._mod = np.array([modulation_samples(e, self.fourier) for e in system.elements]
                             ).reshape(-1, self.fourier.N).T
        j = np.arange(self.fourier.size)[:, None] * self.n
        self._posS = (j + self.dofs).ravel()
        self._posL = (j + self._L).ravel()
        excitation_vector(system, self.fourier, 1.0)  # fail early if H cannot hold F

    def __repr__(self):
        o = self.options
        return (f"HBProblem({self.system.name!r}, H={o.H}, nu={o.nu}, N={o.N}, "
                f"condense={o.condense})")

    # ------------------------------------------------------------------ nonlinear part
    def _check_x(self, X):
        X = np.asarray(X, dtype=float)
        if X.shape != (self.size,):
            raise ValueError(f"X must have shape ({self.size},), got {X.shape}")
        return X

    def nonlinear(self, X):
        """Nonlinear force harmonics (all ``n`` rows) and their Jacobian.

        Parameters
        ----------
        X : ndarray, shape (size,)

        Returns
        -------
        Rnl : ndarray, shape ((2H+1) n,)
        Jnl : ndarray, shape ((2H+1) n, size)
        """
        fo = self.fourier
        Q = self._check_x(X).reshape(fo.size, self.dofs.size)
        U = fo.E @ (Q @ self._W.T)                                   # (N, E)
        f = np.empty_like(U)
        df = np.empty_like(U)
        for i, e in enumerate(self.system.elements):
            f[:, i] = self._mod[:, i] * e.g(U[:, i])
            df[:, i] = self._mod[:, i] * e.dg(U[:, i])
        Rnl = (fo.E_inv @ f) @ self._V                               # (2H+1, n)
        Jnl = np.zeros((fo.size * self.n, self.size))
        for i in range(len(self.system.elements)):
            Ae = fo.E_inv @ (df[:, i, None] * fo.E)
            Jnl += np.kron(Ae, np.outer(self._V[i], self._W[i]))
        return Rnl.ravel(), Jnl

    # ------------------------------------------------------------------ residual
    def residual(self, X, omega):
        """Residual and its analytic derivatives.

        Parameters
        ----------
        X : ndarray, shape (size,)
            Harmonic-major coefficients (see :mod:`hbgear.hb.fourier`).
        omega : float
            Excitation frequency ``Omega``.

        Returns
        -------
        R : ndarray, shape (size,)
        dR_dX : ndarray, shape (size, size)
        dR_domega : ndarray, shape (size,)
        """
        X = self._check_x(X)
        if self.options.condense:
            _, R, J, dR = self._condensed(X, omega)
            return R, J, dR
        A, dA = dynamic_stiffness(self.system.M, self.system.C, self.system.K, self.fourier, omega)
        F, dF = excitation_vector(self.system, self.fourier, omega)
        Rnl, Jnl = self.nonlinear(X)
        return A @ X + Rnl - F, A + Jnl, dA @ X - dF

    def _solve_LL(self, A, rhs):
        """Solve ``A_LL Z = rhs`` harmonic by harmonic (``A_LL`` is block diagonal)."""
        l, H = self._L.size, self.fourier.H
        All = A[np.ix_(self._posL, self._posL)]
        out = np.empty_like(rhs)
        out[:l] = np.linalg.solve(All[:l, :l], rhs[:l])
        idx = l + np.arange(H)[:, None] * 2 * l + np.arange(2 * l)   # (H, 2l)
        blocks = All[idx[:, :, None], idx[:, None, :]]
        out[l:] = np.linalg.solve(blocks, rhs[idx]).reshape(H * 2 * l, -1)
        return out

    def _condensed(self, Xs, omega):
        sysm, posS, posL = self.system, self._posS, self._posL
        A, dA = dynamic_stiffness(sysm.M, sysm.C, sysm.K, self.fourier, omega)
        F, dF = excitation_vector(sysm, self.fourier, omega)
        Rnl, Jnl = self.nonlinear(Xs)
        X = np.zeros(self.fourier.size * self.n)
        X[posS] = Xs
        J0 = A[:, posS] + Jnl
        if self._L.size == 0:
            return X, A @ X + Rnl - F, J0, dA @ X - dF
        r0 = A[:, posS] @ Xs + Rnl - F                       # residual with X_L = 0
        ASL = A[np.ix_(posS, posL)]
        P = self._solve_LL(A, np.column_stack([r0[posL], J0[posL]]))
        X[posL] = -P[:, 0]
        R = r0[posS] - ASL @ P[:, 0]
        J = J0[posS] - ASL @ P[:, 1:]
        dfull = dA @ X - dF
        dR = dfull[posS] - ASL @ self._solve_LL(A, dfull[posL, None])[:, 0]
        return X, R, J, dR

    def expand(self, X, omega):
        """The full harmonic vector (all ``n`` DOFs) of a solution ``X`` of this problem.

        For a condensed problem the linear DOFs are recovered from
        :math:`X_L = -A_{LL}^{-1}(A_{LS} X_S + R^{nl}_L - F_L)`; otherwise ``X`` is returned.

        Returns
        -------
        ndarray, shape ((2H+1) n,)
        """
        X = self._check_x(X)
        if not self.options.condense:
            return X.copy()
        return self._condensed(X, omega)[0]

    def restrict(self, X_full):
        """The components of a full harmonic vector that this problem holds."""
        X_full = np.asarray(X_full, dtype=float)
        if X_full.shape != (self.fourier.size * self.n,):
            raise ValueError(f"X_full must have shape ({self.fourier.size * self.n},), "
                             f"got {X_full.shape}")
        return X_full[self._posS].copy()

    def linear_solution(self, omega):
        """Solution with every dead zone in positive contact (``g = u - b``), cubic terms
        dropped and linear elements kept (with their modulation): a starting point for Newton.

        Returns
        -------
        ndarray, shape (size,)
        """
        sysm, fo = self.system, self.fourier
        A, _ = dynamic_stiffness(sysm.M, sysm.C, sysm.K, fo, omega)
        F, _ = excitation_vector(sysm, fo, omega)
        F = F.reshape(fo.size, self.n)
        Wfull = np.array([e.direction for e in sysm.elements]).reshape(-1, self.n)
        for i, e in enumerate(sysm.elements):
            if e.kind in ("cubic", "unilateral"):
                continue            # dropped: cubic terms, and one-sided contacts start open
            A = A + np.kron(fo.E_inv @ (self._mod[:, i, None] * fo.E), np.outer(self._V[i], Wfull[i]))
            if e.kind == "deadzone":
                F = F + e.gap * np.outer(fo.E_inv @ self._mod[:, i], self._V[i])
        X = np.linalg.solve(A, F.ravel())
        return self.restrict(X) if self.options.condense else X

    # ------------------------------------------------------------------ time domain
    def reconstruct(self, X, tau, omega):
        """Time signals of the DOFs held in ``X`` and their ``tau``-derivatives.

        .. math:: q(\\tau) = \\sum_j Q_j\\, \\phi_j(\\Omega \\tau / \\nu)

        Parameters
        ----------
        X : ndarray, shape (size,)
        tau : array_like, shape (m,)
        omega : float

        Returns
        -------
        q, dq : ndarray, shape (m, len(dofs))
        """
        Q = self._check_x(X).reshape(self.fourier.size, self.dofs.size)
        w = omega / self.fourier.nu
        q, dq = self.fourier.synthesize(Q, w * np.asarray(tau, dtype=float).ravel())
        return q, w * dq

    def _dof_position(self, dof):
        if dof is None:
            dof = self.system.mesh.dof if self.system.mesh is not None else int(self.dofs[0])
        pos = np.flatnonzero(self.dofs == dof)
        if pos.size == 0:
            raise ValueError(f"dof must be one of {self.dofs.tolist()}, got {dof!r}")
        return int(pos[0])

    def extrema(self, X, dof=None):
        """``(min, max)`` of DOF ``dof`` (default: the mesh DOF ``lam``, else the first)
        over the whole period ``nu T``, from a fine reconstruction."""
        Q = self._check_x(X).reshape(self.fourier.size, self.dofs.size)
        return self.fourier.extrema(Q[:, self._dof_position(dof)])

    def lam_min(self, X, dof=None):
        """Minimum of ``lam`` (or of ``dof``) over the period."""
        return self.extrema(X, dof)[0]

    def lam_max(self, X, dof=None):
        """Maximum of ``lam`` (or of ``dof``) over the period."""
        return self.extrema(X, dof)[1]
