"""Compiled exact force harmonics of piecewise-linear elements (the optional numba path of
:class:`hbgear.hb.exact.ExactForce`).

:func:`harmonics` is the loop form of :meth:`ExactForce.harmonics_numpy`: the same
crossings (grid brackets, sub-cell excursions at an extremum, Newton on the series), the
same closed-form coefficients of the arcs' indicators, their products with the
modulation and with the input.  It is plain Python (and numpy) that numba compiles; the
numpy form stays the reference and the fallback, and a test checks that both agree to
rounding.  The element kinds are the codes of :mod:`hbgear.model.elements` (numba
freezes them as constants).
"""
from __future__ import annotations

import numpy as np

from ..model.elements import DEADZONE, LINEAR


def _value(U, th, order):
    """``u`` (order 0), ``u'`` (1) or ``u''`` (2) of the series ``U`` at the phase ``th``."""
    H = (U.shape[0] - 1) // 2
    z1 = np.exp(1j * th)
    z = 1.0 + 0.0j
    acc = U[0] if order == 0 else 0.0
    for k in range(1, H + 1):
        z = z * z1
        a, b = U[2 * k - 1], U[2 * k]
        if order == 0:
            acc += a * z.real + b * z.imag
        elif order == 1:
            acc += k * (b * z.real - a * z.imag)
        else:
            acc -= k * k * (a * z.real + b * z.imag)
    return acc


def _newton(U, level, th, lo, hi, derivative, max_iter, tol):
    """Safeguarded Newton on ``u - level`` (or ``u'``) from ``th`` in the bracket
    ``[lo, hi]``: a step that leaves the bracket (or a zero slope) bisects instead."""
    f_lo = _value(U, lo, 1) if derivative else _value(U, lo, 0) - level
    for _ in range(max_iter):
        if derivative:
            f, df = _value(U, th, 1), _value(U, th, 2)
        else:
            f, df = _value(U, th, 0) - level, _value(U, th, 1)
        if f == 0.0:
            return th
        if (f > 0.0) == (f_lo > 0.0):
            lo = th
        else:
            hi = th
        step = f / df if df != 0.0 else np.inf
        new = th - step
        if not (abs(step) < tol or lo < new < hi):     # a converged step is always taken
            new = 0.5 * (lo + hi)
        done = abs(new - th) < tol
        th = new
        if done:
            break
    return th


def _arcs_into(U, level, above, theta, u, du, bound, max_iter, tol, Q, chi, sgn_weight, sgn):
    """Add the coefficients ``chi_q`` (q = 0..Q) of the arcs where ``u > level`` (``above``)
    or ``u < level`` to ``chi``, and ``sgn_weight`` times them to ``sgn``."""
    M = theta.shape[0] - 1
    roots = np.empty(2 * M + 2)
    nr = 0
    for i in range(M):
        v0, v1 = u[i] - level, u[i + 1] - level
        if v0 == 0.0:
            roots[nr] = theta[i]
            nr += 1
        elif v0 * v1 < 0.0:
            th = theta[i] + (theta[i + 1] - theta[i]) * v0 / (v0 - v1)
            roots[nr] = _newton(U, level, th, theta[i], theta[i + 1], False, max_iter, tol)
            nr += 1
        elif (v0 * v1 > 0.0 and du[i] * du[i + 1] < 0.0
              and min(abs(v0), abs(v1)) <= bound):          # a sub-cell excursion?
            lo, hi = theta[i], theta[i + 1]
            te = _newton(U, level, 0.5 * (lo + hi), lo, hi, True, max_iter, tol)
            if (_value(U, te, 0) - level) * v0 < 0.0:
                roots[nr] = _newton(U, level, 0.5 * (lo + te), lo, te, False, max_iter, tol)
                roots[nr + 1] = _newton(U, level, 0.5 * (te + hi), te, hi, False, max_iter, tol)
                nr += 2
    # arcs between consecutive edges 0, roots..., 2 pi, classified at their midpoints
    two_pi = 2.0 * np.pi
    a = 0.0
    for r in range(nr + 1):
        b = roots[r] if r < nr else two_pi
        if b > a:
            d = _value(U, 0.5 * (a + b), 0) - level
            if (d > 0.0) if above else (d < 0.0):
                chi[0] += (b - a) / two_pi
                sgn[0] += sgn_weight * (b - a) / two_pi
                za, zb = np.exp(-1j * a), np.exp(-1j * b)
                pa, pb = 1.0 + 0.0j, 1.0 + 0.0j
                for q in range(1, Q + 1):
                    pa *= za
                    pb *= zb
                    c = (pa - pb) / (2j * np.pi * q)
                    chi[q] += c
                    sgn[q] += sgn_weight * c
        a = max(a, b)


