"""One continuation step of a periodic orbit, compiled: the quasi-Newton corrector on
:math:`G(X) = X - \\Phi_{PT}(X)` and the tangent run at the converged orbit.

This is :func:`hbgear.shooting.corrector.correct` without the Python in between:
the state-only integrations of the corrector, the good-Broyden updates of the inverse
Jacobian, the integration of the tangent columns (the monodromy along the observed
directions, and the parameter sensitivity), the assembly of the monodromy
:math:`M = Y_o Q_o^T + N` (``N`` the exact part on the unobservable subspace,
:class:`hbgear.hb.reduction.ObservableSplit`), :math:`d\\Phi/dp` and the new inverse
Jacobian :math:`(I - M)^{-1}` all run in one call.  The reference is the Python
corrector :func:`hbgear.shooting.corrector.quasi_newton`; both take the same steps.

Written for numba (jitted by :func:`hbgear.shooting.corrector.compiled_kernel`, after the
kernel :mod:`hbgear.timedomain._dop853` whose ``integrate`` it calls, and
:mod:`hbgear.timedomain._kernel_events`).
"""
import math

import numpy as np

from ..timedomain import _dop853 as _k
from ..timedomain import _kernel_events as _ev

# return codes of correct() below 1 (1 and more: the corrector's iterations)
STALLED = 0          # the corrector stalled or an integration of it failed: fall back
TANGENT_FAILED = -1  # the tangent run failed (its integration status is in status[0])


def _max_abs(v, m):
    r = 0.0
    for i in range(m):
        a = abs(v[i])
        if a > r or a != a:      # NaN propagates
            r = a
    return r


def _state_map(P, I, sw_w, sw_gap, x, y, span, rtol, atol, hbox, j, hmax, max_steps, counters,
               t_out, y_out, ext):
    """``y <- Phi(x)`` on the state-only flow ``(P, I)``, from the step ``hbox[j]`` (updated)
    with the largest step ``hmax[j]``; returns the integrator's status."""
    m = x.shape[0]
    for i in range(m):
        y[i] = x[i]
    o = I[_k.I_REG]
    _ev.initial_regions(y, sw_w, sw_gap, I[o:o + I[_k.I_NS]])
    status, h = _k.integrate(P, I, y, 0.0, span, 0, rtol, atol, hbox[j], hmax[j], t_out, y_out,
                             -1, ext, sw_w, sw_gap, max_steps, counters)
    hbox[j] = h
    return status


def invert(A, out, work):
    """``out <- A^{-1}`` by Gauss-Jordan elimination with partial pivoting; False when
    ``A`` is singular (a zero pivot or a non-finite entry).  ``work``: shape of ``A``."""
    m = A.shape[0]
    for i in range(m):
        for j in range(m):
            work[i, j] = A[i, j]
            out[i, j] = 1.0 if i == j else 0.0
    for c in range(m):
        p = c
        big = abs(work[c, c])
        for r in range(c + 1, m):
            if abs(work[r, c]) > big:
                big = abs(work[r, c])
                p = r
        if not (big > 0.0) or not math.isfinite(big):
            return False
        if p != c:
            for j in range(m):
                t = work[c, j]
                work[c, j] = work[p, j]
                work[p, j] = t
                t = out[c, j]
                out[c, j] = out[p, j]
                out[p, j] = t
        piv = 1.0 / work[c, c]
        for j in range(m):
            work[c, j] *= piv
            out[c, j] *= piv
        for r in range(m):
            if r != c:
                f = work[r, c]
                if f != 0.0:
                    for j in range(m):
                        work[r, j] -= f * work[c, j]
                        out[r, j] -= f * out[c, j]
    for i in range(m):
        for j in range(m):
            if not math.isfinite(out[i, j]):
                return False
    return True


def hermite_predict(ps, X, T, p, out):
    """``out <-`` the Hermite polynomial through the states ``X[i]`` and tangents
    ``T[i] = dX/dp`` at the parameters ``ps[i]`` (m points: degree 2m - 1), at ``p``
    (:func:`hbgear.shooting.stepping.hermite_extrapolation`, compiled).  Returns False when
    the confluent Vandermonde system is singular (repeated parameters)."""
    m = ps.shape[0]
    h = ps[m - 1] - ps[m - 2]
    q = 2 * m
    A = np.zeros((q, q))      # A[k, i] = z_i^k, A[k, m + i] = k z_i^(k - 1): A w = e
    e = np.empty(q)
    ez = (p - ps[m - 1]) / h
    for i in range(m):
        z = (ps[i] - ps[m - 1]) / h
        zk = 1.0
        for k in range(q):
            A[k, i] = zk
            if k + 1 < q:
                A[k + 1, m + i] = (k + 1) * zk
            zk *= z
    zk = 1.0
    for k in range(q):
        e[k] = zk
        zk *= ez
    Ai = np.empty((q, q))
    if not invert(A, Ai, np.empty((q, q))):
        return False
    n = X.shape[1]
    for j in range(n):
        out[j] = 0.0
    for c in range(q):
        w = 0.0
        for k in range(q):
            w += Ai[c, k] * e[k]
        if c < m:
            for j in range(n):
                out[j] += w * X[c, j]
        else:
            w *= h
            for j in range(n):
                out[j] += w * T[c - m, j]
    return True


