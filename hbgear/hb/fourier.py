"""Real Fourier bases, the DFT matrices of the AFT and the harmonic derivative operator.

A periodic signal of the phase :math:`\\theta = (\\Omega/\\nu)\\tau` is truncated to

.. math::

    q(\\theta) = q_0 + \\sum_{k=1}^{H} q_{c,k} \\cos k\\theta + q_{s,k} \\sin k\\theta ,

so that ``nu`` > 1 admits sub-harmonic solutions of period :math:`\\nu T`,
:math:`T = 2\\pi/\\Omega` (multi-harmonic HB).

**Unknown layout (harmonic-major).**  The coefficients of one scalar signal are
ordered ``[q0, qc1, qs1, ..., qcH, qsH]`` (``2H+1`` entries).  For ``n`` DOFs the
harmonic-balance vector is ``X = Q.ravel()`` with ``Q`` of shape ``(2H+1, n)``:
``X[j*n + i]`` is coefficient ``j`` of DOF ``i``.  A linear operator acting on
every harmonic with the matrix ``B`` is then ``kron(A, B)``, ``A`` acting on the
coefficient index.  The same layout is used by the describing function (``H = 1``)
and by Hill's method.

The time samples are :math:`\\theta_j = 2\\pi j/N`, ``j = 0..N-1``; ``N >= 4H+1``
makes the AFT of a cubic exact (no aliasing into harmonics ``<= H``).

This is the small object of pyHarm's design (STYLE.md): the DFT matrices and the
derivative operator in one place, tested by a round trip (``cos`` gives
``[0, 1, 0, ...]``).
"""
from __future__ import annotations

import math

import numpy as np

from .._memory import check_memory

AFT_OVERSAMPLING = 4   # N >= 4H + 1: exact for cubic terms (H + 3H < N)
FINE_SAMPLES = 1024    # samples of the fine reconstruction behind extrema()
REFINE_ITER = 3        # Newton steps on q'(theta) = 0 to polish a sampled extremum: from a
                       # sample within pi/1024 of it, 3 quadratic steps reach round-off


def _check_int(name, value, low, what):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} ({what}) must be an integer >= {low}, got {value!r}")
    return int(value)


def min_samples(H):
    """The smallest admissible number of time samples, ``4H + 1``."""
    return AFT_OVERSAMPLING * H + 1


SAMPLES_PER_HARMONIC = 8   # default N ~ 8H: the dead zone's kink costs O(1/N^2) in the AFT;
                           # at H = 15 the gear's lam_min is off by 2.5e-3 at N = 64, 4e-5 at 128


def fourier_bytes(H, N):
    """Bytes of the tables of a :class:`Fourier` basis: ``E`` and ``E_inv`` (``N (2H+1)``
    each) and the derivative matrix ``D`` (``(2H+1)^2``), float64."""
    S = 2 * H + 1
    return 8.0 * (2.0 * N * S + S * S)


def default_samples(H):
    """Default ``N``: the power of 2 at or above ``8H`` (at least 16, and >= 4H + 1)."""
    return max(16, 2 ** math.ceil(math.log2(max(min_samples(H), SAMPLES_PER_HARMONIC * H))))


def alias(name, value, symbol, old, default=None):
    """One setting given by its public name (``harmonics``, ``subharmonic``, ``samples``) or
    by the symbol of the equations (``H``, ``nu``, ``N``): the one given, else ``default``;
    both given and different is a ValueError naming both."""
    if value is None:
        return default if old is None else old
    if old is not None and old != value:
        raise ValueError(f"{name} and {symbol} name the same setting, got {name}={value!r} "
                         f"and {symbol}={old!r}")
    return value


class SettingNames:
    """The public names of the harmonic-balance settings, read from their symbols in the
    equations: ``harmonics`` is ``H``, ``subharmonic`` is ``nu``, ``samples`` is ``N``."""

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


