"""Exact condensation of the AFT residual of :class:`hbgear.hb.aft.HBProblem` onto the
DOFs its nonlinear elements read (``condense=True``), and the glue to its compiled form
(:mod:`hbgear.hb._aft_kernel`).

The nonlinear elements read only the DOFs ``S`` in the support of their directions
(the gear: ``lam``; the friction adds the support of ``d``, ``lam`` again); the other
DOFs ``L`` enter linearly (the friction force acts on all DOFs, but only through
``R^{nl}_L(X_S)``).  Per harmonic the Schur complement

.. math::

    R_c(X_S) = R_S - A_{SL} A_{LL}^{-1} R_L , \\qquad
    X_L = -A_{LL}^{-1}\\,\\big(A_{LS} X_S + R^{nl}_L(X_S) - F_L\\big)

eliminates ``X_L`` exactly; :meth:`~hbgear.hb.aft.HBProblem.expand` recovers the full
vector.  The same Schur complement applied to the full Jacobian and to
:math:`\\partial R/\\partial\\Omega` (implicit function theorem, with ``R_L = 0``
at the recovered ``X_L``) gives the condensed derivatives.

The module holds :func:`permuted_blocks` (the per-harmonic matrices with the DOFs
ordered ``(S, L)``, and the modal form of :math:`A_{LL}^{-1}`), :func:`condensed_residual`
(the numpy form), :func:`compiled_condensed` and :func:`compiled_residual` (the numba
kernel's arguments and its call).  The functions read the arrays a problem holds and
import nothing of :mod:`hbgear.hb.aft`.
"""
from __future__ import annotations

import math

import numpy as np

from .._backend import use_compiled
from .linear import Excitation, add_real_block_diagonal, to_complex, to_real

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



def permuted_blocks(system, S, L, H):
    """The per-harmonic blocks of the condensed residual, the DOFs permuted to ``(S, L)``.

    Parameters
    ----------
    system : System
    S, L : ndarray of int
        The DOFs kept and the DOFs eliminated.
    H : int
        Harmonics.

    Returns
    -------
    blocks : tuple
        ``(K, k C, k^2 M, perm)``: ``K`` of shape (n, n), ``k C`` and ``k^2 M`` of shape
        (H+1, n, n) for the harmonics ``k = 0..H``, rows and columns in the order ``perm``.
    modal : tuple or None
        :func:`_modal_inverse` of the ``L`` block.
    """
    perm = np.concatenate([S, L])
    k = np.arange(H + 1, dtype=float)[:, None, None]
    P = np.ix_(perm, perm)
    blocks = (system.K[P], k * system.C[P], k * k * system.M[P], perm)
    modal = _modal_inverse(*(m[P][S.size:, S.size:] for m in (system.M, system.C, system.K)))
    return blocks, modal


def condensed_residual(problem, Xs, omega):
    """``(X_full, R, dR/dX, dR/dOmega)`` of the condensed ``problem``, per harmonic in the
    complex form of :mod:`hbgear.hb.linear` (the linear DOFs first permuted to the end).
    With ``G_k = Z_{SL} Z_{LL}^{-1}`` the Schur complement of harmonic k is

    .. math::

        R_{c,k} = (Z_{SS} - G_k Z_{LS}) x_{S,k} + (r_S - G_k r_L)_k - (F_S - G_k F_L)_k,
        \\qquad x_{L,k} = -Z_{LL}^{-1}(Z_{LS} x_{S,k} + r_{L,k} - F_{L,k}),

    ``r`` the nonlinear force harmonics; the Jacobian mixes the rows of the nonlinear
    Jacobian by the same ``G_k``, and ``dR/dOmega`` is the Schur complement of the full
    ``dA/dOmega X - dF/dOmega`` at the recovered ``x_L`` (implicit function theorem).
    ``Z_LL^{-1}`` is the modal form of ``problem._modal`` when there is one, else the
    direct inverse per harmonic.
    """
    fo, ns = problem.fourier, problem.dofs.size
    K, kC, k2M, perm = problem._perm_blocks
    Q = Xs.reshape(fo.size, ns)
    fh, v = problem._harmonics(Q)
    Vp, W = problem._Vp, problem._W
    fr = problem._fric
    if fr is not None:
        Vp, Vpj, W = fr.Vp, fr.Vpj, fr.Wj
    c = _constants(problem)
    w = omega / fo.nu
    Z = K + w * c["iC"] - (w * w) * k2M                         # (H+1, n, n), S first
    F, dF = Excitation.combine(c["mean"], c["terms"], omega)   # (permuted)
    xs = to_complex(Q)
    r0 = Z[:, :, :ns] @ xs[:, :, None]
    r0 = r0[:, :, 0] + to_complex(fh) @ Vp - F        # residual with x_L = 0
    if fr is not None:
        KX = fr.Kc @ Xs                                          # (H+1, n), viscous friction
        r0 += w * KX
    if problem._modal is None:
        Zi = np.linalg.inv(Z[:, ns:, ns:])
    else:                                                        # Z_LL(i k w)^{-1}
        lam, Pm, Qm = problem._modal
        d = 1.0 / (w * c["ik"] - lam)
        Zi = (Pm[None] * d[:, None, :]) @ Qm
    G = Z[:, :ns, ns:] @ Zi                                      # (H+1, |S|, l)
    rl = r0[:, ns:, None]
    xl = -(Zi @ rl)[:, :, 0]
    R = r0[:, :ns] - (G @ rl)[:, :, 0]
    schur = Z[:, :ns, :ns] - G @ Z[:, ns:, :ns]
    Vj = Vp if fr is None else Vpj
    Vt = Vj[:, :ns].T - G @ Vj[:, ns:].T                         # (H+1, |S|, E)
    rows = to_complex(fo.galerkin_sums(v).transpose(1, 0, 2))        # (H+1, E, 2H+1)
    rows = (rows[:, :, :, None] * W[None, :, None, :]).reshape(fo.H + 1, -1, problem.size)
    Jc = Vt @ rows
    if fr is not None:                    # the viscous friction's rows, mixed the same way
        Jc += w * (fr.Kc[:, :ns] - G @ fr.Kc[:, ns:])
    J = to_real(Jc).reshape(problem.size, problem.size)
    add_real_block_diagonal(J, schur)
    x = np.concatenate([xs, xl], axis=1)
    dZ = c["iC_nu"] - w * c["k2M_2nu"]
    dfull = (dZ @ x[:, :, None])[:, :, 0] - dF
    if fr is not None:
        dfull += KX / fo.nu
    dR = dfull[:, :ns] - (G @ dfull[:, ns:, None])[:, :, 0]
    X = np.empty((fo.size, problem.n))
    X[:, perm] = to_real(x)
    return X.ravel(), to_real(R).ravel(), J, to_real(dR).ravel()


