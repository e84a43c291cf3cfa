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

**Tooth friction** (:class:`~hbgear.model.system.Friction`, ``mu > 0``).  The term
:math:`\\mu\\, c(\\tau) F_n` on the left-hand side, :math:`c = A(\\phi) v_A + \\beta(\\phi) v_B`,
:math:`F_n = \\sum_{e \\in E_f} m_e g_e(u_e) + d\\cdot q'`, is balanced the same way: at
the samples the mesh phase is :math:`\\phi_j = \\mathrm{frac}(\\nu\\theta_j / 2\\pi)`, the
velocity is :math:`q'_j = w (E D Q)_j` and

.. math::

    R_f = \\sum_a \\big(E^{-1} (\\mu a \\textstyle\\sum_{e\\in E_f} f_e)\\big) \\otimes v_a
        + w \\sum_a (G_a D) \\otimes (v_a d^T)\\, X,
    \\qquad G_a = E^{-1}\\operatorname{diag}(\\mu a(\\phi_j)) E,

``a`` running over ``A`` and ``beta`` (``beta`` is dropped when ``v_B = 0``, the miter
pair).  The elastic part is an element ``mu a f_e`` along ``v_a`` (its Jacobian the AFT
of ``mu a m_e g_e'``), the viscous part a linear time-varying damping whose
Jacobian is the constant matrix ``w sum_a (G_a D) (x) v_a d^T`` and whose
:math:`\\partial/\\partial\\Omega` is that matrix times ``X / nu``.

``A`` jumps (at the pitch point and where a pair enters or leaves), so the friction
force is discontinuous in time: its harmonics decay like ``1/k`` and the truncation
converges slowly in ``H`` (Gibbs; ``lam``, two integrations away, converges faster:
on the ``bevel_dimensional`` preset at ``Omega = 0.3`` its extremes are off the shooting
orbit by 8e-5 at ``H = 5``, 1e-5 at 10, 4e-6 at 15, 1e-6 at 20,
``tests/test_hb_friction.py``).  Point samples would place each jump only to within a cell,
an ``O(1/N)`` error (4e-5 at ``H = 15, N = 512``, 1.5e-5 at 2048); the samples of ``A`` and
``beta`` are therefore cell averages (:func:`cell_averages`), ``O(1/N^2)``, and the friction
then needs no more samples than the dead zone's kink: the default ``N``
(:func:`default_samples`) stays.

**Condensation** (``condense=True``).  The nonlinear elements read only the DOFs
``S`` in the support of their directions (the gear: ``lam``; the friction adds the
support of ``d``, ``lam`` again); the other DOFs ``L`` enter linearly (the friction
force acts on all DOFs, but only through ``R^{nl}_L(X_S)``).  Per harmonic the Schur complement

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

from .fourier import Fourier, _check_int, alias, default_samples
from .linear import (Excitation, dynamic_stiffness, excitation_vector, modulation_samples,
                     real_block_diagonal, to_complex, to_real)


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

    @property
    def harmonics(self):
        """``H``."""
        return self.H

    @property
    def subharmonic(self):
        """``nu``."""
        return self.nu

    @property
    def samples(self):
        """``N``."""
        return self.N

    def __post_init__(self):
        H = _check_int("H", self.H, 1, "number of harmonics")
        nu = _check_int("nu", self.nu, 1, "sub-harmonic index")
        N = default_samples(H) if self.N is None else self.N
        N = Fourier(H, N, nu).N  # validates N against 4H + 1
        for name, value in (("H", H), ("nu", nu), ("N", N)):
            object.__setattr__(self, name, value)
        if not isinstance(self.condense, (bool, np.bool_)):
            raise ValueError(f"condense must be a bool, got {self.condense!r}")


MODAL_COND_MAX = 1e6    # eigenvector condition number above which the linear DOFs' dynamic
                        # stiffness is inverted directly (the modal form would lose digits)


def _modal_inverse(M, C, K):
    """``(lambda, P, Q)`` with :math:`(s^2 M + s C + K)^{-1} = P\\,\\mathrm{diag}(1/(s -
    \\lambda))\\, Q` for every ``s``, from the eigenvectors ``V`` of the first-order matrix
    :math:`A = [[0, I], [-M^{-1}K, -M^{-1}C]]`: ``P = [I 0] V``, ``Q = V^{-1} [0; M^{-1}]``
    (:math:`(sI - A)^{-1}` in modal form).  None when ``V`` is ill-conditioned (a
    defective or nearly defective pencil): the caller inverts per harmonic then."""
    l = M.shape[0]
    if l == 0:
        return None
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((l, l)), np.eye(l)], [-Minv @ K, -Minv @ C]])
    lam, V = np.linalg.eig(A)
    if not np.isfinite(lam).all() or np.linalg.cond(V) > MODAL_COND_MAX:
        return None
    Q = np.linalg.solve(V, np.vstack([np.zeros((l, l)), Minv]))
    return lam, V[:l].copy(), Q


