"""The closed dynamics of the observed coordinates: a smaller system with the same switching.

The elements of a system read only the observable part of the state.  The unobservable
subspace :math:`\\mathcal N` of :math:`(A_0, C)` (:class:`hbgear.hb.reduction.ObservableSplit`)
is :math:`A_0`-invariant and lies in :math:`\\ker C`, so in coordinates that vanish on
:math:`\\mathcal N` the state equation is closed: the elements' inputs, the switching instants
and the motion of these coordinates do not depend on the rest of the state, which is a linear
filter of them.  Where :math:`\\mathcal N = S \\times S` for a subspace :math:`S` of the
configuration space (the gear: ``S`` holds the 5 bearing modes the mesh does not move, every
eigenvalue of :math:`A_{nn}` has real part :math:`-\\xi`), the observed coordinates
:math:`p = P q` (the rows of ``P`` an orthonormal basis of :math:`S^\\perp`, the meshes' ``lam``
first) obey a second-order system of the same form,

.. math::

    p'' + P M^{-1} C P^T p' + P M^{-1} K P^T p + \\sum_e P M^{-1} n_e\\, m_e(\\tau)\\,
    g_e(w_e P^T p) = P M^{-1} F(\\tau),

because :math:`M^{-1}K` and :math:`M^{-1}C` map :math:`S` into itself and :math:`w_e S = 0`.
The packed kernels, grid propagators and Lyapunov runs take it unchanged: on the 7-DOF gear a
2-DOF system (4 states instead of 14).  The full state ``x = [q, q']`` maps to
``a = [P q, P q']``; the unobservable part is not carried.  Along any motion the full
system's Lyapunov exponents are those of the observed system and the real parts of the
eigenvalues of :math:`A_{nn}` (:attr:`ObservedSystem.floor`: the largest of them), since the
Jacobian is block triangular in the split.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .reduction import observable_split
from ..model.system import Element, Harmonic, MeshInfo, System, cached_on

SUBSPACE_TOL = 1e-9     # |x - Q Q^T x| below this (relative) counts as in the subspace


@dataclass(frozen=True, eq=False)
class ObservedSystem:
    """A system's observed coordinates as a system of their own.

    Attributes
    ----------
    system : System
        The observed system (``o / 2`` DOFs, unit mass matrix, the meshes' ``lam`` its first
        DOFs).
    project : ndarray, shape (o, 2n)
        ``a = project @ x`` (orthonormal rows; ``project.T @ project`` is the orthogonal
        projector onto the observable subspace).
    floor : float
        The largest real part of the eigenvalues on the unobservable subspace: the full
        system's largest Lyapunov exponent is the larger of this and the observed system's.
    """

    system: System
    project: np.ndarray
    floor: float

    def reduce(self, x):
        """The observed coordinates ``a`` of the full state ``x`` (shape (2n,))."""
        return self.project @ np.asarray(x, dtype=float)

    def lift(self, a, x):
        """The full state with observed coordinates ``a`` and the unobservable part of ``x``."""
        x = np.asarray(x, dtype=float)
        return x + self.project.T @ (np.asarray(a, dtype=float) - self.project @ x)


def observed_system(system):
    """The :class:`ObservedSystem` of ``system``, or None where there is nothing to drop, the
    unobservable subspace is not of the form ``S x S``, a mesh's ``lam`` is not an observed
    coordinate, or the system has tooth friction.  Computed once per system (kept on it)."""
    return cached_on(system, "_observed_system", _observed)


def _in_span(Q, X):
    return np.linalg.norm(X - Q @ (Q.T @ X)) <= SUBSPACE_TOL * max(1.0, np.linalg.norm(X))


def _observed(system):
    split = observable_split(system)
    if split is None:
        return None
    n = system.ndof
    Qn = split.null_basis
    # S: the positions of N; N = S x S needs S x 0 and 0 x S in N and dim N = 2 dim S
    U, s, _ = np.linalg.svd(Qn[:n], full_matrices=True)
    k = int(np.sum(s > SUBSPACE_TOL * max(1.0, s[0] if s.size else 1.0)))
    S, Sp = U[:, :k], U[:, k:]
    Z = np.zeros_like(S)
    if 2 * k != Qn.shape[1] or not (_in_span(Qn, np.vstack([S, Z])) and
                                    _in_span(Qn, np.vstack([Z, S]))):
        return None
    # the rows of P: the meshes' lam (unit vectors, which must lie in S^perp), then the rest
    # of S^perp
    lead = np.array([m.direction(n) for m in system.meshes]).reshape(-1, n)
    if lead.shape[0] and not _in_span(Sp, lead.T):
        return None
    rest = Sp - lead.T @ (lead @ Sp)
    R = np.linalg.svd(rest, full_matrices=False)[0][:, :Sp.shape[1] - lead.shape[0]]
    Pq = np.vstack([lead, R.T])                          # (n - k, n), orthonormal rows
    Minv = np.linalg.inv(system.M)
    elements = tuple(Element(e.kind, e.direction @ Pq.T, Pq @ (Minv @ e.vector), e.gap,
                             e.modulation) for e in system.elements)
    harmonics = tuple(Harmonic(h.order, Pq @ (Minv @ h.cos), Pq @ (Minv @ h.sin), h.omega_power)
                      for h in system.harmonics)
    meshes = tuple(MeshInfo(i, m.b, m.f_m, m.xi_h, m.stiffness, m.name)
                   for i, m in enumerate(system.meshes))
    m = Pq.shape[0]
    names = tuple(m_.name for m_ in system.meshes) + tuple(
        f"p{i}" for i in range(len(system.meshes), m))
    reduced = System(np.eye(m), Pq @ Minv @ system.C @ Pq.T, Pq @ Minv @ system.K @ Pq.T,
                     elements, Pq @ (Minv @ system.mean_force), harmonics, names,
                     f"{system.name} (observed)", meshes=meshes)
    project = np.zeros((2 * m, 2 * n))
    project[:m, :n] = Pq
    project[m:, n:] = Pq
    # the largest real part on N, from the split's exact flow there: ln |eig(e^{A_nn})|
    floor = float(np.max(np.log(np.abs(np.linalg.eigvals(split.exp_null(1.0))))))
    return ObservedSystem(reduced, project, floor)


__all__ = ["ObservedSystem", "observed_system"]
