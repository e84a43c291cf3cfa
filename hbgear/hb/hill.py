"""Floquet stability of harmonic-balance solutions by Hill's method
(Lazarus & Thomas 2010; docs: Theory, Hill's method).

A perturbation :math:`p = e^{\\lambda\\tau}\\phi(\\tau)` of a periodic solution, with
:math:`\\phi` periodic in the base period :math:`\\nu T` and expanded in the same
harmonic-major basis as ``X`` (:mod:`hbgear.hb.fourier`), satisfies
:math:`p' = e^{\\lambda\\tau}(\\lambda\\phi + \\phi')`,
:math:`p'' = e^{\\lambda\\tau}(\\lambda^2\\phi + 2\\lambda\\phi' + \\phi'')`, and the
Galerkin projection of the linearised equation is the quadratic eigenvalue problem

.. math::

    \\big(\\lambda^2 \\Delta_2 + \\lambda \\Delta_1 + \\Delta_0\\big)\\Phi = 0,\\qquad
    \\Delta_2 = I \\otimes M,\\quad
    \\Delta_1 = I \\otimes C + 2 w\\, D \\otimes M,\\quad
    \\Delta_0 = \\frac{\\partial R}{\\partial X},

with :math:`w = \\Omega/\\nu` and the derivative operator :math:`D`; :math:`\\Delta_0`
is the HB Jacobian, the Galerkin matrix of the linearised forces
:math:`\\sum_e n_e m_e g_e'(u_e) w_e^T`.  With tooth friction
:math:`\\mu c(\\tau) F_n` (:mod:`hbgear.hb.friction`) the linearisation adds
:math:`\\sum_a v_a \\mu a(\\tau) (\\sum_{e} m_e g_e' w_e^T p + d^T p')`: its elastic part
joins :math:`\\Delta_0`, its viscous part adds :math:`\\sum_a G_a \\otimes v_a d^T` to
:math:`\\Delta_1` and :math:`w \\sum_a G_a D \\otimes v_a d^T` to :math:`\\Delta_0`
(:func:`friction_galerkin`).  For dead zones it is built from the located
contact arcs (:mod:`hbgear.hb.contact`) rather than from the ``N`` AFT samples of the
step :math:`g_e'`, whose ``O(1/N)`` error would show in the multipliers (``3e-3`` for the
gear at ``N = 256``).  It is linearised to the eigenproblem of size :math:`2n(2H+1)`

.. math::

    \\begin{bmatrix} 0 & I \\\\ -\\Delta_2^{-1}\\Delta_0 & -\\Delta_2^{-1}\\Delta_1 \\end{bmatrix}
    \\begin{bmatrix} \\Phi \\\\ \\lambda\\Phi \\end{bmatrix}
    = \\lambda \\begin{bmatrix} \\Phi \\\\ \\lambda\\Phi \\end{bmatrix} .

**Reduction.**  For an :class:`HBProblem` the eigenproblem is not formed at that size:
the Kalman decomposition of :mod:`hbgear.hb.reduction` splits the linearised system into a
coupled block of order ``r`` (4 of the 7-DOF gear's 14 states), whose first-order Hill
matrix of size :math:`r(2H+1)` is solved, and time-invariant blocks whose exponents are
eigenvalues of the constant part.  Together they have exactly the spectrum of the
matrix above (``tests/test_hill.py``).  Only the form of the element terms
:math:`\\sum_e A_e \\otimes n_e w_e^T` matters, so the DF problem, whose element blocks
:math:`A_e` are the derivatives of its describing functions, is reduced the same way.

**Sorting.**  Each exponent appears as the copies :math:`\\lambda + i m w`, whose
eigenvectors are the Fourier shifts :math:`e^{-imw\\tau}\\phi`.  For every eigenvector
the centroid :math:`\\kappa = \\sum_k k |\\hat\\phi_k|^2 / \\sum_k |\\hat\\phi_k|^2` of its
complex harmonics :math:`k = -H..H` is computed (:math:`\\kappa \\to \\kappa - m` along
the copies), and the :math:`2n` eigenvalues with the smallest
:math:`|\\kappa - \\kappa_0|` are kept, :math:`\\kappa_0 =` :data:`CENTROID_SHIFT`.  This
is the symmetric-eigenvector criterion of Lazarus & Thomas (2010, C. R. Mécanique 338);
the small shift breaks the exact tie :math:`\\kappa = \\pm 1/2` of period-doubling
exponents (:math:`\\operatorname{Im}\\lambda = w/2`) the same way for every exponent,
so that one copy of each is kept.  Ties (centroids within :data:`CENTROID_TIE`) go to
the smaller :math:`|\\operatorname{Im}\\lambda|`; they occur when the truncation is too short
for the criterion, e.g. ``H = 1`` for the Duffing, where the mean decouples from the
first harmonic and both blocks have :math:`\\kappa = 0`.  For a time-invariant system the
eigenvectors are constant (:math:`\\kappa = 0`) and the kept exponents are its eigenvalues.

For the reduced problem the centroid is taken on the eigenvectors of the coupled block
(its state coordinates), and the time-invariant exponents have :math:`\\kappa = 0`.

The Floquet multipliers are :math:`\\mu = \\exp(\\lambda\\, \\nu T)`, :math:`T = 2\\pi/\\Omega`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.system import Modulation
from .aft import HBProblem
from .contact import contact_arcs, deadzone_galerkin
from .friction import active_friction, cell_averages, friction_factors
from .linear import dynamic_stiffness, modulation_samples
from .reduction import reduce_system, reduced_hill_matrix

CENTROID_SHIFT = 1e-3   # kappa_0: breaks the kappa = +-1/2 tie of period-doubling exponents
CENTROID_TIE = 1e-6     # centroids closer than this count as tied; |Im lambda| decides
from ..errors import NON_FINITE, SUCCESS
from ..defaults import STABILITY_TOL   # default margin: stable if max |mu| < 1 + tol


@dataclass(frozen=True)
class HillResult:
    """Floquet exponents and multipliers of a periodic HB solution.

    Attributes
    ----------
    multipliers : ndarray of complex, shape (2n,)
        ``exp(lambda nu T)``, sorted by decreasing modulus.
    exponents : ndarray of complex, shape (2n,)
        The kept eigenvalues ``lambda`` (the copies with central eigenvectors).
    stable : bool
        ``max |mu| < 1 + tol``.
    kappa : ndarray, shape (2n,)
        Harmonic centroids of the kept eigenvectors (all within about 1/2 of 0).
    period : float
        ``nu T``.
    tol : float
    success, status, message
        ``success`` when every multiplier is finite (``status`` ``SUCCESS``, else
        ``NON_FINITE``; :mod:`hbgear.errors`).
    """

    multipliers: np.ndarray
    exponents: np.ndarray
    stable: bool
    kappa: np.ndarray
    period: float
    tol: float
    success: bool = True
    status: int = SUCCESS
    message: str = "Hill multipliers computed"

    @property
    def max_abs(self):
        """The spectral radius ``max |mu|``."""
        return float(np.max(np.abs(self.multipliers)))


def hill_matrices(problem, X, omega, *, exact_contact=True, harmonics=None):
    """``Delta_2``, ``Delta_1`` and ``Delta_0`` of the full (uncondensed) problem.

    Parameters
    ----------
    problem : HBProblem or DFProblem
        A condensed problem is expanded first.  For a DFProblem ``Delta_0`` is its Jacobian.
    X : ndarray, shape (problem.size,)
    omega : float
    exact_contact : bool
        For an HBProblem, build the dead-zone blocks of ``Delta_0`` from the located contact
        arcs (:func:`hbgear.hb.contact.deadzone_galerkin`) instead of the ``N``-sample AFT,
        whose step function ``g'`` gives an ``O(1/N)`` error in the multipliers.
    harmonics : int, optional
        Build only the blocks of the first ``harmonics`` harmonics (see :func:`hill`).

    Returns
    -------
    D2, D1, D0 : ndarray, shape ((2H+1) n, (2H+1) n)
    """
    full = problem.full
    Xf = problem.expand(X, omega) if full is not problem else np.asarray(X, dtype=float)
    fo, sysm = full.fourier, full.system
    Hk = fo.H if harmonics is None else min(fo.H, int(harmonics))
    k = (2 * Hk + 1) * full.n
    w = omega / fo.nu
    I = np.eye(2 * Hk + 1)
    Dk = fo.D[:2 * Hk + 1, :2 * Hk + 1]
    D2 = np.kron(I, sysm.M)
    D1 = np.kron(I, sysm.C) + 2.0 * w * np.kron(Dk, sysm.M)
    fr = active_friction(sysm) if isinstance(full, HBProblem) else None
    if fr is not None:            # the viscous friction mu c(tau) d . q' feeds Delta_1
        Q = Xf.reshape(fo.size, full.n)
        U = Q @ np.array([e.direction for e in sysm.elements]).T
        G = friction_galerkin(sysm, fo, U, exact_contact=exact_contact, harmonics=Hk)
        factors = friction_factors(fr)
        ne = len(fr.elements)
        elastic, viscous = G[:len(factors) * ne], G[len(factors) * ne:]
        for Ga, (_, v) in zip(viscous, factors):
            D1 = D1 + np.kron(Ga, np.outer(v, fr.damping))
    if not (exact_contact and isinstance(full, HBProblem)):
        return D2, D1, full.residual(Xf, omega)[1][:k, :k]
    D0 = dynamic_stiffness(sysm.M, sysm.C, sysm.K, fo, omega)[0][:k, :k]
    Q = Xf.reshape(fo.size, full.n)
    for e in sysm.elements:
        U = Q @ e.direction
        if e.table.has_gap:
            Ae = deadzone_galerkin(U, e.modulation, fo, e.gap, H_out=Hk,
                                   one_sided=e.table.one_sided)
        else:
            Ae = (fo.E_inv @ ((modulation_samples(e, fo) * e.dg(fo.E @ U))[:, None] * fo.E))
            Ae = Ae[:2 * Hk + 1, :2 * Hk + 1]
        D0 = D0 + np.kron(Ae, np.outer(e.vector, e.direction))
    if fr is not None:
        pairs = [(v, sysm.elements[i].direction) for _, v in factors for i in fr.elements]
        for Ge, (v, d) in zip(elastic, pairs):
            D0 = D0 + np.kron(Ge, np.outer(v, d))
        for Ga, (_, v) in zip(viscous, factors):
            D0 = D0 + w * np.kron(Ga @ Dk, np.outer(v, fr.damping))
    return D2, D1, D0


def _central(lam, kappa, count):
    """Indices of the ``count`` eigenvalues with the most central eigenvectors (module doc)."""
    distance = np.round(np.abs(kappa - CENTROID_SHIFT) / CENTROID_TIE)
    return np.lexsort((np.abs(lam.imag), distance))[:count]


def _piece_intervals(friction, fourier):
    """The ``theta``-intervals of every friction piece over one base period ``2 pi``:
    ``[(alpha, beta), ...]`` (``nu`` intervals each: the mesh phase is ``nu theta / 2 pi``)."""
    nu = fourier.nu
    ph = np.append(np.array(friction.phases), 1.0)
    c = np.arange(nu)
    return [(2.0 * np.pi * (c + ph[k]) / nu, 2.0 * np.pi * (c + ph[k + 1]) / nu)
            for k in range(len(friction.phases))]


def _intersect(arcs, interval):
    """The arcs ``(alpha, beta)`` intersected with the intervals ``interval``."""
    lo = np.maximum(arcs[0][:, None], interval[0][None, :])
    hi = np.minimum(arcs[1][:, None], interval[1][None, :])
    keep = lo < hi
    return lo[keep], hi[keep]


WHOLE_PERIOD = (np.array([0.0]), np.array([2.0 * np.pi]))


def friction_galerkin(system, fourier, U, *, exact_contact=True, harmonics=None, arcs=None):
    """Galerkin matrices of the linearised friction, in the order of
    :func:`hbgear.hb.reduction.coupling_pairs`: the elastic couplings
    :math:`\\mu a\\, m_e g_e'(u_e)` (factor-major over the elements of the normal load),
    then the viscous ones :math:`\\mu a`.

    With ``exact_contact`` the factor ``A``, constant on each friction piece, is
    integrated exactly: piece by piece for the viscous part, and on the contact arcs
    intersected with the pieces (:func:`hbgear.hb.contact.deadzone_galerkin`) for dead
    zones and linear elements.  ``beta`` (``v_B != 0``, not the miter pair) and cubic
    elements use the AFT of the cell-averaged samples
    (:func:`hbgear.hb.friction.cell_averages`).

    Parameters
    ----------
    system : System
        With active friction (``mu > 0``).
    fourier : Fourier
    U : ndarray, shape (2H+1, E)
        Coefficients of every element's input ``u_e``.
    exact_contact, harmonics
        See :func:`hill_matrices`.
    arcs : dict, optional
        Contact arcs already located, by ``(kind, gap, direction bytes)``.

    Returns
    -------
    ndarray, shape (F (|E_f| + 1), 2H+1, 2H+1)
    """
    fr = system.friction
    fo = fourier
    Hk = fo.H if harmonics is None else min(fo.H, int(harmonics))
    k = 2 * Hk + 1
    arcs = {} if arcs is None else arcs
    cells = dict(zip(("A", "beta"), cell_averages(fr, fo)))
    pieces = _piece_intervals(fr, fo)
    unit = Modulation()

    def exact(element_arcs, modulation):
        """Galerkin of mu A(theta) m(theta) chi(theta), chi = 1 on element_arcs."""
        out = np.zeros((k, k))
        for A_k, piece in zip(fr.signs, pieces):
            if A_k != 0.0:
                out += A_k * deadzone_galerkin(None, modulation, fo, 1.0, H_out=Hk,
                                               arcs=_intersect(element_arcs, piece))
        return fr.mu * out

    elastic, viscous = [], []
    for name, _ in friction_factors(fr):
        for i in fr.elements:
            e = system.elements[i]
            if exact_contact and name == "A" and e.kind != "cubic":
                if e.kind == "linear":
                    on = WHOLE_PERIOD
                else:
                    key = (e.kind, e.gap, e.direction.tobytes())
                    if key not in arcs:
                        arcs[key] = contact_arcs(U[:, i], fo, e.gap,
                                                 one_sided=e.table.one_sided)
                    on = arcs[key]
                elastic.append(exact(on, e.modulation))
            else:
                s = fr.mu * cells[name] * modulation_samples(e, fo) * e.dg(fo.E @ U[:, i])
                elastic.append(fo.galerkin(s[:, None])[0, :k, :k])
        if exact_contact and name == "A":
            viscous.append(exact(WHOLE_PERIOD, unit))
        else:
            viscous.append(fo.galerkin(fr.mu * cells[name][:, None])[0, :k, :k])
    return np.array(elastic + viscous).reshape(-1, k, k)


def element_galerkin(problem, X, *, exact_contact=True, harmonics=None):
    """Galerkin matrices of the linearised element forces ``s_e = m_e g_e'(u_e)``
    (with friction followed by those of :func:`friction_galerkin`).

    Parameters
    ----------
    problem : HBProblem
        Condensed or not (the elements read only the DOFs it holds).
    X : ndarray, shape (problem.size,)
    exact_contact, harmonics
        See :func:`hill_matrices`.

    Returns
    -------
    ndarray, shape (P, 2H+1, 2H+1)
        ``E_inv diag(s_e) E`` of the AFT, or from the located contact arcs for dead zones,
        one per coupling of :func:`hbgear.hb.reduction.coupling_pairs`.
    """
    fo, sysm = problem.fourier, problem.system
    Hk = fo.H if harmonics is None else min(fo.H, int(harmonics))
    k = 2 * Hk + 1
    U = np.asarray(X, dtype=float).reshape(fo.size, problem.dofs.size) @ problem._W.T   # (2H+1, E)
    out = np.empty((len(sysm.elements), k, k))
    arcs = {}
    for i, e in enumerate(sysm.elements):
        if exact_contact and e.table.has_gap:
            key = (e.kind, e.gap, e.direction.tobytes())
            if key not in arcs:
                arcs[key] = contact_arcs(U[:, i], fo, e.gap, one_sided=e.table.one_sided)
            out[i] = deadzone_galerkin(U[:, i], e.modulation, fo, e.gap, H_out=Hk,
                                       one_sided=e.table.one_sided, arcs=arcs[key])
        else:
            s = modulation_samples(e, fo) * e.dg(fo.E @ U[:, i])
            out[i] = fo.galerkin(s[:, None])[0, :k, :k]
    if active_friction(sysm) is not None:
        out = np.concatenate([out, friction_galerkin(sysm, fo, U, exact_contact=exact_contact,
                                                     harmonics=Hk, arcs=arcs)])
    return out


def _reduced_exponents(full, G, omega, H):
    """The ``2n`` kept exponents and their centroids from the reduced first-order Hill
    matrix (:mod:`hbgear.hb.reduction`) with the element blocks ``G`` (E, 2H+1, 2H+1): the
    coupled block's ``r`` central ones plus the exact exponents of the time-invariant
    blocks (centroid 0)."""
    red = full.__dict__.get("_hill_reduction")
    if red is None:
        red = full.__dict__["_hill_reduction"] = reduce_system(full.system)
    if red.r == 0:
        return red.lti_exponents, np.zeros(red.lti_exponents.size)
    fo = full.fourier
    k = 2 * H + 1
    lam, vec = np.linalg.eig(reduced_hill_matrix(red, G, fo.D[:k, :k], omega / fo.nu))
    kappa = harmonic_centroid(vec, H, red.r)
    keep = _central(lam, kappa, red.r)
    return (np.concatenate([lam[keep], red.lti_exponents]),
            np.concatenate([kappa[keep], np.zeros(red.lti_exponents.size)]))


def harmonic_centroid(vectors, H, n):
    """Centroid ``kappa`` of the complex harmonics of real-basis coefficient vectors.

    With :math:`\\phi = \\Phi_0 + \\sum_k \\Phi_{c,k}\\cos k\\theta + \\Phi_{s,k}\\sin k\\theta`
    (complex coefficients), :math:`\\hat\\phi_{\\pm k} = (\\Phi_{c,k} \\mp i\\Phi_{s,k})/2`.

    Parameters
    ----------
    vectors : ndarray, shape ((2H+1) n, m)

    Returns
    -------
    ndarray, shape (m,)
    """
    V = vectors.reshape(2 * H + 1, n, -1)
    c, s = V[1::2], V[2::2]
    energy_pos = np.sum(np.abs(c - 1j * s) ** 2, axis=1) / 4      # (H, m), k = +1..H
    energy_neg = np.sum(np.abs(c + 1j * s) ** 2, axis=1) / 4
    energy0 = np.sum(np.abs(V[0]) ** 2, axis=0)
    k = np.arange(1, H + 1)[:, None]
    total = energy0 + energy_pos.sum(0) + energy_neg.sum(0)
    return (k * (energy_pos - energy_neg)).sum(0) / total


# Real (k x k) matrices of Hill's method held at once, k = (2H+1) n: D2, D1 and D0, plus the
# (2k x 2k) companion matrix of the quadratic eigenproblem and its complex eigenvectors
# (2 reals per entry): 3 + 4 + 8 = 15 k^2 float64 numbers.
HILL_MATRIX_FACTOR = 15


def hill_bytes(harmonics, n):
    """Bytes of the dense Hill matrices of ``harmonics`` harmonics of an ``n``-DOF system
    (``HILL_MATRIX_FACTOR`` float64 matrices of side ``(2H+1) n``)."""
    k = (2 * int(harmonics) + 1) * int(n)
    return HILL_MATRIX_FACTOR * 8.0 * k * k


def hill(problem, X, omega, *, tol=STABILITY_TOL, exact_contact=True, harmonics=None):
    """Floquet multipliers of the HB solution ``X`` by Hill's method.

    Parameters
    ----------
    problem : HBProblem or DFProblem
        A condensed problem is expanded to the full one first.
    X : ndarray, shape (problem.size,)
    omega : float
    tol : float
        Stability margin on ``|mu|``.
    exact_contact : bool
        See :func:`hill_matrices`.
    harmonics : int, optional
        Truncate Hill's matrix to its first ``harmonics`` harmonics (a Galerkin
        projection of the variational equation on fewer harmonics than the
        solution uses).  The eigenproblem costs ``O((2H+1)^3 r^3)`` (``r`` the order of
        the coupled block, ``2n`` for the DF); the central exponents converge much faster
        in ``H`` than the solution does.

    Returns
    -------
    HillResult
    """
    if not tol >= 0:
        raise ValueError(f"tol must be >= 0, got {tol!r}")
    if harmonics is not None and (isinstance(harmonics, bool) or int(harmonics) != harmonics
                                  or harmonics < 1):
        raise ValueError(f"harmonics must be an integer >= 1, got {harmonics!r}")
    full = problem.full
    H = full.fourier.H if harmonics is None else min(full.fourier.H, int(harmonics))
    if isinstance(full, HBProblem):
        G = element_galerkin(problem, X, exact_contact=exact_contact, harmonics=H)
    else:                       # DF: the element blocks of its Jacobian
        G = full.element_projections(X)[1]
    lam, kappa = _reduced_exponents(full, G, omega, H)
    period = full.fourier.nu * 2.0 * np.pi / omega
    mu = np.exp(lam * period)
    order = np.argsort(-np.abs(mu), kind="stable")
    mu, exps, kap = mu[order], lam[order], kappa[order]
    finite = bool(np.all(np.isfinite(mu)))
    return HillResult(multipliers=mu, exponents=exps, stable=bool(np.max(np.abs(mu)) < 1 + tol),
                      kappa=kap, period=period, tol=float(tol), success=finite,
                      status=SUCCESS if finite else NON_FINITE,
                      message="Hill multipliers computed" if finite else "non-finite Hill multipliers")