def _element_arrays(system, dofs):
    W = np.array([e.direction[dofs] for e in system.elements]).reshape(-1, len(dofs))
    V = np.array([e.vector for e in system.elements]).reshape(-1, system.ndof)
    return W, V


def active_friction(system):
    """The system's :class:`~hbgear.model.system.Friction` when it acts (``mu > 0``), else None."""
    fr = getattr(system, "friction", None)
    return fr if fr is not None and fr.mu != 0 else None


def friction_factors(friction):
    """The factors of the friction direction ``c = A v_A + beta v_B`` that act:
    ``[("A", v_A)]``, plus ``("beta", v_B)`` unless ``v_B = 0`` (the miter pair)."""
    out = [("A", friction.vector_a)]
    if np.any(friction.vector_b != 0.0):
        out.append(("beta", friction.vector_b))
    return out


def cell_averages(friction, fourier):
    """``A`` and ``beta`` averaged over the sample cells
    :math:`[\\theta_j - \\pi/N, \\theta_j + \\pi/N]`, shape (N,) each.

    Point samples of a jump place it only to within a cell: the AFT of ``A F_n`` is then
    off by ``O(1/N)``.  The cell average weights the two sides of a jump by the parts of
    the cell they cover, which is the midpoint rule with the jump resolved: ``O(1/N^2)``
    for the product with a smooth ``F_n``.  Away from the jumps (``A`` constant,
    ``beta`` linear on the cell) the average is the point value.
    """
    nu, N = fourier.nu, fourier.N
    half = 0.5 * nu / N                                  # half a cell, in mesh phase
    centre = nu * np.arange(N) / N
    lo, hi = centre - half, centre + half
    ph = np.array(friction.phases)
    cuts = (np.arange(np.floor(lo.min()) - 1, np.ceil(hi.max()) + 1)[:, None] + ph).ravel()
    A = np.empty(N)
    beta = np.empty(N)
    for j in range(N):
        inner = cuts[(cuts > lo[j]) & (cuts < hi[j])]
        edges = np.concatenate([[lo[j]], inner, [hi[j]]])
        mid, width = 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)
        a, b = friction.coefficients(2.0 * np.pi * mid, 1.0)   # tau = 2 pi phi at Omega = 1
        A[j], beta[j] = (a @ width, b @ width) / (hi[j] - lo[j])   # exact: linear pieces
    return A, beta