def harmonics(Ug, theta, Bt, dBt, h, kinds, gaps, group_of, m_hat, L, N, max_iter, tol,
              fh, v):
    """Exact force harmonics ``fh`` (2H+1, E) and Galerkin sums ``v`` (2 (2H+1), E),
    written in place.

    Shapes: ``Ug`` (2H+1, g) the inputs of the element groups; ``theta`` (M+1,) the
    bracketing grid, closed, with the basis ``Bt`` and its derivative ``dBt`` (2H+1, M+1)
    and the cell width ``h``; ``kinds``, ``gaps`` (g,) the groups' kinds and gaps;
    ``group_of`` (E,) each element's group; ``m_hat`` (E, 2L+1) the two-sided
    modulation coefficients; ``N`` the AFT samples whose sums ``v`` stands for.
    """
    size2, ng = Ug.shape
    H = (size2 - 1) // 2
    E = group_of.shape[0]
    Q = 2 * H + L
    chi = np.zeros((ng, Q + 1), dtype=np.complex128)
    sgn = np.zeros((ng, Q + 1), dtype=np.complex128)
    for j in range(ng):
        U = Ug[:, j].copy()
        if kinds[j] == LINEAR:
            chi[j, 0] = 1.0
            continue
        u = U @ Bt
        du = U @ dBt
        curv = 0.0
        for k in range(1, H + 1):
            curv += k * k * np.hypot(U[2 * k - 1], U[2 * k])
        bound = 0.5 * h * h * curv
        _arcs_into(U, gaps[j], True, theta, u, du, bound, max_iter, tol, Q, chi[j], 1.0,
                   sgn[j])
        if kinds[j] == DEADZONE:
            _arcs_into(U, -gaps[j], False, theta, u, du, bound, max_iter, tol, Q, chi[j], -1.0,
                       sgn[j])
    Uh = np.empty(2 * H + 1, dtype=np.complex128)        # two-sided input, index k + H
    s = np.empty(4 * H + 1, dtype=np.complex128)         # (m chi)^_p, p = -2H..2H
    for e in range(E):
        j = group_of[e]
        gap = gaps[j] if kinds[j] != LINEAR else 0.0
        U = Ug[:, j]
        Uh[H] = U[0]
        for k in range(1, H + 1):
            Uh[H + k] = 0.5 * (U[2 * k - 1] - 1j * U[2 * k])
            Uh[H - k] = 0.5 * (U[2 * k - 1] + 1j * U[2 * k])
        for p in range(2 * H + 1):
            acc = 0.0j
            for l in range(-L, L + 1):
                q = p - l
                c = chi[j, q] if q >= 0 else np.conj(chi[j, -q])
                acc += m_hat[e, l + L] * c
            s[2 * H + p] = acc
            s[2 * H - p] = np.conj(acc)
            v[p, e] = N * acc.real
            v[2 * H + 1 + p, e] = -N * acc.imag
        for p in range(H + 1):
            acc = 0.0j                                   # (m chi u)^_p
            for k in range(-H, H + 1):
                acc += s[2 * H + p - k] * Uh[H + k]
            t = 0.0j                                     # (m (chi+ - chi-))^_p
            for l in range(-L, L + 1):
                q = p - l
                c = sgn[j, q] if q >= 0 else np.conj(sgn[j, -q])
                t += m_hat[e, l + L] * c
            acc -= gap * t
            if p == 0:
                fh[0, e] = acc.real
            else:
                fh[2 * p - 1, e] = 2.0 * acc.real
                fh[2 * p, e] = -2.0 * acc.imag