def kernel_applies(problem):
    """Whether the compiled condensed residual can serve ``problem``: not without numba (or
    with the ``scipy`` backend of :mod:`hbgear._backend` selected), without the modal
    inverse of the linear DOFs, with an element kind the kernel does not know, or with
    friction (the kernel has no friction term)."""
    from .._backend import get_backend
    from ..model.elements import KINDS
    if problem._modal is None or get_backend() != "numba" or problem._fric is not None:
        return False
    return all(e.kind in KINDS for e in problem.system.elements)   # (every kind of the table)


def _constants(problem):
    """The frequency-independent arrays of :func:`condensed_residual` for ``problem``
    (made once): ``i k C``, its and ``2 k^2 M``'s quotients by ``nu``, ``i k`` as a column
    and the excitation's terms in the permuted DOF order."""
    c = problem.__dict__.get("_condensed_constants")
    if c is None:
        fo = problem.fourier
        _, kC, k2M, perm = problem._perm_blocks
        exc = problem._excitation
        c = problem.__dict__["_condensed_constants"] = dict(
            iC=1j * kC, iC_nu=(1j / fo.nu) * kC, k2M_2nu=(2.0 / fo.nu) * k2M,
            ik=1j * np.arange(fo.H + 1, dtype=float)[:, None],
            mean=np.ascontiguousarray(exc.mean[:, perm]),
            terms={p: np.ascontiguousarray(Fp[:, perm]) for p, Fp in exc.terms.items()})
    return c


def compiled_condensed(problem):
    """``(kernel, arguments, sampled_arguments)`` of the compiled condensed residual for
    ``problem`` (loading the kernel; the last, the sampled kernel's arguments, serve the
    compiled corrector), or None where the numpy form must serve (:func:`kernel_applies`)."""
    if not kernel_applies(problem):
        return None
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
    if problem._exact is not None:    # the forces come in as harmonics: drop the sample tables
        return _KERNEL[1], (args[3], args[4], args[5]) + args[11:], args
    return fn, args, args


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
        jit_functions(_aft_kernel, ("condensed_harmonics", "condensed"),
                      sources=[elements.__file__])
        _KERNEL.append(_aft_kernel.condensed)
        _KERNEL.append(_aft_kernel.condensed_harmonics)
    return _KERNEL[0]



PENDING = "pending"   # HBProblem._kernel where the kernel applies and is not loaded yet


def resolved_kernel(problem):
    """``problem._kernel`` resolved now: the :func:`compiled_condensed` triple where it applies and
    :func:`hbgear._backend.use_compiled` says yes, None where the numpy form serves."""
    if problem._kernel is not PENDING:
        return problem._kernel
    if use_compiled():
        problem._kernel = compiled_condensed(problem)
    return None if problem._kernel is PENDING else problem._kernel


