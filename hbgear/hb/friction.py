"""Tooth friction in the AFT residual of :class:`hbgear.hb.aft.HBProblem`.

For a :class:`~hbgear.model.system.Friction` with ``mu > 0`` the term
:math:`\\mu\\, c(\\tau) F_n` on the left-hand side, :math:`c = A(\\phi) v_A + \\beta(\\phi) v_B`,
:math:`F_n = \\sum_{e \\in E_f} m_e g_e(u_e) + d\\cdot q'`, is balanced the same way as the
nonlinear elements: at the samples the mesh phase is
:math:`\\phi_j = \\mathrm{frac}(\\nu\\theta_j / 2\\pi)`, the velocity is
:math:`q'_j = w (E D Q)_j` and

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
(:func:`hbgear.hb.fourier.default_samples`) stays.

The module holds :func:`active_friction` and :func:`friction_factors` (which friction
acts, along which vectors; also read by :mod:`hbgear.hb.hill` and
:mod:`hbgear.hb.reduction`), :func:`cell_averages`, and :class:`FrictionAFT`, the
friction's arrays of one problem.
"""
from __future__ import annotations

import numpy as np

from .linear import to_complex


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
    """The friction term of :class:`~hbgear.hb.aft.HBProblem` as AFT arrays, built once
    per problem.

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