def quasi_newton(P, I, Pt, It, sw_w, sw_gap, x, H, span, rtol, atol, jrtol, jatol, hbox, hmax,
                 max_steps, counters, tcounters, tol, max_iter, stall, certify, ntan, sens, basis,
                 N, obs, ext, x1, M, dphi, omega_term, status):
    """The corrector of :func:`hbgear.shooting.corrector.correct`, in place:
    ``x`` becomes the corrected orbit and ``H`` its updated inverse Jacobian.

    Quasi-Newton ``x <- x - H G(x)`` with good-Broyden updates of ``H``, state-only
    integrations.  Once a correction ``d`` is below ``certify (1 + |x|)`` the tangent
    run is made at the corrected point (:func:`tangent_run`, into ``x1, M, dphi, ext``):
    its monodromy gives the residual there to second order in ``d``,
    ``G(x - d) = G - (I - M) d + O(|d|^2)``, and when that is below ``tol (1 + |x|)``
    the point is accepted without another integration (``status[2] = 1``).  Otherwise
    ``H`` restarts from ``(I - M)^{-1}`` and the iterations go on.
    Returns the state-only integrations (>= 1), ``STALLED`` (the integrator's status,
    if one failed, in ``status[0]``) or ``TANGENT_FAILED``."""
    m = x.shape[0]
    y = np.empty(m)
    G = np.empty(m)
    G_old = np.empty(m)
    d = np.empty(m)
    Hy = np.empty(m)
    dH = np.empty(m)
    J = np.empty((m, m))
    work = np.empty((m, m))
    Hn = np.empty((m, m))
    t_out = np.zeros(0)
    y_out = np.zeros((0, m))
    sext = np.empty(2)
    g_old = np.inf
    have_old = False
    tried = False
    for it in range(1, max_iter + 1):
        if not math.isfinite(_max_abs(x, m)):
            return STALLED
        st = _state_map(P, I, sw_w, sw_gap, x, y, span, rtol, atol, hbox, 0, hmax, max_steps,
                        counters, t_out, y_out, sext)
        if st != _k.STATUS_OK:
            status[0] = st
            return STALLED
        for i in range(m):
            G[i] = x[i] - y[i]
        g = _max_abs(G, m)
        if not math.isfinite(g) or g > stall * g_old:
            return STALLED
        if g <= tol * (1.0 + _max_abs(x, m)):
            return it
        if have_old:   # good Broyden: H y = s with s = -d, y = G - G_old
            dd = 0.0
            hh = 0.0
            den = 0.0
            for i in range(m):
                acc = 0.0
                for j in range(m):
                    acc += H[i, j] * (G[j] - G_old[j])
                Hy[i] = acc
                den -= d[i] * acc
                dd += d[i] * d[i]
                hh += acc * acc
            if abs(den) > 1e-14 * math.sqrt(dd) * math.sqrt(hh):
                for j in range(m):      # dH = -d @ H
                    acc = 0.0
                    for i in range(m):
                        acc -= d[i] * H[i, j]
                    dH[j] = acc
                for i in range(m):
                    a = (-d[i] - Hy[i]) / den
                    for j in range(m):
                        H[i, j] += a * dH[j]
        for i in range(m):
            acc = 0.0
            for j in range(m):
                acc += H[i, j] * G[j]
            d[i] = acc
        for i in range(m):
            x[i] -= d[i]
        scale = 1.0 + _max_abs(x, m)
        dn = _max_abs(d, m)
        if dn <= tol * scale:
            return it
        if not tried and dn <= certify * scale:
            tried = True
            st = tangent_run(Pt, It, sw_w, sw_gap, x, span, ntan, sens, basis, N, jrtol, jatol,
                             hbox, hmax, max_steps, tcounters, obs, ext, x1, M, dphi, omega_term)
            if st != _k.STATUS_OK:
                status[0] = st
                return TANGENT_FAILED
            r = 0.0      # the residual at x by the linear model: G - (I - M) d
            for i in range(m):
                acc = G[i] - d[i]
                for j in range(m):
                    acc += M[i, j] * d[j]
                r = max(r, abs(acc))
            if r <= tol * scale:
                status[2] = 1
                return it
            for i in range(m):
                for j in range(m):
                    J[i, j] = (1.0 if i == j else 0.0) - M[i, j]
            if invert(J, Hn, work):     # Newton's own inverse from here on
                for i in range(m):
                    for j in range(m):
                        H[i, j] = Hn[i, j]
            ext[0] = np.inf
            ext[1] = -np.inf
        g_old = g
        for i in range(m):
            G_old[i] = G[i]
        have_old = True
    return STALLED


