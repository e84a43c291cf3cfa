"""The linear part of the harmonic-balance residual: dynamic stiffness and excitation.

For the harmonic-major layout of :mod:`hbgear.hb.fourier` and the base frequency
:math:`w = \\Omega/\\nu`,

.. math::

    A(w) = I \\otimes K + w\\, D \\otimes C + w^2\\, D^2 \\otimes M ,

which on harmonic ``k`` is the real form of the complex dynamic stiffness
:math:`K - (k w)^2 M + i k w C` acting on :math:`q_c - i q_s`:

.. math::

    \\begin{bmatrix} K - (kw)^2 M & kw C \\\\ -kw C & K - (kw)^2 M \\end{bmatrix}
    \\begin{bmatrix} q_{c,k} \\\\ q_{s,k} \\end{bmatrix} .

``M`` is used as given (the gear's is unit lower-triangular, not symmetric).

The excitation harmonic of order ``l`` (frequency ``l Omega``) sits at harmonic
``l nu``; its coefficients scale as :math:`\\Omega^p` (``Harmonic.omega_power``), so
:math:`\\partial F/\\partial\\Omega = p\\,\\Omega^{p-1} F_l`.
"""
from __future__ import annotations

import numpy as np


def dynamic_stiffness(M, C, K, fourier, omega):
    """The block matrix ``A(Omega/nu)`` and its derivative with respect to ``Omega``.

    Parameters
    ----------
    M, C, K : ndarray, shape (n, n)
    fourier : Fourier
    omega : float
        Excitation frequency ``Omega``.

    Returns
    -------
    A, dA_domega : ndarray, shape ((2H+1) n, (2H+1) n)
    """
    w = omega / fourier.nu
    K0, C1, M2 = _blocks(M, C, K, fourier)
    A = K0 + w * C1 + (w * w) * M2
    dA = (C1 + (2.0 * w) * M2) / fourier.nu
    return A, dA


def _blocks(M, C, K, fourier):
    """``I (x) K``, ``D (x) C`` and ``D^2 (x) M``, cached on ``fourier`` per matrix triple
    (a continuation evaluates them thousands of times; the model's arrays are read-only)."""
    cache = fourier.__dict__.setdefault("_linear_blocks", [])
    for key, value in cache:
        if key[0] is M and key[1] is C and key[2] is K:
            return value
    I = np.eye(fourier.size)
    D = fourier.D
    value = (np.kron(I, K), np.kron(D, C), np.kron(D @ D, M))
    cache.append(((M, C, K), value))
    del cache[:-4]
    return value


def excitation_vector(system, fourier, omega):
    """The harmonic vector of ``F(tau)`` and its ``Omega``-derivative.

    Parameters
    ----------
    system : System
    fourier : Fourier
    omega : float

    Returns
    -------
    F, dF_domega : ndarray, shape ((2H+1) n,)

    Raises
    ------
    ValueError
        If an excitation harmonic ``l`` needs harmonic ``l nu > H``.
    """
    n = system.ndof
    F = np.zeros((fourier.size, n))
    dF = np.zeros((fourier.size, n))
    F[0] = system.mean_force
    for h in system.harmonics:
        k = h.order * fourier.nu
        if k > fourier.H:
            raise ValueError(f"H (number of harmonics) must be >= {k} to hold the excitation of "
                             f"order {h.order} with nu = {fourier.nu}, got H = {fourier.H}")
        p = h.omega_power
        scale = omega ** p
        dscale = p * omega ** (p - 1) if p else 0.0
        rows = [fourier.index(k, "cos"), fourier.index(k, "sin")]
        F[rows] += scale * np.stack([h.cos, h.sin])
        dF[rows] += dscale * np.stack([h.cos, h.sin])
    return F.ravel(), dF.ravel()


def modulation_samples(element, fourier):
    """``m_e`` at the sample phases: ``m(theta) = mean + sum amp cos(order nu theta + phase)``.

    Returns
    -------
    ndarray, shape (N,)
    """
    mod = element.modulation
    out = np.full(fourier.N, float(mod.mean))
    if mod.harmonics:
        order, amp, phase = (np.array(v, dtype=float) for v in zip(*mod.harmonics))
        out += amp @ np.cos(np.outer(order * fourier.nu, fourier.theta) + phase[:, None])
    return out


# ------------------------------------------------------------ per-harmonic complex form
# On harmonic k >= 1 a real pair (c_k, s_k) is the complex number c_k - i s_k, and a real
# 2x2 block [[a, b], [-b, a]] acting on the pair is the complex number a + i b.  Harmonic 0
# is real.  The residuals work on these (H+1, ...) arrays: the dynamic stiffness is then
# block diagonal, and the condensation of the linear DOFs is a batch of small solves.


