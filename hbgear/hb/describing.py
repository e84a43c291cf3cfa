"""Describing-function harmonic balance (mean + first harmonic)
(docs: Theory, the describing function).

Every DOF is ``q = q0 + qc cos(Omega tau) + qs sin(Omega tau)``; the unknown is
``X = [q0 (n), qc (n), qs (n)]``, the layout of :mod:`hbgear.hb.fourier` with
``H = 1``.  The residual is

.. math::

    R(X, \\Omega) = A(\\Omega) X + \\sum_e P_{01}\\big[m_e \\, \\hat f_e\\big] \\otimes n_e - F(\\Omega),

where :math:`\\hat f_e` holds the closed-form harmonics of :math:`g_e(u_e)` for
:math:`u_e = m + c\\cos\\theta + s\\sin\\theta` (dead zone: mean, first and second;
cubic: exact up to the third; linear: exact), and :math:`P_{01}` keeps the mean
and first harmonic of the product with the modulation.  Every product of the
modulation harmonics with those of :math:`g_e` is kept: with
:math:`m = \\alpha\\cos\\theta` this is the :math:`\\alpha f_c/2` term of the mean
equation and the feed-through :math:`\\alpha f_{c2}/2` of the second harmonic into
the first.  Harmonics of the dead zone above the second are neglected.

**Dead zone** (the formula of *Solution Domain Boundary Structure for Dynamic Characteristic
Analysis of Miter Gear Systems*, checked in ``derivations/02_describing_function.ipynb``).
With :math:`u = m + a\\cos\\varphi` and :math:`\\mu_\\pm = (\\pm b - m)/a`,

.. math::

    F_0 = m + \\tfrac{a}{2}[G(\\mu_+) - G(\\mu_-)],\\quad
    F_1 = a\\big(1 - \\tfrac12[\\mathcal H(\\mu_+) - \\mathcal H(\\mu_-)]\\big),\\quad
    F_2 = \\tfrac{a}{2}[J(\\mu_+) - J(\\mu_-)],

    G = \\tfrac{2}{\\pi}(\\mu\\arcsin\\mu + \\sqrt{1-\\mu^2}),\\
    \\mathcal H = \\tfrac{2}{\\pi}(\\arcsin\\mu + \\mu\\sqrt{1-\\mu^2}),\\
    J = \\tfrac{4}{3\\pi}(1-\\mu^2)^{3/2}

for :math:`|\\mu| \\le 1`, and :math:`G = |\\mu|`, :math:`\\mathcal H = \\operatorname{sign}\\mu`,
:math:`J = 0` outside.  These forms are correct (derivation and quadrature agree).
The first harmonic lies along :math:`(c, s)`, the second along the doubled phase:
in complex form :math:`F_1 z/a` and :math:`F_2 z^2/a^2` with :math:`z = c - i s`.

**Small amplitude.**  The element uses :math:`a = \\sqrt{c^2 + s^2 + \\epsilon^2}` with
:math:`\\epsilon =` :data:`AMPLITUDE_GUARD` :math:`\\cdot b`, a smooth guard that keeps the
residual and its Jacobian finite and differentiable at :math:`c = s = 0` while changing the
harmonics by :math:`O(\\epsilon^2/a)` (below 1e-20 for the amplitudes of interest).
"""
from __future__ import annotations

import math

import numpy as np

from .fourier import Fourier
from .linear import Excitation, dynamic_stiffness

DF_FRICTION_UNSUPPORTED = (
    "the describing function (method='df') does not handle tooth friction (mu > 0): its "
    "force mu A(tau) F_n switches sign at the pitch point and reads lam', and the DF has "
    "closed forms for displacement elements only. Use method='aft' (multi-harmonic "
    "balance with the friction sign sampled in time), or set mu=0")
AMPLITUDE_GUARD = 1e-12   # epsilon / b of the smooth amplitude guard (see module docstring)
_TWO_PI, _FOUR_PI, _FOUR_3PI = 2.0 / np.pi, 4.0 / np.pi, 4.0 / (3.0 * np.pi)


def _inside(mu):
    mu_c = np.clip(mu, -1.0, 1.0)
    return mu_c, np.sqrt(1.0 - mu_c * mu_c)


def G(mu):
    """:math:`G(\\mu)` of the dead-zone mean; :math:`G' = (2/\\pi)\\arcsin(\\mathrm{clip}\\,\\mu)`."""
    mu = np.asarray(mu, dtype=float)
    mc, r = _inside(mu)
    return np.where(np.abs(mu) <= 1, _TWO_PI * (mc * np.arcsin(mc) + r), np.abs(mu))