def tangent_run(Pt, It, sw_w, sw_gap, x, span, ntan, sens, basis, N, jrtol, jatol, hbox, hmax,
                max_steps, counters, obs, ext, x1, M, dphi, omega_term):
    """The tangent run at ``x``: ``x1 = Phi(x)`` (to the tangent tolerance), the
    monodromy ``M = Y Q_o^T + N`` from the ``ntan`` columns started along ``basis``
    (2n, ntan), and, with ``sens`` (the flow's sensitivity column follows them),
    ``dphi = s(PT) - omega_term F(PT, x1)``.  The extremes of ``q[obs]`` go to ``ext``.
    Returns the integrator's status."""
    m = x.shape[0]
    ncol = ntan + 1 if sens else ntan
    y = np.zeros(m * (1 + ncol))
    for i in range(m):
        y[i] = x[i]
    for c in range(ntan):
        for i in range(m):
            y[m * (c + 1) + i] = basis[i, c]
    o = It[_k.I_REG]
    reg = It[o:o + It[_k.I_NS]]
    _ev.initial_regions(y, sw_w, sw_gap, reg)
    t_out = np.zeros(0)
    y_out = np.zeros((0, y.shape[0]))
    if sens:
        status, h = _k.integrate(Pt, It, y, 0.0, span, ncol, jrtol, jatol, hbox[1], hmax[1], t_out,
                                 y_out, obs, ext, sw_w, sw_gap, max_steps, counters, True)
    else:
        status, h = _k.integrate(Pt, It, y, 0.0, span, ncol, jrtol, jatol, hbox[1], hmax[1], t_out,
                                 y_out, obs, ext, sw_w, sw_gap, max_steps, counters)
    hbox[1] = h
    if status != _k.STATUS_OK:
        return status
    for i in range(m):
        x1[i] = y[i]
        for j in range(m):
            acc = N[i, j]
            for c in range(ntan):
                acc += y[m * (c + 1) + i] * basis[j, c]
            M[i, j] = acc
    if sens:
        base = m * (ntan + 1)
        for i in range(m):
            dphi[i] = y[base + i]
        if omega_term != 0.0:     # the end time P T moves with Omega
            saved = reg.copy()
            _ev.initial_regions(x1, sw_w, sw_gap, reg)
            f = np.empty(m)
            _k.full_rhs(span, x1, f, Pt, It, 0)
            reg[:] = saved
            for i in range(m):
                dphi[i] -= omega_term * f[i]
    return status


def correct(P, I, Pt, It, sw_w, sw_gap, x, H, span, rtol, atol, jrtol, jatol, hbox, hmax,
            max_steps, counters, tcounters, tol, max_iter, stall, certify, ntan, sens, basis, N,
            obs, ext, x1, M, dphi, omega_term, Hnew, status):
    """:func:`quasi_newton` from ``x`` (in place) with the inverse Jacobian ``H`` (updated
    in place), the tangent run at the corrected orbit (unless the corrector made it
    already) and ``Hnew = (I - M)^{-1}`` (``status[1] = 1`` where ``I - M`` is singular).
    Returns the corrector's state-only integrations (>= 1), ``STALLED`` or
    ``TANGENT_FAILED``."""
    nit = quasi_newton(P, I, Pt, It, sw_w, sw_gap, x, H, span, rtol, atol, jrtol, jatol, hbox,
                       hmax, max_steps, counters, tcounters, tol, max_iter, stall, certify, ntan,
                       sens, basis, N, obs, ext, x1, M, dphi, omega_term, status)
    if nit <= STALLED:
        return nit
    if status[2] == 0:
        st = tangent_run(Pt, It, sw_w, sw_gap, x, span, ntan, sens, basis, N, jrtol, jatol, hbox,
                         hmax, max_steps, tcounters, obs, ext, x1, M, dphi, omega_term)
        if st != _k.STATUS_OK:
            status[0] = st
            return TANGENT_FAILED
    m = x.shape[0]
    J = np.empty((m, m))
    for i in range(m):
        for j in range(m):
            J[i, j] = (1.0 if i == j else 0.0) - M[i, j]
    if not invert(J, Hnew, np.empty((m, m))):
        status[1] = 1
    return nit
