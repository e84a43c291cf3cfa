"""Exact reduction of Hill's eigenproblem to the part of the system the nonlinearity couples.

Linearised about a periodic solution, ``M q'' + C q' + K q + sum_e n_e s_e(tau) w_e^T q = 0``
(with friction also :math:`\\sum_a v_a \\mu a(\\tau) (\\sum_e s_e w_e^T q + d^T q')`, the
further couplings of :func:`coupling_pairs`)
with :math:`s_e = m_e g_e'(u_e)` is, in the state :math:`y = (q, q')`,

.. math::

    y' = \\big(A_0 + B\\, \\sigma(\\tau)\\, C\\big) y, \\qquad
    A_0 = \\begin{bmatrix} 0 & I \\\\ -M^{-1}K & -M^{-1}C \\end{bmatrix},\\quad
    B = \\begin{bmatrix} 0 \\\\ -M^{-1} [n_e] \\end{bmatrix},\\quad
    C = \\begin{bmatrix} [w_e]^T & 0 \\end{bmatrix},

with :math:`\\sigma = \\mathrm{diag}(s_e)`.  The controllable subspace
:math:`\\mathcal C = \\mathrm{span}\\{B, A_0 B, \\dots\\}` and the unobservable subspace
:math:`\\mathcal N` (the largest :math:`A_0`-invariant subspace in :math:`\\ker C`) are
invariant under :math:`A_0 + B\\sigma C` for every :math:`\\sigma` (Kalman 1963; e.g.
Antsaklis & Michel 2006, "Linear Systems", section 6.2), and so is the flag
:math:`0 \\subset \\mathcal C\\cap\\mathcal N \\subset \\mathcal C \\subset \\mathcal C+\\mathcal N
\\subset \\mathbb R^{2n}`.  In an orthonormal basis adapted to it the system matrix is block upper
triangular for all :math:`\\tau`; only the block on :math:`\\mathcal C/(\\mathcal C\\cap\\mathcal N)`
(of dimension ``r``, the order of a minimal realisation) varies in time, the other diagonal
blocks are those of :math:`A_0`.  So are the blocks of the (first-order) Hill matrix
:math:`\\mathcal A - w D\\otimes I`, whose spectrum is the union of

- the eigenvalues of :math:`A_0` on the time-invariant blocks (exact exponents), and
- the Hill spectrum of the ``r``-dimensional block
  :math:`y_r' = (U^T A_0 U + \\sum_e s_e(\\tau)\\, U^T B_e C_e U)\\, y_r`.

The first-order Galerkin truncation of the full state has the same spectrum as the
quadratic Hill problem of :mod:`hbgear.hb.hill` (the velocity harmonics equal
:math:`(\\lambda + wD)` times the position harmonics there), so the reduction changes
the cost, ``O((r (2H+1))^3)`` instead of ``O((2n (2H+1))^3)``, not the exponents.  For the
7-DOF gear ``r = 4`` (``lam`` and one combination of the bearings): a 60-dimensional
eigenproblem at 7 harmonics instead of 210.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _lapack
from ..model.system import cached_on
from .friction import active_friction, friction_factors

RANK_RTOL = 1e-9    # a Krylov or projection direction below this (relative to |A0|, |B|)
                    # counts as absent: weaker couplings move the exponents by about as much


@dataclass(frozen=True)
class Reduction:
    """The adapted basis of a system for Hill's method.

    Attributes
    ----------
    A0 : ndarray, shape (r, r)
        ``U^T A_0 U`` of the coupled block.
    BC : ndarray, shape (P, r, r)
        ``U^T B_p C_p U`` of every coupling of :func:`coupling_pairs` (the elements',
        then the friction's).
    lti_exponents : ndarray of complex, shape (2n - r,)
        Eigenvalues of ``A_0`` on the time-invariant blocks.
    r : int
    """

    A0: np.ndarray
    BC: np.ndarray
    lti_exponents: np.ndarray
    r: int


def eigvals(A):
    """Eigenvalues of a small real square matrix (LAPACK's ``dgeev``,
    :func:`hbgear._lapack.eigvals`); complex array."""
    if A.size == 0:
        return np.zeros(0, dtype=complex)
    return _lapack.eigvals(A)


def _orth(V, tol):
    """Orthonormal basis of the columns of V whose singular values exceed ``tol``."""
    if V.shape[1] == 0:
        return V
    U, s, _ = np.linalg.svd(V, full_matrices=False)
    return U[:, s > tol]


def _krylov(A, B, tol):
    """Orthonormal basis of span{B, A B, A^2 B, ...} (the controllability staircase)."""
    Q = _orth(B, tol * max(1.0, np.linalg.norm(B, 2)))
    new = Q
    scale = tol * max(1.0, np.linalg.norm(A, 2))
    while new.shape[1] and Q.shape[1] < A.shape[0]:
        V = A @ new
        for _ in range(2):                          # re-orthogonalise (Gram-Schmidt twice)
            V = V - Q @ (Q.T @ V)
        new = _orth(V, scale)
        Q = np.hstack([Q, new])
    return Q


def _complement(Q, n):
    """Orthonormal basis of the orthogonal complement of the orthonormal columns Q in R^n."""
    if Q.shape[1] == 0:
        return np.eye(n)
    U, _, _ = np.linalg.svd(Q, full_matrices=True)
    return U[:, Q.shape[1]:]


def coupling_pairs(system):
    """The time-varying couplings ``(b_p, c_p)`` of the linearised system, each a term
    :math:`-\\sigma_p(\\tau) M^{-1} b_p\\, c_p^T y` of :math:`y'`.

    The elements ``(n_e, [w_e, 0])`` (:math:`\\sigma = m_e g_e'`) come first; with friction
    (``mu > 0``) then its elastic part ``(v_a, [w_e, 0])`` for every factor ``a`` of
    :func:`hbgear.hb.friction.friction_factors` and every element ``e`` of the normal load
    (:math:`\\sigma = \\mu a\\, m_e g_e'`, factor-major), and its viscous part
    ``(v_a, [0, d])`` for every factor (:math:`\\sigma = \\mu a`): the friction reads
    ``q'`` too, which the first-order form holds as a state.

    Returns
    -------
    list of (ndarray (n,), ndarray (2n,))
    """
    z = np.zeros(system.ndof)
    pairs = [(e.vector, np.concatenate([e.direction, z])) for e in system.elements]
    fr = active_friction(system)
    if fr is not None:
        factors = friction_factors(fr)
        pairs += [(v, np.concatenate([system.elements[i].direction, z]))
                  for _, v in factors for i in fr.elements]
        pairs += [(v, np.concatenate([z, fr.damping])) for _, v in factors]
    return pairs


def _first_order(system):
    """``A_0``, ``B`` and ``C`` of the linearised system in the state ``(q, q')``, one
    column of ``B`` and row of ``C`` per coupling of :func:`coupling_pairs` (with friction
    its couplings too, so that the invariant subspaces hold them)."""
    n = system.ndof
    Minv = np.linalg.inv(system.M)
    A0 = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ system.K, -Minv @ system.C]])
    pairs = coupling_pairs(system)
    E = len(pairs)
    B = np.vstack([np.zeros((n, E)), -Minv @ np.array([b for b, _ in pairs]).reshape(E, n).T])
    C = np.array([c for _, c in pairs]).reshape(E, 2 * n)
    return A0, B, C


@dataclass(frozen=True)
class InvariantSplit:
    """The controllable subspace of a system, invariant under every linearisation.

    Along any trajectory the variational equation is :math:`y' = (A_0 + B \\sigma(\\tau) C) y`
    (``sigma`` the elements' slopes), and the controllable subspace
    :math:`\\mathcal C` of :math:`(A_0, B)` is invariant under it.  In the basis
    ``[basis, complement]`` the monodromy is block upper triangular,

    .. math::

        \\Phi = \\begin{bmatrix} \\Phi_{\\mathcal C} & * \\\\ 0 & e^{A_{22} T} \\end{bmatrix},
        \\qquad A_{22} = Q_\\perp^T A_0 Q_\\perp ,

    so its multipliers are those of :math:`\\Phi_{\\mathcal C} = Q^T \\Phi Q` (``c`` tangent
    columns started along ``basis`` instead of ``2n``) and :math:`e^{\\lambda T}` for the
    eigenvalues ``lambda`` of :math:`A_{22}` (``quotient_exponents``).

    Attributes
    ----------
    basis : ndarray, shape (2n, c)
        Orthonormal basis of :math:`\\mathcal C`.
    quotient_exponents : ndarray of complex, shape (2n - c,)
    """

    basis: np.ndarray
    quotient_exponents: np.ndarray

    def multipliers(self, phi_c, period):
        """All ``2n`` multipliers from ``phi_c = Q^T Phi Q`` (c, c) and the period."""
        return np.concatenate([eigvals(phi_c), np.exp(self.quotient_exponents * period)])


def invariant_split(system):
    """The :class:`InvariantSplit` of ``system``, or None where it saves nothing (the
    controllable subspace is the whole state space) or does not apply (tooth friction:
    its linearisation reads the velocities, outside the ``B sigma C`` form above)."""
    if getattr(system, "friction", None) is not None or not system.elements:
        return None
    A0, B, _ = _first_order(system)
    Qc = _krylov(A0, B, RANK_RTOL)
    if Qc.shape[1] >= A0.shape[0]:
        return None
    Qp = _complement(Qc, A0.shape[0])
    return InvariantSplit(basis=Qc, quotient_exponents=np.linalg.eigvals(Qp.T @ A0 @ Qp))


EXPM_COND_MAX = 1e8   # eigenvector condition number above which e^{A T} is taken by scipy's expm


@dataclass(frozen=True)
class ObservableSplit:
    """The unobservable subspace of a system, on which every linearisation is ``A_0``.

    The unobservable subspace :math:`\\mathcal N` of :math:`(A_0, C)` (the largest
    :math:`A_0`-invariant subspace in :math:`\\ker C`) holds directions the elements do not
    read at any time: from :math:`v \\in \\mathcal N`, :math:`e^{A_0 t} v` solves the
    variational equation :math:`y' = (A_0 + B\\sigma(\\tau)C)\\,y` for every :math:`\\sigma`
    (its ``C y`` vanishes), so along any trajectory :math:`\\Phi(T) v = e^{A_0 T} v`.  With
    orthonormal bases ``Qo`` of :math:`\\mathcal N^\\perp` (the observable subspace) and
    ``Qn`` of :math:`\\mathcal N`,

    .. math::

        \\Phi(T) = \\Phi(T) Q_o Q_o^T + Q_n\\, e^{A_{nn} T} Q_n^T, \\qquad
        A_{nn} = Q_n^T A_0 Q_n ,

    so the full monodromy needs only ``o`` tangent columns started along ``Qo`` (4 of 14
    on the gear) and the exponential of the time-invariant block.

    Attributes
    ----------
    basis : ndarray, shape (2n, o)
        ``Qo``.
    null_basis : ndarray, shape (2n, 2n - o)
        ``Qn``.
    """

    basis: np.ndarray
    null_basis: np.ndarray
    _A: np.ndarray
    _eig: tuple | None

    def exp_null(self, t):
        """:math:`e^{A_{nn} t}`."""
        if self._eig is None:
            from scipy.linalg import expm
            return expm(self._A * t)
        lam, V, Vi = self._eig
        return ((V * np.exp(lam * t)) @ Vi).real

    def null_part(self, t):
        """:math:`Q_n e^{A_{nn} t} Q_n^T` (2n, 2n), the flow on the unobservable subspace."""
        if self._eig is None:
            Qn = self.null_basis
            return (Qn @ self.exp_null(t)) @ Qn.T
        lam, V, Vi = self._eig
        if "_WZ" not in self.__dict__:      # Qn V and V^-1 Qn^T, once
            object.__setattr__(self, "_WZ", (self.null_basis @ V, Vi @ self.null_basis.T))
        W, Z = self._WZ
        return ((W * np.exp(lam * t)) @ Z).real

    def periodic_null(self, x1, t):
        """The unobservable part ``z`` (2n,) of the periodic state whose motion over ``t``
        from its observed part alone (no unobservable part) ends at ``x1``: the map is
        affine in ``z``, ``Qn^T x(t) = e^{A_nn t} Qn^T z + Qn^T x1``, so
        :math:`z = Q_n (I - e^{A_{nn} t})^{-1} Q_n^T x_1` (every eigenvalue of ``A_nn`` with
        a negative real part makes ``I - e^{A_nn t}`` invertible)."""
        if self._eig is None:
            Qn = self.null_basis
            E = self.exp_null(t)
            return Qn @ np.linalg.solve(np.eye(E.shape[0]) - E, Qn.T @ x1)
        lam = self._eig[0]
        self.null_part(0.0)                      # (makes the cached factors)
        W, Z = self._WZ
        return (W @ ((Z @ x1) / (1.0 - np.exp(lam * t)))).real

    def null_parts(self, ts):
        """:meth:`null_part` at each instant of ``ts``, shape (len(ts), 2n, 2n), in one
        product where the block is diagonalisable."""
        ts = np.asarray(ts, dtype=float)
        if self._eig is None:
            return np.array([self.null_part(t) for t in ts])
        self.null_part(0.0)                      # (makes the cached factors)
        W, Z = self._WZ
        E = np.exp(np.outer(ts, self._eig[0]))   # (q, m)
        return ((W[None] * E[:, None, :]) @ Z).real

    def monodromy(self, cols, t):
        """The full ``Phi(t)`` (2n, 2n) from ``cols = Phi(t) Qo`` (2n, o)."""
        return cols @ self.basis.T + self.null_part(t)

    @property
    def null_exponents(self):
        """The eigenvalues of :math:`A_{nn}` (2n - o,), complex: the Floquet exponents of
        the unobservable part, the same along every motion (computed once)."""
        if "_null_exponents" not in self.__dict__:
            lam = self._eig[0] if self._eig is not None else _lapack.eigvals(self._A)
            object.__setattr__(self, "_null_exponents", np.asarray(lam, dtype=complex))
        return self.__dict__["_null_exponents"]


def observable_split(system):
    """The :class:`ObservableSplit` of ``system``, or None where it saves nothing (every
    direction is observed) or is not used (tooth friction).  Computed once per system
    (kept on the object: a system is immutable)."""
    return cached_on(system, "_observable_split", _observable_split)


def _observable_split(system):
    if getattr(system, "friction", None) is not None or not system.elements:
        return None
    A0, _, C = _first_order(system)
    Qo = _krylov(A0.T, C.T, RANK_RTOL)
    if Qo.shape[1] >= A0.shape[0]:
        return None
    Qn = _complement(Qo, A0.shape[0])
    A = Qn.T @ A0 @ Qn
    lam, V = np.linalg.eig(A)
    eig = None
    if np.all(np.isfinite(lam)) and np.linalg.cond(V) <= EXPM_COND_MAX:
        eig = (lam, V, np.linalg.inv(V))
    return ObservableSplit(basis=Qo, null_basis=Qn, _A=A, _eig=eig)


def reduce_system(system):
    """The :class:`Reduction` of ``system`` (independent of the solution and of ``Omega``).

    Returns
    -------
    Reduction
    """
    n = system.ndof
    A0, B, C = _first_order(system)
    E = B.shape[1]                                   # the couplings of coupling_pairs
    Qc = _krylov(A0, B, RANK_RTOL)                   # controllable subspace
    Qo = _krylov(A0.T, C.T, RANK_RTOL)               # observable subspace = N^perp
    # split C into C cap N (orthogonal to the observable subspace) and the coupled part U
    if Qc.shape[1] and Qo.shape[1]:
        _, s, Vt = np.linalg.svd(Qo.T @ Qc)
        r = int(np.sum(s > RANK_RTOL))
        Z = Vt.T
    else:
        r, Z = 0, np.eye(Qc.shape[1])
    U = Qc @ Z[:, :r]
    U1 = Qc @ Z[:, r:]                               # C cap N
    Qn = _complement(Qo, 2 * n)                      # N
    U3 = _orth(Qn - Qc @ (Qc.T @ Qn), RANK_RTOL)     # (C + N) minus C
    U4 = _complement(np.hstack([Qc, U3]), 2 * n)     # the rest
    lti = np.concatenate([np.linalg.eigvals(V.T @ A0 @ V) for V in (U1, U3, U4) if V.shape[1]]
                         or [np.zeros(0, dtype=complex)])
    BC = np.array([np.outer(U.T @ B[:, i], C[i] @ U) for i in range(E)]).reshape(E, r, r)
    return Reduction(A0=U.T @ A0 @ U, BC=BC, lti_exponents=lti.astype(complex), r=r)


def reduced_hill_matrix(reduction, galerkin, D, w):
    """The first-order Hill matrix ``I (x) A0_r + sum_e G_e (x) BC_e - w D (x) I_r``.

    Parameters
    ----------
    reduction : Reduction
    galerkin : ndarray, shape (P, 2H+1, 2H+1)
        Galerkin matrices of the multiplications by ``sigma_p(theta)`` (or any element
        blocks ``A_e`` of a Jacobian ``A(w) + sum_e A_e (x) n_e w_e^T``: the DF's).
    D : ndarray, shape (2H+1, 2H+1)
        The derivative operator (:attr:`Fourier.D`, truncated).
    w : float
        ``Omega / nu``.

    Returns
    -------
    ndarray, shape ((2H+1) r, (2H+1) r)
        Harmonic-major, like the solution vectors.
    """
    r, size = reduction.r, D.shape[0]
    I = np.eye(size)
    out = np.einsum("jk,ab->jakb", I, reduction.A0) - w * np.einsum("jk,ab->jakb", D, np.eye(r))
    out += np.einsum("ejk,eab->jakb", galerkin, reduction.BC)
    return out.reshape(size * r, size * r)