def H(mu):
    """:math:`\\mathcal H(\\mu)` of the first harmonic;
    :math:`\\mathcal H' = (4/\\pi)\\sqrt{1-\\mu^2}` inside, 0 outside."""
    mc, r = _inside(np.asarray(mu, dtype=float))
    return _TWO_PI * (np.arcsin(mc) + mc * r)


def J(mu):
    """:math:`J(\\mu) = (4/3\\pi)(1-\\mu^2)^{3/2}` inside, 0 outside;
    :math:`J' = -(4/\\pi)\\mu\\sqrt{1-\\mu^2}`."""
    _, r = _inside(np.asarray(mu, dtype=float))
    return _FOUR_3PI * r ** 3


def _mus(m, a, b):
    """``mu+-`` and a safe divisor; ``mu = +-inf`` where ``a == 0``."""
    a_safe = np.where(a > 0, a, 1.0)
    with np.errstate(over="ignore", invalid="ignore"):
        mus = [np.where(a > 0, (sgn * b - m) / a_safe, np.copysign(np.inf, sgn * b - m))
               for sgn in (1.0, -1.0)]
    return mus, a_safe


def deadzone_df(m, a, b, derivatives=False):
    """Mean, first and second harmonic of the dead zone for ``u = m + a cos(phi)``.

    Parameters
    ----------
    m, a : array_like
        Mean and amplitude (``a >= 0``); broadcast together.
    b : float
        Half-gap (> 0).
    derivatives : bool
        Also return the partial derivatives.

    Returns
    -------
    F0, F1, F2 : ndarray
        ``f(u) = F0 + F1 cos(phi) + F2 cos(2 phi) + ...``.
    dF : ndarray, shape (3, 2) + broadcast shape, only if ``derivatives``
        ``dF[i, 0] = dFi/dm``, ``dF[i, 1] = dFi/da``.
    """
    if not b > 0:
        raise ValueError(f"b (half-gap) must be > 0, got {b!r}")
    m, a = np.broadcast_arrays(np.asarray(m, dtype=float), np.asarray(a, dtype=float))
    if np.any(a < 0):
        raise ValueError(f"a (amplitude) must be >= 0, got min {a.min()!r}")
    (mp, mm), _ = _mus(m, a, b)
    (cp, rp), (cm, rm) = _inside(mp), _inside(mm)
    # a G(mu), written as |+-b - m| outside |mu| < 1 so that a -> 0 (mu -> inf) stays finite
    aG = [np.where(np.abs(mu) < 1, a * G(np.clip(mu, -1, 1)), np.abs(sgn * b - m))
          for mu, sgn in ((mp, 1), (mm, -1))]
    F0 = m + 0.5 * (aG[0] - aG[1])
    F1 = a * (1.0 - 0.5 * (H(mp) - H(mm)))
    F2 = 0.5 * a * (J(mp) - J(mm))
    if not derivatives:
        return F0, F1, F2
    dF = np.empty((3, 2) + m.shape)
    dF[0, 0] = 1.0 - 0.5 * _TWO_PI * (np.arcsin(cp) - np.arcsin(cm))
    dF[0, 1] = (rp - rm) / np.pi
    dF[1, 0] = _TWO_PI * (rp - rm)
    dF[1, 1] = 1.0 - 0.5 * _TWO_PI * ((np.arcsin(cp) - cp * rp) - (np.arcsin(cm) - cm * rm))
    dF[2, 0] = _TWO_PI * (cp * rp - cm * rm)
    dF[2, 1] = 0.5 * _FOUR_3PI * (rp * (1 + 2 * cp * cp) - rm * (1 + 2 * cm * cm))
    return F0, F1, F2, dF


