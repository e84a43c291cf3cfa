"""Exact Galerkin matrix of a dead zone's linearisation, from located contact crossings.

The linearised dead-zone force of an element is :math:`s(\\theta)\\, w\\cdot p` with
:math:`s = m(\\theta)\\chi(\\theta)`, where :math:`\\chi = 1` on the contact arcs
:math:`|u(\\theta)| > b` and 0 in the gap.  The AFT samples the step :math:`\\chi`
on ``N`` points, so its Galerkin matrix :math:`E^{-1}\\operatorname{diag}(s) E` carries an
``O(1/N)`` error that is exact for the discrete residual (Newton needs that) but
too coarse for Hill's method.  Here the crossings :math:`u(\\theta_i) = \\pm b` are
located (fine sampling, then bisection), so that

.. math::

    \\hat\\chi_q = \\frac{1}{2\\pi}\\sum_{\\text{arcs}} \\int_{\\alpha}^{\\beta} e^{-iq\\theta} d\\theta,
    \\qquad \\hat s_p = \\sum_l \\hat m_l\\, \\hat\\chi_{p-l},
    \\qquad T_{kj} = \\hat s_{k-j}\\ (k, j = -H..H)

are exact, and the real-basis matrix is :math:`P_{\\mathrm{out}}\\, T\\, P_{\\mathrm{in}}`
(with :math:`\\hat q_{\\pm k} = (q_{c,k} \\mp i q_{s,k})/2`).
"""
from __future__ import annotations

import numpy as np

CROSSING_SAMPLES_PER_HARMONIC = 32   # fine grid for the sign changes of u -+ b
MIN_CROSSING_SAMPLES = 2048
NEWTON_ITER = 8       # Newton steps on a crossing (quadratic convergence from the secant start)


def _real_to_complex(H):
    """``P_in`` (2H+1, 2H+1) complex: real coefficients -> two-sided coefficients ``-H..H``."""
    P = np.zeros((2 * H + 1, 2 * H + 1), dtype=complex)
    P[H, 0] = 1.0
    k = np.arange(1, H + 1)
    P[H + k, 2 * k - 1], P[H + k, 2 * k] = 0.5, -0.5j
    P[H - k, 2 * k - 1], P[H - k, 2 * k] = 0.5, 0.5j
    return P


def _complex_to_real(H):
    """``P_out`` (2H+1, 2H+1) complex: two-sided ``-H..H`` -> real (take the real part)."""
    P = np.zeros((2 * H + 1, 2 * H + 1), dtype=complex)
    P[0, H] = 1.0
    k = np.arange(1, H + 1)
    P[2 * k - 1, H + k] = 1.0            # c_k = 2 Re p_k = p_k + p_-k
    P[2 * k - 1, H - k] = 1.0
    P[2 * k, H + k] = 1.0j               # s_k = -2 Im p_k = i (p_k - p_-k)
    P[2 * k, H - k] = -1.0j
    return P


def contact_arcs(U, fourier, b, one_sided=False):
    """Arcs ``[alpha, beta]`` of one base period where ``|u(theta)| > b``
    (``u(theta) > b`` when ``one_sided``: a unilateral contact).

    Parameters
    ----------
    U : ndarray, shape (2H+1,)
        Coefficients of ``u``.
    fourier : Fourier
    b : float

    Returns
    -------
    alpha, beta : ndarray, shape (K,)
    """
    cached = fourier.__dict__.get("_crossing_grid")
    if cached is None:                    # the fine grid's basis, built once per Fourier
        M = max(MIN_CROSSING_SAMPLES, CROSSING_SAMPLES_PER_HARMONIC * fourier.H)
        grid = 2.0 * np.pi * np.arange(M + 1) / M
        cached = fourier.__dict__["_crossing_grid"] = (grid, fourier.basis(grid)[0])
    grid, B_grid = cached
    u = B_grid @ U
    roots = []
    for level in ((b,) if one_sided else (b, -b)):
        v = u - level
        roots.append(grid[v == 0.0])                          # crossings on the grid itself
        i = np.flatnonzero(v[:-1] * v[1:] < 0.0)
        if i.size == 0:
            continue
        lo, hi = grid[i], grid[i + 1]
        # secant start, then Newton kept inside the bracket (u is smooth: a few steps
        # reach machine precision, where bisection needed ~50 basis evaluations)
        th = lo + (hi - lo) * v[i] / (v[i] - v[i + 1])
        for _ in range(NEWTON_ITER):
            B, dB = fourier.basis(th)
            f, df = B @ U - level, dB @ U
            step = np.where(df != 0.0, f / np.where(df != 0.0, df, 1.0), 0.0)
            th = np.clip(th - step, lo, hi)
            if np.max(np.abs(step)) < 1e-15:
                break
        roots.append(th)
    edges = np.sort(np.concatenate([[0.0, 2.0 * np.pi], *roots]))
    # np.unique's result, without its import of numpy.ma on first use (a cold start)
    edges = edges[np.concatenate(([True], edges[1:] != edges[:-1]))]
    alpha, beta = edges[:-1], edges[1:]
    u_mid = fourier.basis(0.5 * (alpha + beta))[0] @ U
    on = (u_mid > b) if one_sided else (np.abs(u_mid) > b)
    return alpha[on], beta[on]


def deadzone_galerkin(U, modulation, fourier, b, H_out=None, one_sided=False, arcs=None):
    """Exact Galerkin matrix of multiplication by ``m(theta) chi(theta)``.

    Parameters
    ----------
    U : ndarray, shape (2H+1,)
        Coefficients of the element's input ``u = w . q``.
    modulation : Modulation
        Its harmonic of order ``l`` sits at base harmonic ``l nu``.
    fourier : Fourier
    b : float
        Half-gap.

    H_out : int, optional
        Harmonics of the returned matrix (the arcs still come from all of ``U``).
    one_sided : bool
        A unilateral contact (``u > b`` only).
    arcs : (ndarray, ndarray), optional
        ``contact_arcs(U, fourier, b, one_sided)`` when already known (elements reading
        the same input through the same contact share them).

    Returns
    -------
    ndarray, shape (2H+1, 2H+1)
        Replaces ``E_inv @ diag(m g'(u)) @ E`` of the AFT (``H = H_out`` when given).
    """
    nu = fourier.nu
    H = fourier.H if H_out is None else min(int(H_out), fourier.H)   # rows/columns kept
    alpha, beta = contact_arcs(U, fourier, b, one_sided) if arcs is None else arcs
    orders = [o * nu for o, _, _ in modulation.harmonics]
    L = max(orders, default=0)
    Q = 2 * H + L
    q = np.arange(-Q, Q + 1)
    qs = np.where(q == 0, 1, q)
    arcs = (np.exp(-1j * np.outer(alpha, q)) - np.exp(-1j * np.outer(beta, q))) / (1j * qs)
    chi = np.where(q == 0, np.sum(beta - alpha), arcs.sum(axis=0)) / (2.0 * np.pi)
    m_hat = np.zeros(2 * L + 1, dtype=complex)
    m_hat[L] = modulation.mean
    for (o, amp, ph), l in zip(modulation.harmonics, orders):
        m_hat[L + l] += amp * np.exp(1j * ph) / 2
        m_hat[L - l] += amp * np.exp(-1j * ph) / 2
    s_hat = np.convolve(m_hat, chi)                      # index p + Q + L, p = -(Q+L)..Q+L
    kj = np.arange(-H, H + 1)
    T = s_hat[(kj[:, None] - kj[None, :]) + Q + L]
    return (_complex_to_real(H) @ T @ _real_to_complex(H)).real