class FrictionAFT:
    """The friction term of :class:`HBProblem` as AFT arrays, built once per problem.

    ``A`` and ``beta`` depend on the phase only, so their samples
    :math:`a(\\phi_j)`, :math:`\\phi_j = \\mathrm{frac}(\\nu\\theta_j/2\\pi)`, are fixed.
    The elastic part enters as extra elements: one force ``mu a sum_e f_e`` along
    ``v_a`` per factor ``a`` (residual), and one Jacobian column ``mu a m_e g_e'`` along
    ``(v_a, w_e)`` per factor and element of the normal load.  The viscous part is
    ``w K X`` with the constant matrix

    .. math:: K = \\sum_a (G_a D) \\otimes (v_a d_S^T), \\qquad
              G_a = E^{-1}\\operatorname{diag}(\\mu a(\\phi_j)) E .

    Parameters
    ----------
    system : System
        With a :class:`~hbgear.model.system.Friction`, ``mu > 0``.
    fourier : Fourier
    dofs : ndarray of int
        The DOFs the problem holds (``d`` must vanish off them).
    W : ndarray, shape (E, len(dofs))
    V : ndarray, shape (E, n)
        The elements' directions (restricted to ``dofs``) and vectors.

    Attributes
    ----------
    factors : ndarray, shape (N, F)
        ``mu a(phi_j)`` for ``a = A`` (and ``beta`` when ``v_B != 0``).
    V : ndarray, shape (E + F, n)
        Force vectors of the residual's elements, the friction's last.
    Vj, Wj : ndarray, shape (E + F |E_f|, n) and (E + F |E_f|, len(dofs))
        Vectors and directions of the Jacobian's columns.
    K : ndarray, shape ((2H+1) n, (2H+1) len(dofs))
    """

    def __init__(self, system, fourier, dofs, W, V):
        fr = system.friction
        if np.any(np.delete(fr.damping, dofs) != 0.0):
            raise ValueError("the friction damping d reads DOFs the problem does not hold")
        samples = dict(zip(("A", "beta"), cell_averages(fr, fourier)))
        pairs = [(samples[name], v) for name, v in friction_factors(fr)]
        self.factors = fr.mu * np.column_stack([a for a, _ in pairs])          # (N, F)
        Va = np.array([v for _, v in pairs])                                   # (F, n)
        self.elements = np.array(fr.elements, dtype=int)
        ne = self.elements.size
        self.V = np.vstack([V, Va])
        self.Vj = np.vstack([V, np.repeat(Va, ne, axis=0)])
        self.Wj = np.vstack([W, np.tile(W[self.elements], (len(pairs), 1))])
        G = fourier.galerkin(self.factors) @ fourier.D                         # (F, 2H+1, 2H+1)
        d = fr.damping[dofs]
        self.K = np.einsum("ajk,ax,y->jxky", G, Va, d).reshape(fourier.size * system.ndof,
                                                               fourier.size * len(dofs))

    def augment(self, f, df):
        """The element samples ``f, df`` (N, E) with the friction's columns appended:
        ``(N, E + F)`` and ``(N, E + F |E_f|)``."""
        fn = f[:, self.elements].sum(axis=1)
        a = self.factors
        dfr = (a[:, :, None] * df[:, None, self.elements]).reshape(a.shape[0], -1)
        return np.hstack([f, fn[:, None] * a]), np.hstack([df, dfr])

    def permute(self, perm):
        """Arrays of the condensed residual: vectors with the DOFs in the order ``perm``
        and ``K`` in the per-harmonic complex form, rows permuted, shape (H+1, n, size)."""
        self.Vp, self.Vpj = self.V[:, perm], self.Vj[:, perm]
        size = self.K.shape[1]
        self.Kc = to_complex(self.K.reshape(-1, len(perm), size))[:, perm, :]


def _compiled_condensed(problem):
    """``(kernel, arguments)`` of the compiled condensed residual for ``problem``, or None
    where the numpy form must serve: without numba (or with the ``scipy`` backend of
    :mod:`hbgear.timedomain.backend` selected), without the modal inverse of the linear
    DOFs, with an element kind the kernel does not know, or with friction (the kernel
    has no friction term)."""
    from .._backend import get_backend
    from . import _aft_kernel
    if problem._modal is None or get_backend() != "numba" or problem._fric is not None:
        return None
    if any(e.kind not in _aft_kernel.KIND_CODES for e in problem.system.elements):
        return None                                 # (every kind of the table is known today)
    fn = _kernel_function()
    fo = problem.fourier
    dft, idx1, idx2, weight = fo._galerkin_tables()
    K, kC, k2M, perm = problem._perm_blocks
    lam, Pm, Qm = problem._modal
    exc = problem._excitation
    powers = np.array(sorted(exc.terms), dtype=np.int64)
    Fterms = np.array([exc.terms[p][:, perm] for p in powers], dtype=complex).reshape(
        powers.size, fo.H + 1, problem.n)
    groups = problem._groups
    args = (np.ascontiguousarray(fo.E), np.ascontiguousarray(fo.E_inv), np.ascontiguousarray(dft),
            np.ascontiguousarray(idx1, dtype=np.int64), np.ascontiguousarray(idx2, dtype=np.int64),
            np.ascontiguousarray(weight.ravel()),
            np.ascontiguousarray(np.array([e.direction[problem.dofs] for e, _ in groups]).T),
            np.array([e.code for e, _ in groups], dtype=np.int64),
            np.array([float(e.gap) for e, _ in groups]),
            np.ascontiguousarray(problem._group_of, dtype=np.int64),
            np.ascontiguousarray(problem._mod), np.ascontiguousarray(problem._W),
            np.ascontiguousarray(problem._Vp), np.ascontiguousarray(K, dtype=float),
            np.ascontiguousarray(kC, dtype=float), np.ascontiguousarray(k2M, dtype=float),
            np.ascontiguousarray(lam, dtype=complex), np.ascontiguousarray(Pm, dtype=complex),
            np.ascontiguousarray(Qm, dtype=complex),
            np.ascontiguousarray(exc.mean[:, perm], dtype=complex), powers, Fterms,
            np.ascontiguousarray(perm, dtype=np.int64))
    return fn, args