def to_complex(Y):
    """Real harmonic-major rows ``(2H+1, ...)`` -> complex ``(H+1, ...)``: ``c_k - i s_k``."""
    Y = np.asarray(Y)
    out = np.empty(((Y.shape[0] + 1) // 2,) + Y.shape[1:], dtype=complex)
    out[0] = Y[0]
    out[1:] = Y[1::2] - 1j * Y[2::2]
    return out


def to_real(Yc):
    """Inverse of :func:`to_complex` (harmonic 0 keeps its real part)."""
    out = np.empty((2 * Yc.shape[0] - 1,) + Yc.shape[1:])
    out[0] = Yc[0].real
    out[1::2] = Yc[1:].real
    out[2::2] = -Yc[1:].imag
    return out


def real_block_diagonal(Zc):
    """The real matrix ``((2H+1) p, (2H+1) q)`` (harmonic-major rows and columns) of
    complex per-harmonic blocks ``Zc`` of shape ``(H+1, p, q)``: block
    ``[[Re Z_k, Im Z_k], [-Im Z_k, Re Z_k]]`` on harmonic k, ``Re Z_0`` on the mean."""
    H1, p, q = Zc.shape
    out = np.zeros((2 * H1 - 1, p, 2 * H1 - 1, q))
    out[0, :, 0, :] = Zc[0].real
    c = np.arange(1, H1) * 2 - 1
    s = c + 1
    a, b = Zc[1:].real, Zc[1:].imag
    out[c, :, c, :] = a
    out[c, :, s, :] = b
    out[s, :, c, :] = -b
    out[s, :, s, :] = a
    return out.reshape((2 * H1 - 1) * p, (2 * H1 - 1) * q)


_BLOCK_INDEX = {}


def _block_index(H1, p, q):
    """``(dest, src, sign)`` of :func:`add_real_block_diagonal` for blocks of shape
    ``(H1, p, q)``: the flat positions in ``J`` and in the float view of ``Zc`` (``Re, Im``
    interleaved), with the sign of each entry, made once per shape."""
    key = (H1, p, q)
    if key not in _BLOCK_INDEX:
        n = 2 * H1 - 1
        i, j = np.arange(p)[:, None], np.arange(q)[None, :]
        dest, src, sign = [], [], []

        def put(row, col, k, part, sg):      # J[row, i, col, j] += sg * part(Zc[k, i, j])
            dest.append(((row * p + i) * n + col) * q + j)
            src.append(2 * ((k * p + i) * q + j) + part)
            sign.append(np.full((p, q), sg))
        put(0, 0, 0, 0, 1.0)
        for k in range(1, H1):
            c, s = 2 * k - 1, 2 * k
            put(c, c, k, 0, 1.0)
            put(c, s, k, 1, 1.0)
            put(s, c, k, 1, -1.0)
            put(s, s, k, 0, 1.0)
        _BLOCK_INDEX[key] = tuple(np.concatenate([a.ravel() for a in arrays])
                                  for arrays in (dest, src, sign))
    return _BLOCK_INDEX[key]


def add_real_block_diagonal(J, Zc):
    """``J += real_block_diagonal(Zc)``, in place (``J`` C-contiguous, of that shape): one
    gather from ``Zc`` and one scatter into ``J`` (the entries are distinct)."""
    dest, src, sign = _block_index(*Zc.shape)
    Jf = J.reshape(-1)
    Jf[dest] += np.ascontiguousarray(Zc).view(float).reshape(-1)[src] * sign
    return J


def harmonic_stiffness(M, C, K, fourier, omega):
    """Complex dynamic stiffness of every harmonic and its ``Omega``-derivative.

    .. math:: Z_k = K - (k w)^2 M + i k w C, \\qquad k = 0..H,\\ w = \\Omega/\\nu,

    the complex form of the blocks of :func:`dynamic_stiffness`.

    Returns
    -------
    Z, dZ_domega : ndarray of complex, shape (H+1, n, n)
    """
    w = omega / fourier.nu
    k = np.arange(fourier.H + 1, dtype=float)[:, None, None]
    Z = K + (1j * w) * k * C - (w * w) * (k * k) * M
    dZ = (1j * k * C - (2.0 * w) * (k * k) * M) / fourier.nu
    return Z, dZ


class Excitation:
    """``F(tau)`` in the per-harmonic complex form, with the ``Omega`` powers factored out
    (built once per problem; :func:`excitation_vector` gives the same in the real layout).

    Raises
    ------
    ValueError
        If an excitation harmonic ``l`` needs harmonic ``l nu > H``.
    """

    def __init__(self, system, fourier):
        excitation_vector(system, fourier, 1.0)      # the same checks and messages
        n = system.ndof
        self.mean = np.zeros((fourier.H + 1, n), dtype=complex)
        self.mean[0] = system.mean_force
        self.terms = {}             # omega power -> (H+1, n) complex coefficients
        for h in system.harmonics:
            F = self.terms.setdefault(h.omega_power, np.zeros((fourier.H + 1, n), dtype=complex))
            F[h.order * fourier.nu] += h.cos - 1j * h.sin
        self._real = (to_real(self.mean).ravel(),
                      {p: to_real(Fp).ravel() for p, Fp in self.terms.items()})

    @staticmethod
    def combine(mean, terms, omega):
        """``F`` and ``dF/dOmega`` from the mean and the terms ``{power: coefficients}``."""
        F, dF = mean.copy(), np.zeros_like(mean)
        for p, Fp in terms.items():
            F += omega ** p * Fp
            if p:
                dF += p * omega ** (p - 1) * Fp
        return F, dF

    def __call__(self, omega):
        """``F`` and ``dF/dOmega``, each of shape (H+1, n) complex."""
        return self.combine(self.mean, self.terms, omega)

    def real(self, omega):
        """``F`` and ``dF/dOmega`` in the real layout, each of shape ((2H+1) n,)."""
        return self.combine(*self._real, omega)
