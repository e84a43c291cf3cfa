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