def bordered_newton(problem, y_pred, t, scale, tol, xtol, max_iter):
    """The corrector's Newton iteration on the bordered system of a continuation step, run
    compiled (:func:`hbgear.hb._newton_kernel.bordered_newton`): ``(y, J, nit, z)``, ``z`` the
    unnormalised tangent at ``y`` (:func:`hbgear.hb._newton_kernel._tangent`; None where its
    solve is singular), None where
    it fails as the corrector's Python loop would, or ``NotImplemented`` where the compiled
    condensed residual does not serve ``problem`` (:func:`resolved_kernel`).

    ``y_pred`` (n+1,) the predicted point in the continuation's scaled coordinates
    ``[x / scale, p]``, ``t`` the tangent, ``scale`` (n,); ``tol``, ``xtol`` and
    ``max_iter`` the corrector's :class:`~hbgear.solve.SolverOptions` fields.
    """
    b = problem.__dict__.get("_newton_call")
    if b is None:
        kernel = resolved_kernel(problem)
        if kernel is None:
            return NotImplemented
        b = problem.__dict__["_newton_call"] = _newton_call(problem, kernel)
    newton, exact, const, (X, Jb, y_out, z) = b
    nit = newton(exact, np.ascontiguousarray(y_pred, dtype=float),
                 np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(scale, dtype=float),
                 float(tol), float(xtol), int(max_iter), *const)
    if nit < 0:
        return None
    y = y_out.copy()
    # expand() at the corrected point reads the full harmonics the kernel left in X
    problem._last_expanded = (scale * y[:-1], float(y[-1]), X.reshape(-1).copy())
    return y, Jb.copy(), int(nit), (z.copy() if math.isfinite(z[0]) else None)


def _newton_call(problem, kernel):
    """``(function, exact, arguments, (X, Jb, y_out, z))`` of :func:`bordered_newton`'s kernel
    call for ``problem`` (made once): the arguments after the corrector's own, the work
    buffers among them, and the buffers the result is read from."""
    from ..solve import ARMIJO_C, BACKTRACK_FACTOR, MAX_BACKTRACK, SINGULAR_RCOND
    fo, n = problem.fourier, problem.size
    E = len(problem.system.elements)
    if problem._exact is not None:
        eargs = problem._exact.packed()
        one = -1 if problem._exact._one is None else int(problem._exact._one)
        first = problem._exact._first
    else:                       # unused, of the exact path's types (one signature)
        eargs, one, first = _NO_EXACT, -1, np.zeros(0, dtype=np.int64)
    work = (np.empty((fo.size, E)), np.empty((2 * fo.size, E)), np.empty((fo.size, problem.n)),
            np.empty(n), np.empty((n, n)), np.empty(n), np.empty(n + 1),
            np.empty((n + 1, n + 1)), np.empty(n + 1), np.empty((n + 1, n + 1)),
            np.empty((fo.size, problem.n)), np.empty(n + 1), np.empty(n + 1))
    const = (MAX_BACKTRACK, ARMIJO_C, BACKTRACK_FACTOR, SINGULAR_RCOND, float(fo.nu),
             np.ascontiguousarray(problem._W.T), one, first, eargs, kernel[2], *work)
    return (_newton_function(), problem._exact is not None, const,
            (work[2], work[7], work[11], work[12]))


_NEWTON = []
# the exact kernel's arguments for a sampled problem: never read, of the same types
_NO_EXACT = (np.zeros(2), np.zeros((1, 2)), np.zeros((1, 2)), 0.0, np.zeros(1, dtype=np.int64),
             np.zeros(1), np.zeros(1, dtype=np.int64), np.zeros((1, 1), dtype=complex), 0, 0.0,
             0, 0.0)


def _newton_function():
    """:func:`hbgear.hb._newton_kernel.bordered_newton`, compiled (or loaded from numba's
    cache) once, after the kernels it calls."""
    if not _NEWTON:
        from .._backend import jit_functions
        from ..model import elements
        from . import _aft_kernel, _exact_kernel, _newton_kernel
        from .exact import _kernel
        _kernel_function()
        _kernel()
        jit_functions(_newton_kernel, ("_border", "_rms", "_tangent", "evaluate", "bordered_newton"),
                      sources=[_aft_kernel.__file__, _exact_kernel.__file__, elements.__file__])
        _NEWTON.append(_newton_kernel.bordered_newton)
    return _NEWTON[0]


def compiled_residual(problem, Xs, omega):
    """:func:`condensed_residual` by the compiled kernel (:mod:`hbgear.hb._aft_kernel`),
    with the ``(kernel, arguments)`` of :func:`compiled_condensed` in ``problem._kernel``."""
    fn, args = problem._kernel[:2]
    fo = problem.fourier
    Q = Xs.reshape(fo.size, problem.dofs.size)
    X = np.empty((fo.size, problem.n))
    R, dR = np.empty(problem.size), np.empty(problem.size)
    J = np.empty((problem.size, problem.size))
    if problem._exact is not None:       # exact harmonics (hbgear.hb.exact), then the kernel
        fh, v = problem._harmonics(Q)
        fn(Q, float(omega), float(fo.nu), np.ascontiguousarray(fh), np.ascontiguousarray(v),
           *args, X, R, J, dR)
    else:
        fn(Q, float(omega), float(fo.nu), *args, X, R, J, dR)
    return X.reshape(-1), R, J, dR
