"""Multi-harmonic balance with alternating frequency-time (AFT; Cameron & Griffin 1989;
docs: Theory, AFT).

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

**Tooth friction** (:class:`~hbgear.model.system.Friction`, ``mu > 0``) adds the term
:math:`\\mu\\, c(\\tau) F_n`, balanced the same way: its elastic part as extra elements,
its viscous part as a constant matrix times ``w X`` (:mod:`hbgear.hb.friction`).

**Condensation** (``condense=True``) eliminates the DOFs the nonlinear elements do not
read by an exact Schur complement per harmonic (:mod:`hbgear.hb.condensation`, with its
compiled form in :mod:`hbgear.hb._aft_kernel`); :meth:`HBProblem.expand` recovers the
full vector.

The module holds :class:`HBOptions` and :class:`HBProblem` (residual, Jacobian,
reconstruction and extrema); the friction helpers are re-exported here.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .condensation import (PENDING, bordered_newton, compiled_residual, condensed_residual,
                           kernel_applies, permuted_blocks, resolved_kernel)
from .._memory import check_memory
from .exact import ExactForce, supported
from .fourier import Fourier, SettingNames, _check_int, alias, default_samples, fourier_bytes
from .friction import FrictionAFT, active_friction, cell_averages, friction_factors  # noqa: F401
from .linear import Excitation, dynamic_stiffness, excitation_vector, modulation_samples


@dataclass(frozen=True)
class HBOptions(SettingNames):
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
    aft : {"sampled", "exact"}
        How the AFT forms the nonlinear force's harmonics are formed: from ``N`` time samples (any
        element kind), or in closed form between the located contact crossings
        (:mod:`hbgear.hb.exact`; piecewise-linear elements only, no friction), whose
        residual is smooth away from grazing and does not depend on ``N``.
    """

    H: int = 5
    nu: int = 1
    N: int | None = None
    condense: bool = False
    aft: str = "sampled"

    def __post_init__(self):
        H = _check_int("H", self.H, 1, "number of harmonics")
        nu = _check_int("nu", self.nu, 1, "sub-harmonic index")
        N = default_samples(H) if self.N is None else self.N
        N = Fourier(H, N, nu).N  # validates N against 4H + 1
        for name, value in (("H", H), ("nu", nu), ("N", N)):
            object.__setattr__(self, name, value)
        if not isinstance(self.condense, (bool, np.bool_)):
            raise ValueError(f"condense must be a bool, got {self.condense!r}")
        if self.aft not in AFT_FORMS:
            raise ValueError(f"aft must be one of {AFT_FORMS}, got {self.aft!r}")


AFT_FORMS = ("sampled", "exact")          # HBOptions.aft
AFT_CHOICES = AFT_FORMS + ("auto",)     # HBProblem's aft: "auto" is exact where it applies


def resolve_aft(system, aft):
    """The form of the AFT that ``aft`` names for ``system``: ``"auto"`` is ``"exact"`` when every
    element is piecewise linear and there is no tooth friction, else ``"sampled"``."""
    if aft not in AFT_CHOICES:
        raise ValueError(f"aft must be one of {AFT_CHOICES}, got {aft!r}")
    if aft == "auto":
        return "exact" if supported(system) and active_friction(system) is None else "sampled"
    if aft == "exact" and active_friction(system) is not None:
        raise ValueError("aft 'exact' does not cover tooth friction (mu > 0): use "
                         "aft='sampled'")
    return aft



def _element_arrays(system, dofs):
    W = np.array([e.direction[dofs] for e in system.elements]).reshape(-1, len(dofs))
    V = np.array([e.vector for e in system.elements]).reshape(-1, system.ndof)
    return W, V


# Dense (size x size) float64 matrices a frequency response holds at once for the Jacobian
# of the unknowns: the Jacobian, its LU factors and the continuation's bordered copy.
JACOBIAN_COPIES = 3