def _deadzone_ratios(m, a, b):
    """``F0``, ``phi1 = F1/a``, ``psi2 = F2/a^2`` and their (m, a)-derivatives, for ``a > 0``."""
    (mp, mm), _ = _mus(m, a, b)
    (cp, rp), (cm, rm) = _inside(mp), _inside(mm)
    F0, _, _, dF = deadzone_df(m, a, b, derivatives=True)
    phi1 = 1.0 - 0.5 * (H(mp) - H(mm))
    dphi1 = np.array([_FOUR_PI * (rp - rm) / (2 * a),
                      _FOUR_PI * (cp * rp - cm * rm) / (2 * a)])
    jd = J(mp) - J(mm)
    psi2 = jd / (2 * a)
    jpd = -_FOUR_PI * (cp * cp * rp - cm * cm * rm)          # mu+ J'(mu+) - mu- J'(mu-)
    dpsi2 = np.array([_FOUR_PI * (cp * rp - cm * rm) / (2 * a * a),
                      -(jd + jpd) / (2 * a * a)])
    return F0, dF[0], phi1, dphi1, psi2, dpsi2


def _deadzone_harmonics(m, c, s, b):
    """:func:`element_harmonics` of the dead zone in scalar arithmetic (``math``, not numpy:
    for three numbers numpy's call overhead is most of the cost).  The formulas are those
    of :func:`_deadzone_ratios`; ``tests/test_hb.py`` checks them against quadrature."""
    a = math.sqrt(c * c + s * s + (AMPLITUDE_GUARD * b) ** 2)
    F0, dF0m, dF0a = m, 1.0, 0.0
    phi1, dphi1m, dphi1a, jd, jpd, jm = 1.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for sgn in (1.0, -1.0):
        mu = (sgn * b - m) / a
        mc = min(max(mu, -1.0), 1.0)
        r = math.sqrt(1.0 - mc * mc)
        asn = math.asin(mc)
        aG = a * _TWO_PI * (mc * asn + r) if abs(mu) < 1 else abs(sgn * b - m)
        F0 += 0.5 * sgn * aG
        dF0m -= 0.5 * sgn * _TWO_PI * asn
        dF0a += sgn * r / math.pi
        phi1 -= 0.5 * sgn * _TWO_PI * (asn + mc * r)
        dphi1m += sgn * _FOUR_PI * r / (2 * a)
        dphi1a += sgn * _FOUR_PI * mc * r / (2 * a)
        jd += sgn * _FOUR_3PI * r ** 3
        jpd -= sgn * _FOUR_PI * mc * mc * r
        jm += sgn * _FOUR_PI * mc * r
    psi2 = jd / (2 * a)
    dpsi2m, dpsi2a = jm / (2 * a * a), -(jd + jpd) / (2 * a * a)
    z = complex(c, -s)
    dam, dac, das = 0.0, c / a, s / a
    f1, f2 = phi1 * z / 2, psi2 * z * z / 2
    d0 = (dF0m, dF0a * dac, dF0a * das)
    d1 = ((z * (dphi1m + dphi1a * dam)) / 2, (z * dphi1a * dac + phi1) / 2,
          (z * dphi1a * das - 1j * phi1) / 2)
    d2 = ((z * z * (dpsi2m + dpsi2a * dam)) / 2, (z * z * dpsi2a * dac + 2 * psi2 * z) / 2,
          (z * z * dpsi2a * das - 2j * psi2 * z) / 2)
    f = np.array([f2.conjugate(), f1.conjugate(), F0, f1, f2])
    df = np.array([[v.conjugate() for v in d2], [v.conjugate() for v in d1], d0, d1, d2],
                  dtype=complex)
    return f, df


def element_harmonics(kind, m, c, s, b=0.0, fast=True):
    """Two-sided complex harmonics of ``g(u)``, ``u = m + c cos(theta) + s sin(theta)``.

    ``fast=False`` evaluates the dead zone through the vectorised :func:`deadzone_df`
    (the reference the scalar fast path is tested against).

    Returns
    -------
    f : ndarray of complex, shape (2K+1,)
        Coefficients of ``exp(i k theta)``, ``k = -K..K`` (``K`` = 2 for the dead zone,
        3 for the cubic, 1 for the linear element).
    df : ndarray of complex, shape (2K+1, 3)
        Derivatives with respect to ``(m, c, s)``.
    """
    z = c - 1j * s
    du = np.array([[0, 0.5, 0.5j], [1, 0, 0], [0, 0.5, -0.5j]], dtype=complex)  # (k, var)
    u = np.array([np.conj(z) / 2, m, z / 2])
    if kind == "linear":
        return u, du
    if kind == "cubic":
        u2 = np.convolve(u, u)
        du3 = np.column_stack([3.0 * np.convolve(u2, du[:, v]) for v in range(3)])
        return np.convolve(u2, u), du3
    if kind != "deadzone":
        raise ValueError(f"kind must be 'deadzone', 'cubic' or 'linear', got {kind!r}")
    if fast:
        return _deadzone_harmonics(float(m), float(c), float(s), float(b))
    a = np.sqrt(c * c + s * s + (AMPLITUDE_GUARD * b) ** 2)
    F0, dF0, phi1, dphi1, psi2, dpsi2 = _deadzone_ratios(m, a, b)
    da = np.array([0.0, c / a, s / a])                                   # d a / d(m, c, s)
    dz = np.array([0.0, 1.0, -1.0j])
    f1, f2 = phi1 * z / 2, psi2 * z * z / 2
    d0 = np.array([dF0[0], dF0[1] * da[1], dF0[1] * da[2]], dtype=complex)
    d1 = (z * (dphi1[0] * np.array([1, 0, 0]) + dphi1[1] * da) + phi1 * dz) / 2
    d2 = (z * z * (dpsi2[0] * np.array([1, 0, 0]) + dpsi2[1] * da) + 2 * psi2 * z * dz) / 2
    f = np.array([np.conj(f2), np.conj(f1), F0, f1, f2])
    df = np.array([np.conj(d2), np.conj(d1), d0, d1, d2])
    return f, df