class Fourier(SettingNames):
    """Truncated real Fourier basis with ``H`` harmonics of ``Omega / nu``.

    The public names of the settings are ``harmonics``, ``subharmonic`` and ``samples``;
    ``H``, ``nu`` and ``N`` are their symbols in the equations (both spellings are
    accepted as keywords and readable as attributes).

    Parameters
    ----------
    harmonics (H) : int
        Number of harmonics (>= 1).
    samples (N) : int, optional
        Number of time samples per base period, ``N >= 4H + 1``; default
        :func:`default_samples`.
    subharmonic (nu) : int
        Sub-harmonic index (>= 1): the base frequency is ``Omega / nu``.

    Attributes
    ----------
    theta : ndarray, shape (N,)
        Sample phases ``2 pi j / N``.
    E : ndarray, shape (N, 2H+1)
        Synthesis (inverse DFT): samples ``u = E @ U`` of a signal with coefficients ``U``.
    E_inv : ndarray, shape (2H+1, N)
        Analysis (DFT): ``U = E_inv @ u``; ``E_inv @ E = I`` for ``N >= 2H + 1``.
    D : ndarray, shape (2H+1, 2H+1)
        Derivative with respect to ``theta`` on the coefficients,
        ``d/dtheta (c cos k theta + s sin k theta) = k s cos k theta - k c sin k theta``;
        with respect to ``tau`` it is ``(Omega / nu) D``.
    orders : ndarray of int, shape (2H+1,)
        Harmonic number of each coefficient, ``[0, 1, 1, 2, 2, ..., H, H]``.
    """

    def __init__(self, H=None, N=None, nu=None, *, harmonics=None, samples=None,
                 subharmonic=None):
        H = alias("harmonics", harmonics, "H", H)
        if H is None:
            raise ValueError("harmonics (H) must be given")
        N = alias("samples", samples, "N", N)
        nu = alias("subharmonic", subharmonic, "nu", nu, 1)
        self.H = _check_int("H", H, 1, "number of harmonics")
        self.nu = _check_int("nu", nu, 1, "sub-harmonic index")
        self.N = default_samples(self.H) if N is None else _check_int("N", N, 1, "time samples")
        if self.N < min_samples(self.H):
            raise ValueError(f"N (time samples) must be >= 4H+1 = {min_samples(self.H)} "
                             f"for H = {self.H}, got {self.N}")
        need = fourier_bytes(self.H, self.N)
        if N is not None and 2.0 * self.N * (2 * self.H + 1) > need / 2:
            check_memory("samples", self.N, need, f"the Fourier tables of H = {self.H}, "
                         f"N = {self.N}")
        check_memory("harmonics", self.H, need, f"the Fourier tables of H = {self.H}, "
                     f"N = {self.N}")
        self.size = 2 * self.H + 1
        self.orders = np.concatenate([[0], np.repeat(np.arange(1, self.H + 1), 2)])
        self.theta = 2.0 * np.pi * np.arange(self.N) / self.N
        self.E, _ = self.basis(self.theta)
        weights = np.full(self.size, 2.0 / self.N)
        weights[0] = 1.0 / self.N
        self.E_inv = weights[:, None] * self.E.T
        k = np.arange(1, self.H + 1, dtype=float)
        D = np.zeros((self.size, self.size))
        D[2 * k.astype(int) - 1, 2 * k.astype(int)] = k      # cos row <- k * sin coefficient
        D[2 * k.astype(int), 2 * k.astype(int) - 1] = -k     # sin row <- -k * cos coefficient
        self.D = D

    def __repr__(self):
        return f"Fourier(H={self.H}, N={self.N}, nu={self.nu})"

    def basis(self, theta):
        """Basis functions and their ``theta``-derivatives at ``theta``.

        Parameters
        ----------
        theta : array_like, shape (m,)

        Returns
        -------
        B, dB : ndarray, shape (m, 2H+1)
            ``[1, cos th, sin th, ..., cos H th, sin H th]`` and its derivative.
        """
        theta = np.atleast_1d(np.asarray(theta, dtype=float))
        kt = theta[:, None] * np.arange(1, self.H + 1)
        k = np.arange(1, self.H + 1)
        B = np.empty((theta.size, self.size))
        dB = np.zeros((theta.size, self.size))
        B[:, 0] = 1.0
        B[:, 1::2], B[:, 2::2] = np.cos(kt), np.sin(kt)
        dB[:, 1::2], dB[:, 2::2] = -k * np.sin(kt), k * np.cos(kt)
        return B, dB

    def galerkin(self, s):
        """Galerkin matrices of the multiplication by sampled signals: ``E_inv diag(s) E``.

        The entry ``(j, k)`` is a sum of ``s`` against the product of two basis functions,
        a cosine or sine of order ``|o_j - o_k|`` or ``o_j + o_k <= 2H``, so it needs only
        the sums :math:`\\sum_n s_n \\cos m\\theta_n` and :math:`\\sum_n s_n \\sin m\\theta_n`,
        ``m = 0..2H`` (exact for any ``N``; ``O(H N)`` instead of ``O(H^2 N)``).

        Parameters
        ----------
        s : ndarray, shape (N, E)

        Returns
        -------
        ndarray, shape (E, 2H+1, 2H+1)
        """
        return self.galerkin_sums(self._maps()[0] @ s)

    def _maps(self):
        if getattr(self, "_galerkin_maps", None) is None:
            self._galerkin_maps = self._galerkin_tables()
        return self._galerkin_maps

    def galerkin_sums(self, v):
        """:meth:`galerkin` from the sums it reads: ``v = dft @ s``, the
        :math:`\\sum_n s_n \\cos m\\theta_n` (rows ``m = 0..2H``) over the
        :math:`\\sum_n s_n \\sin m\\theta_n`; ``N`` times the means
        :math:`\\overline{s \\cos m\\theta}`, :math:`\\overline{s \\sin m\\theta}`, which
        :mod:`hbgear.hb.exact` gives in closed form.

        Parameters
        ----------
        v : ndarray, shape (2 (2H+1), E)

        Returns
        -------
        ndarray, shape (E, 2H+1, 2H+1)
        """
        _, idx1, idx2, weight = self._maps()
        v = np.concatenate([v, -v])
        A = np.take(v, idx1, axis=0)
        A += np.take(v, idx2, axis=0)
        A *= weight
        return A.transpose(2, 0, 1)

    def _galerkin_tables(self):
        """The signed DFT rows and the two terms of every product of basis functions:
        cos a cos b = [cos(a-b) + cos(a+b)]/2, cos a sin b = [sin(a+b) - sin(a-b)]/2,
        sin a cos b = [sin(a+b) + sin(a-b)]/2, sin a sin b = [cos(a-b) - cos(a+b)]/2,
        as indices into ``[cos sums, sin sums, -cos sums, -sin sums]``."""
        m = np.arange(2 * self.H + 1)
        rows = np.vstack([np.cos(np.outer(m, self.theta)), np.sin(np.outer(m, self.theta))])
        dft = rows
        sin0, neg = 2 * self.H + 1, 2 * (2 * self.H + 1)   # offsets of the sine and negated sums
        o = self.orders
        is_sin = np.zeros(self.size, dtype=bool)
        is_sin[2::2] = True
        a, b = o[:, None], o[None, :]
        sa, sb = is_sin[:, None], is_sin[None, :]
        d, sgn = np.abs(a - b), np.sign(a - b)
        # first term, order |a - b| (sin(a-b) = sgn sin|a-b|; sin 0 = 0 sits at index sin0)
        sign1 = np.where(sa == sb, 1, np.where(sa, sgn, -sgn))
        idx1 = np.where(sa == sb, d, sin0 + d) + np.where(sign1 < 0, neg, 0)
        # second term, order a + b
        idx2 = np.where(sa == sb, a + b, sin0 + a + b) + np.where(sa & sb, neg, 0)
        weight = (np.where(np.arange(self.size) == 0, 1.0, 2.0) / (2.0 * self.N))[:, None, None]
        return dft, idx1, idx2, weight

    def index(self, k, part):
        """Position of harmonic ``k`` in the coefficient vector; ``part`` is ``"cos"`` or ``"sin"``
        (ignored for ``k = 0``)."""
        if k == 0:
            return 0
        if part not in ("cos", "sin"):
            raise ValueError(f"part must be 'cos' or 'sin', got {part!r}")
        return 2 * k - 1 if part == "cos" else 2 * k

    def coefficients(self, samples):
        """Coefficients of sampled signals (``E_inv @ samples``), shape ``(2H+1,) + samples.shape[1:]``.
        """
        return self.E_inv @ np.asarray(samples, dtype=float)

    def synthesize(self, Q, theta):
        """Signals with coefficients ``Q`` (shape (2H+1, ...)) at ``theta``, and their
        ``theta``-derivatives."""
        B, dB = self.basis(theta)
        Q = np.asarray(Q, dtype=float)
        return B @ Q, dB @ Q

    def extrema(self, U, refine=True):
        """Minimum and maximum over one base period of the scalar signal with coefficients ``U``.

        Sampled on :data:`FINE_SAMPLES` phases, then polished by Newton steps on
        :math:`u'(\\theta) = 0` (kept only where they improve on the sample).

        Parameters
        ----------
        U : ndarray, shape (2H+1,) or (m, 2H+1)
            One signal, or ``m`` signals at once (the cost per call hardly depends on m).
        refine : bool
            Polish by Newton; without it the sampled extremes are off by at most
            :math:`|u''| (\\pi/N_f)^2/2` (:math:`N_f` = :data:`FINE_SAMPLES`), about ``5e-6 |u''|``.

        Returns
        -------
        umin, umax : float, or ndarray of shape (m,) for ``m`` signals
        """
        U = np.asarray(U, dtype=float)
        one = U.ndim == 1
        U2 = U[None] if one else U
        if getattr(self, "_fine", None) is None:     # the fine grid's basis, built once
            theta = 2.0 * np.pi * np.arange(FINE_SAMPLES) / FINE_SAMPLES
            self._fine = (theta, self.basis(theta)[0].T.copy())
        theta, Bt = self._fine
        u = U2 @ Bt                                   # (m, FINE_SAMPLES)
        lo, hi = u.min(axis=1), u.max(axis=1)
        if not refine:
            return (float(lo[0]), float(hi[0])) if one else (lo, hi)
        th = theta[np.stack([u.argmin(axis=1), u.argmax(axis=1)], axis=1)]   # (m, 2)
        k = np.arange(1, self.H + 1, dtype=float)
        c, s = U2[:, 1::2, None], U2[:, 2::2, None]   # (m, H, 1)
        kc, ks = k[:, None] * c, k[:, None] * s
        kk = k[None, :, None]
        for _ in range(REFINE_ITER):
            cs, sn = np.cos(kk * th[:, None, :]), np.sin(kk * th[:, None, :])   # (m, H, 2)
            d1 = (ks * cs - kc * sn).sum(axis=1)
            d2 = -(kk * (kc * cs + ks * sn)).sum(axis=1)
            step = np.where(d2 != 0, d1 / np.where(d2 != 0, d2, 1.0), 0.0)
            th = th - np.clip(step, -np.pi / FINE_SAMPLES, np.pi / FINE_SAMPLES)
        kt = kk * th[:, None, :]
        refined = U2[:, :1] + (c * np.cos(kt) + s * np.sin(kt)).sum(axis=1)     # (m, 2)
        lo, hi = np.minimum(lo, refined[:, 0]), np.maximum(hi, refined[:, 1])
        return (float(lo[0]), float(hi[0])) if one else (lo, hi)