def hb_bytes(fourier, m):
    """Bytes of the dominant arrays of an :class:`HBProblem` of ``m`` DOFs on ``fourier``:
    ``JACOBIAN_COPIES`` dense Jacobians of the ``(2H+1) m`` unknowns and the Fourier tables
    (:func:`hbgear.hb.fourier.fourier_bytes`)."""
    size = fourier.size * m
    return JACOBIAN_COPIES * 8.0 * size * size + fourier_bytes(fourier.H, fourier.N)


class HBProblem:
    """The AFT harmonic-balance residual of a :class:`~hbgear.model.system.System`.

    Parameters
    ----------
    system : System
    harmonics : int
        Harmonics of ``Omega / nu`` (default 5; ``H`` in the equations, also accepted).
    subharmonic : int, optional
        Sub-harmonic index (``nu``, also accepted).
    samples : int, optional
        Time samples per base period (``N``, also accepted).
    condense : bool, optional
        Solve for the harmonics of the nonlinear DOFs only (exact Schur complement).
    aft : {"sampled", "exact", "auto"}, optional
        The nonlinear force's harmonics from ``N`` samples (default), or exact between the
        located contact crossings (:mod:`hbgear.hb.exact`); ``"auto"`` takes ``"exact"``
        where every element is piecewise linear and there is no friction.

    Attributes
    ----------
    dofs : ndarray of int
        The system DOFs held in ``X`` (all of them, or ``S`` when condensed).
    size : int
        ``(2H+1) len(dofs)``: the length of ``X``.
    full : HBProblem
        The uncondensed problem (``self`` when not condensed).
    """

    def __init__(self, system, harmonics=None, *, subharmonic=None, samples=None, condense=False,
                 aft="sampled", H=None, nu=None, N=None):
        H = alias("harmonics", harmonics, "H", H, 5)
        nu = alias("subharmonic", subharmonic, "nu", nu, 1)
        N = alias("samples", samples, "N", N)
        fr = active_friction(system)                 # mu = 0: the plain residual
        aft = resolve_aft(system, aft)
        self.options = HBOptions(H=H, nu=nu, N=N, condense=condense, aft=aft)
        self.system = system
        self.fourier = Fourier(self.options.H, self.options.N, self.options.nu)
        self.n = system.ndof
        all_dofs = np.arange(self.n)
        if condense:
            if not system.elements:
                raise ValueError("condense=True needs at least one nonlinear element, got none")
            W, _ = _element_arrays(system, all_dofs)
            read = np.any(W != 0.0, axis=0)
            if fr is not None:
                read |= fr.damping != 0.0          # the friction's normal load reads d . q'
            self.dofs = np.flatnonzero(read)
            self._L = all_dofs[~read]            # (sorted, as self.dofs)
            condense = bool(self._L.size)       # nothing to eliminate: the plain residual
            self.full = HBProblem(system, H, nu=nu, N=self.options.N, aft=aft)
        else:
            self.dofs, self._L, self.full = all_dofs, all_dofs[:0], self
        self.size = self.fourier.size * self.dofs.size
        check_memory("harmonics", self.options.H, hb_bytes(self.fourier, self.dofs.size),
                     f"the dense Jacobian of the {self.size} unknowns, its factorisation and "
                     "the continuation's bordered copy, and the Fourier tables")
        self._W, self._V = _element_arrays(system, self.dofs)
        self._mod = np.array([modulation_samples(e, self.fourier) for e in system.elements]
                             ).reshape(-1, self.fourier.N).T
        self._fric = None if fr is None else FrictionAFT(system, self.fourier, self.dofs,
                                                         self._W, self._V)
        j = np.arange(self.fourier.size)[:, None] * self.n
        self._posS = (j + self.dofs).ravel()
        groups = {}
        for i, e in enumerate(system.elements):
            groups.setdefault((e.kind, e.gap, e.direction.tobytes()), (e, []))[1].append(i)
        self._groups = list(groups.values())
        self._group_of = np.empty(len(system.elements), dtype=int)
        for j, (_, members) in enumerate(self._groups):
            self._group_of[members] = j
        self._excitation = Excitation(system, self.fourier)  # fails early if H cannot hold F
        self._exact = ExactForce(system, self.fourier) if aft == "exact" else None
        if condense:            # per-harmonic blocks with the DOFs permuted to (S, L)
            self._perm_blocks, self._modal = permuted_blocks(system, self.dofs, self._L,
                                                             self.fourier.H)
            perm = self._perm_blocks[3]
            self._Vp = self._V[:, perm]
            if self._fric is not None:
                self._fric.permute(perm)
        # the compiled condensed residual, loaded on first use where it pays
        # (hbgear._backend.use_compiled): PENDING until then, None where it cannot serve
        self._kernel = PENDING if condense and kernel_applies(self) else None
        resolved_kernel(self)

    def __repr__(self):
        o = self.options
        return (f"HBProblem({self.system.name!r}, H={o.H}, nu={o.nu}, N={o.N}, "
                f"condense={o.condense}, aft={o.aft!r})")

    # ------------------------------------------------------------------ nonlinear part
    def _check_x(self, X):
        X = np.asarray(X, dtype=float)
        if X.shape != (self.size,):
            raise ValueError(f"X must have shape ({self.size},), got {X.shape}")
        return X

    def _samples(self, Q):
        """``m_e g_e(u_e)`` and ``m_e g_e'(u_e)`` at the samples, each (N, E); elements that
        read the same input through the same ``g`` (the gear's mean and modulated mesh
        stiffness) share one evaluation."""
        U = self.fourier.E @ (Q @ self._W.T)                          # (N, E)
        if len(self._groups) == U.shape[1]:                           # nothing shared
            g, dg = np.empty_like(U), np.empty_like(U)
            for i, e in enumerate(self.system.elements):
                g[:, i], dg[:, i] = e.g(U[:, i]), e.dg(U[:, i])
        else:
            g = np.empty((U.shape[0], len(self._groups)))
            dg = np.empty_like(g)
            for j, (e, members) in enumerate(self._groups):
                g[:, j], dg[:, j] = e.g(U[:, members[0]]), e.dg(U[:, members[0]])
            g, dg = np.take(g, self._group_of, axis=1), np.take(dg, self._group_of, axis=1)
        return self._mod * g, self._mod * dg

    def _harmonics(self, Q):
        """Force harmonics ``(2H+1, E)`` and the Galerkin sums of the slopes ``(2 (2H+1), E)``
        (:meth:`~hbgear.hb.fourier.Fourier.galerkin_sums`), with the friction's columns when
        there is friction: from the samples, or exact (:class:`~hbgear.hb.exact.ExactForce`).
        """
        if self._exact is not None:
            return self._exact.harmonics(Q @ self._W.T)
        fo = self.fourier
        f, df = self._samples(Q)
        if self._fric is not None:
            f, df = self._fric.augment(f, df)
        return fo.E_inv @ f, fo._maps()[0] @ df

    def nonlinear(self, X):
        """Nonlinear force harmonics (all ``n`` rows) and their Jacobian.

        With friction this holds its elastic part only: the viscous part
        ``w K X`` (:class:`~hbgear.hb.friction.FrictionAFT`) depends on ``Omega``.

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
        fh, v = self._harmonics(Q)
        V, Vj, Wj = self._V, self._V, self._W
        if self._fric is not None:
            V, Vj, Wj = self._fric.V, self._fric.Vj, self._fric.Wj
        Rnl = fh @ V                                                 # (2H+1, n)
        Jnl = np.einsum("ejk,ea,eb->jakb", fo.galerkin_sums(v), Vj, Wj)
        return Rnl.ravel(), Jnl.reshape(fo.size * self.n, self.size)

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
        if self._L.size:
            _, R, J, dR = self._condensed(X, omega)
            return R, J, dR
        fo, sysm = self.fourier, self.system
        A, dA = dynamic_stiffness(sysm.M, sysm.C, sysm.K, fo, omega)
        F, dF = self._force(omega)
        Q = X.reshape(fo.size, self.n)
        fh, v = self._harmonics(Q)
        G = fo.galerkin_sums(v)
        fr = self._fric
        if fr is None:
            R = A @ X + (fh @ self._V).ravel() - F
            J = np.einsum("ejk,ea,eb->jakb", G, self._V, self._W)
            J = J.reshape(self.size, -1)
            J += A
            return R, J, dA @ X - dF
        w = omega / fo.nu
        KX = fr.K @ X
        R = A @ X + (fh @ fr.V).ravel() + w * KX - F
        J = np.einsum("ejk,ea,eb->jakb", G, fr.Vj, fr.Wj).reshape(self.size, -1)
        J += A + w * fr.K
        return R, J, dA @ X - dF + KX / fo.nu

    def _force(self, omega):
        """``F`` and ``dF/dOmega`` in the real layout, from the cached complex form."""
        return self._excitation.real(omega)

    def _condensed(self, Xs, omega):
        """``(X_full, R, dR/dX, dR/dOmega)`` of the condensed problem: the Schur complement
        of :func:`hbgear.hb.condensation.condensed_residual`, by the compiled kernel when
        there is one (:func:`~hbgear.hb.condensation.compiled_residual`)."""
        residual = condensed_residual if resolved_kernel(self) is None else compiled_residual
        X, R, J, dR = residual(self, Xs, omega)
        self._last_expanded = (Xs.copy(), float(omega), X)     # expand() at the same point
        return X, R, J, dR

    def bordered_newton(self, y_pred, t, scale, tol, xtol, max_iter):
        """The continuation corrector's Newton iteration, compiled where this problem's
        condensed residual runs compiled (:func:`hbgear.hb.condensation.bordered_newton`;
        ``NotImplemented`` otherwise)."""
        return bordered_newton(self, y_pred, t, scale, tol, xtol, max_iter)

    def expand(self, X, omega):
        """The full harmonic vector (all ``n`` DOFs) of a solution ``X`` of this problem.

        For a condensed problem the linear DOFs are recovered from
        :math:`X_L = -A_{LL}^{-1}(A_{LS} X_S + R^{nl}_L - F_L)`; otherwise ``X`` is returned.

        Returns
        -------
        ndarray, shape ((2H+1) n,)
        """
        X = self._check_x(X)
        if not self._L.size:
            return X.copy()
        last = getattr(self, "_last_expanded", None)
        if last is not None and last[1] == omega and np.array_equal(last[0], X):
            return last[2].copy()           # the residual was just evaluated here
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
            cached = self.__dict__.get("_default_position")
            if cached is not None:
                return cached
            dof = self.system.mesh.dof if self.system.mesh is not None else int(self.dofs[0])
            self._default_position = self._dof_position(dof)
            return self._default_position
        pos = np.flatnonzero(self.dofs == dof)
        if pos.size == 0:
            raise ValueError(f"dof must be one of {self.dofs.tolist()}, got {dof!r}")
        return int(pos[0])

    def extrema(self, X, dof=None, refine=True):
        """``(min, max)`` of DOF ``dof`` (default: the mesh DOF ``lam``, else the first)
        over the whole period ``nu T``, from a fine reconstruction.

        ``X`` may hold ``m`` solutions, shape ``(m, size)``: then two arrays of shape (m,).
        ``refine=False`` skips the Newton polish (see :meth:`Fourier.extrema`).
        """
        X = np.asarray(X, dtype=float)
        Q = self._check_x(X).reshape(self.fourier.size, self.dofs.size) if X.ndim == 1 else \
            X.reshape(X.shape[0], self.fourier.size, self.dofs.size)
        return self.fourier.extrema(Q[..., self._dof_position(dof)], refine)

    def lam_min(self, X, dof=None):
        """Minimum of ``lam`` (or of ``dof``) over the period."""
        return self.extrema(X, dof)[0]

    def lam_max(self, X, dof=None):
        """Maximum of ``lam`` (or of ``dof``) over the period."""
        return self.extrema(X, dof)[1]