_KERNEL = []


def _kernel_function():
    """The numba-compiled :func:`hbgear.hb._aft_kernel.condensed` (compiled, or loaded from
    numba's cache, once)."""
    if not _KERNEL:
        import numba

        from .._backend import jit_functions
        from ..model import elements
        from . import _aft_kernel
        # numba freezes globals at compile time: the jitted characteristic must be in
        # place (inlined into the loop) before the kernel compiles; the cache is keyed on
        # the element table's file too
        _aft_kernel.characteristic = numba.njit(inline="always", nogil=True)(
            elements.characteristic)
        jit_functions(_aft_kernel, ("condensed",), sources=[elements.__file__])
        _KERNEL.append(_aft_kernel.condensed)
    return _KERNEL[0]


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
                 H=None, nu=None, N=None):
        H = alias("harmonics", harmonics, "H", H, 5)
        nu = alias("subharmonic", subharmonic, "nu", nu, 1)
        N = alias("samples", samples, "N", N)
        fr = active_friction(system)                 # mu = 0: the plain residual
        self.options = HBOptions(H=H, nu=nu, N=N, condense=condense)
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
            self._L = np.setdiff1d(all_dofs, self.dofs)
            condense = bool(self._L.size)       # nothing to eliminate: the plain residual
            self.full = HBProblem(system, H, nu=nu, N=self.options.N)
        else:
            self.dofs, self._L, self.full = all_dofs, all_dofs[:0], self
        self.size = self.fourier.size * self.dofs.size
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
        if condense:            # per-harmonic blocks with the DOFs permuted to (S, L)
            perm = np.concatenate([self.dofs, self._L])
            k = np.arange(self.fourier.H + 1, dtype=float)[:, None, None]
            P = np.ix_(perm, perm)
            self._perm_blocks = (system.K[P], k * system.C[P], k * k * system.M[P], perm)
            self._Vp = self._V[:, perm]
            if self._fric is not None:
                self._fric.permute(perm)
            self._modal = _modal_inverse(*(m[P][self.dofs.size:, self.dofs.size:]
                                           for m in (system.M, system.C, system.K)))
        self._kernel = _compiled_condensed(self) if condense else None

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

    def nonlinear(self, X):
        """Nonlinear force harmonics (all ``n`` rows) and their Jacobian.

        With friction this holds its elastic part only: the viscous part
        ``w K X`` (:class:`FrictionAFT`) depends on ``Omega``.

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
        f, df = self._samples(Q)
        V, Vj, Wj = self._V, self._V, self._W
        if self._fric is not None:
            f, df = self._fric.augment(f, df)
            V, Vj, Wj = self._fric.V, self._fric.Vj, self._fric.Wj
        Rnl = (fo.E_inv @ f) @ V                                     # (2H+1, n)
        Jnl = np.einsum("ejk,ea,eb->jakb", fo.galerkin(df), Vj, Wj)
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
        f, df = self._samples(Q)
        fr = self._fric
        if fr is None:
            R = A @ X + ((fo.E_inv @ f) @ self._V).ravel() - F
            J = np.einsum("ejk,ea,eb->jakb", fo.galerkin(df), self._V, self._W)
            J = J.reshape(self.size, -1)
            J += A
            return R, J, dA @ X - dF
        f, df = fr.augment(f, df)
        w = omega / fo.nu
        KX = fr.K @ X
        R = A @ X + ((fo.E_inv @ f) @ fr.V).ravel() + w * KX - F
        J = np.einsum("ejk,ea,eb->jakb", fo.galerkin(df), fr.Vj, fr.Wj).reshape(self.size, -1)
        J += A + w * fr.K
        return R, J, dA @ X - dF + KX / fo.nu

    def _force(self, omega):
        """``F`` and ``dF/dOmega`` in the real layout, from the cached complex form."""
        return self._excitation.real(omega)

    def _condensed(self, Xs, omega):
        """``(X_full, R, dR/dX, dR/dOmega)`` of the condensed problem, per harmonic in the
        complex form of :mod:`hbgear.hb.linear` (the linear DOFs first permuted to the end).
        With ``G_k = Z_{SL} Z_{LL}^{-1}`` the Schur complement of harmonic k is

        .. math::

            R_{c,k} = (Z_{SS} - G_k Z_{LS}) x_{S,k} + (r_S - G_k r_L)_k - (F_S - G_k F_L)_k,
            \\qquad x_{L,k} = -Z_{LL}^{-1}(Z_{LS} x_{S,k} + r_{L,k} - F_{L,k}),

        ``r`` the nonlinear force harmonics; the Jacobian mixes the rows of the nonlinear
        Jacobian by the same ``G_k``, and ``dR/dOmega`` is the Schur complement of the full
        ``dA/dOmega X - dF/dOmega`` at the recovered ``x_L`` (implicit function theorem).
        """
        fo, ns = self.fourier, self.dofs.size
        K, kC, k2M, perm = self._perm_blocks
        Q = Xs.reshape(fo.size, ns)
        if self._kernel is not None:
            return self._compiled_residual(Q, Xs, omega)
        f, df = self._samples(Q)
        Vp, W = self._Vp, self._W
        fr = self._fric
        if fr is not None:
            f, df = fr.augment(f, df)
            Vp, Vpj, W = fr.Vp, fr.Vpj, fr.Wj
        w = omega / fo.nu
        Z = K + (1j * w) * kC - (w * w) * k2M                       # (H+1, n, n), S first
        F, dF = self._excitation(omega)
        F, dF = F[:, perm], dF[:, perm]
        xs = to_complex(Q)
        r0 = Z[:, :, :ns] @ xs[:, :, None]
        r0 = r0[:, :, 0] + to_complex(fo.E_inv @ f) @ Vp - F        # residual with x_L = 0
        if fr is not None:
            KX = fr.Kc @ Xs                                          # (H+1, n), viscous friction
            r0 += w * KX
        if self._modal is None:
            Zi = np.linalg.inv(Z[:, ns:, ns:])
        else:                                                        # Z_LL(i k w)^{-1}
            lam, Pm, Qm = self._modal
            d = 1.0 / ((1j * w) * np.arange(fo.H + 1)[:, None] - lam[None, :])
            Zi = (Pm[None] * d[:, None, :]) @ Qm
        G = Z[:, :ns, ns:] @ Zi                                      # (H+1, |S|, l)
        rl = r0[:, ns:, None]
        xl = -(Zi @ rl)[:, :, 0]
        R = r0[:, :ns] - (G @ rl)[:, :, 0]
        schur = Z[:, :ns, :ns] - G @ Z[:, ns:, :ns]
        Vj = Vp if fr is None else Vpj
        Vt = Vj[:, :ns].T - G @ Vj[:, ns:].T                         # (H+1, |S|, E)
        rows = to_complex(fo.galerkin(df).transpose(1, 0, 2))        # (H+1, E, 2H+1)
        rows = (rows[:, :, :, None] * W[None, :, None, :]).reshape(fo.H + 1, -1, self.size)
        Jc = Vt @ rows
        if fr is not None:                    # the viscous friction's rows, mixed the same way
            Jc += w * (fr.Kc[:, :ns] - G @ fr.Kc[:, ns:])
        J = real_block_diagonal(schur) + to_real(Jc).reshape(self.size, self.size)
        x = np.concatenate([xs, xl], axis=1)
        dZ = (1j * kC - (2.0 * w) * k2M) / fo.nu
        dfull = (dZ @ x[:, :, None])[:, :, 0] - dF
        if fr is not None:
            dfull += KX / fo.nu
        dR = dfull[:, :ns] - (G @ dfull[:, ns:, None])[:, :, 0]
        X = np.empty((fo.size, self.n))
        X[:, perm] = to_real(x)
        X = X.ravel()
        self._last_expanded = (Xs.copy(), float(omega), X)     # expand() at the same point
        return X, to_real(R).ravel(), J, to_real(dR).ravel()

    def _compiled_residual(self, Q, Xs, omega):
        """:meth:`_condensed` by the compiled kernel (:mod:`hbgear.hb._aft_kernel`)."""
        fn, args = self._kernel
        fo = self.fourier
        X = np.empty((fo.size, self.n))
        R, dR = np.empty(self.size), np.empty(self.size)
        J = np.empty((self.size, self.size))
        fn(Q, float(omega), float(fo.nu), *args, X, R, J, dR)
        X = X.reshape(-1)
        self._last_expanded = (Xs.copy(), float(omega), X)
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