def modulation_coefficients(modulation):
    """Two-sided complex coefficients ``m_l``, ``l = -L..L``, of ``m(theta)``."""
    L = max((o for o, _, _ in modulation.harmonics), default=0)
    out = np.zeros(2 * L + 1, dtype=complex)
    out[L] = modulation.mean
    if modulation.harmonics:
        o, amp, ph = (np.array(v) for v in zip(*modulation.harmonics))
        np.add.at(out, L + o.astype(int), amp * np.exp(1j * ph) / 2)
        np.add.at(out, L - o.astype(int), amp * np.exp(-1j * ph) / 2)
    return out


_ORDER = {"deadzone": 2, "cubic": 3, "linear": 1}    # highest harmonic of g(u) kept


def _projection(mod, K):
    """``T`` of shape (2, 2K+1): ``p_k = sum_j T_kj f_j``, ``T_kj = m_{k-j}`` (k = 0, 1)."""
    L = (mod.size - 1) // 2
    lag = np.arange(2)[:, None] - np.arange(-K, K + 1)[None, :]          # k - j
    return np.where(np.abs(lag) <= L, mod[np.clip(lag + L, 0, 2 * L)], 0.0)


def project_product(mod, f, df):
    """Mean and first harmonic ``[P0, Pc, Ps]`` of ``m(theta) g(u)`` and their derivatives.

    .. math:: p_k = \\sum_j m_{k-j} f_j ,\\qquad P_0 = p_0,\\ P_c - i P_s = 2 p_1 .

    Returns
    -------
    P : ndarray, shape (3,)
    dP : ndarray, shape (3, 3)
    """
    T = _projection(mod, (f.size - 1) // 2)
    p, dp = T @ f, T @ df
    P = np.array([p[0].real, 2 * p[1].real, -2 * p[1].imag])
    dP = np.vstack([dp[0].real, 2 * dp[1].real, -2 * dp[1].imag])
    return P, dP


class DFProblem:
    """The describing-function HB residual (size ``3n``) of a System.

    Parameters
    ----------
    system : System
        Its excitation may hold the mean and harmonics of order 1 only.

    Attributes
    ----------
    size : int
        ``3 n``.
    fourier : Fourier
        The ``H = 1`` basis behind the layout, the linear operator and the reconstruction.
    """

    def __init__(self, system):
        fr = getattr(system, "friction", None)
        if fr is not None and fr.mu != 0:
            raise ValueError(DF_FRICTION_UNSUPPORTED)
        self.system = system
        self.n = system.ndof
        self.fourier = Fourier(1)
        self.size = 3 * self.n
        self.dofs = np.arange(self.n)
        self.full = self
        self._mods = [modulation_coefficients(e.modulation) for e in system.elements]
        self._excitation = Excitation(system, self.fourier)   # fails on harmonics of order > 1
        # elements reading the same input through the same g share its harmonics; each
        # member's projection p_k = sum_j m_{k-j} f_j (k = 0, 1) is a fixed matrix T
        groups = {}
        for i, e in enumerate(system.elements):
            groups.setdefault((e.kind, e.gap, e.direction.tobytes()), (e, []))[1].append(i)
        self._groups = [(e, members, np.array([_projection(self._mods[i], _ORDER[e.kind])
                                               for i in members]))
                        for e, members in groups.values()]
        self._V = np.array([e.vector for e in system.elements]).reshape(-1, self.n)
        self._W = np.array([e.direction for e in system.elements]).reshape(-1, self.n)

    def __repr__(self):
        return f"DFProblem({self.system.name!r})"

    def residual(self, X, omega):
        """Residual and its analytic derivatives.

        Parameters
        ----------
        X : ndarray, shape (3n,)
            ``[q0, qc, qs]``, each of shape (n,).
        omega : float

        Returns
        -------
        R : ndarray, shape (3n,)
        dR_dX : ndarray, shape (3n, 3n)
        dR_domega : ndarray, shape (3n,)
        """
        X = np.asarray(X, dtype=float)
        if X.shape != (self.size,):
            raise ValueError(f"X must have shape ({self.size},), got {X.shape}")
        sysm = self.system
        A, dA = dynamic_stiffness(sysm.M, sysm.C, sysm.K, self.fourier, omega)
        F, dF = self._excitation.real(omega)
        P, dP = self.element_projections(X)
        R = A @ X - F + (P.T @ self._V).ravel()
        Jx = np.einsum("eij,ea,eb->iajb", dP, self._V, self._W).reshape(self.size, self.size)
        Jx += A
        return R, Jx, dA @ X - dF

    def element_projections(self, X):
        """``[P0, Pc, Ps]`` of every element's force ``m_e g_e(u_e)`` and their derivatives
        with respect to the element input's ``(m, c, s)``.

        Returns
        -------
        P : ndarray, shape (E, 3)
        dP : ndarray, shape (E, 3, 3)
            The residual's Jacobian is ``A + sum_e dP_e (x) n_e w_e^T``; Hill's method
            (:func:`hbgear.hb.hill`) uses ``dP_e`` as the element's harmonic matrix.
        """
        Q = np.asarray(X, dtype=float).reshape(3, self.n)
        ne = len(self.system.elements)
        P, dP = np.empty((ne, 3)), np.empty((ne, 3, 3))
        for e, members, T in self._groups:
            m, c, s = Q @ e.direction
            f, df = element_harmonics(e.kind, m, c, s, e.gap)
            p, dp = T @ f, T @ df                     # (members, 2), (members, 2, 3)
            P[members] = np.column_stack([p[:, 0].real, 2 * p[:, 1].real, -2 * p[:, 1].imag])
            dP[members] = np.stack([dp[:, 0].real, 2 * dp[:, 1].real, -2 * dp[:, 1].imag], axis=1)
        return P, dP

    def expand(self, X, omega):
        """The full harmonic vector: ``X`` itself (the DF does not condense)."""
        return np.asarray(X, dtype=float).copy()

    def restrict(self, X_full):
        """The components of a full harmonic vector this problem holds: all of them."""
        return np.asarray(X_full, dtype=float).copy()

    def linear_solution(self, omega):
        """Contact-linearised solution (see :meth:`hbgear.hb.aft.HBProblem.linear_solution`)."""
        from .aft import HBProblem
        return HBProblem(self.system, 1).linear_solution(omega)

    def reconstruct(self, X, tau, omega):
        """``q(tau)`` and ``q'(tau)``, each of shape ``(len(tau), n)``."""
        q, dq = self.fourier.synthesize(np.asarray(X, dtype=float).reshape(3, self.n),
                                        omega * np.asarray(tau, dtype=float).ravel())
        return q, omega * dq

    def extrema(self, X, dof=None, refine=True):
        """``(min, max)`` of DOF ``dof`` (default: the mesh DOF, else 0) over a period
        (``X`` of shape ``(m, 3n)``: arrays of shape (m,); see :meth:`HBProblem.extrema`)."""
        if dof is None:
            dof = self.system.mesh.dof if self.system.mesh is not None else 0
        if not 0 <= dof < self.n:
            raise ValueError(f"dof must be in [0, {self.n}), got {dof!r}")
        X = np.asarray(X, dtype=float)
        Q = X.reshape(X.shape[:-1] + (3, self.n))
        return self.fourier.extrema(Q[..., dof], refine)

    def lam_min(self, X, dof=None):
        """Minimum of ``lam`` (or ``dof``) over a period."""
        return self.extrema(X, dof)[0]

    def lam_max(self, X, dof=None):
        """Maximum of ``lam`` (or ``dof``) over a period."""
        return self.extrema(X, dof)[1]
