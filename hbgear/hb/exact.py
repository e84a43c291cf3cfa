"""Exact force harmonics of piecewise-linear elements: the AFT without sampling.

For an element of kind ``deadzone``, ``unilateral`` or ``linear`` (the kinds whose
characteristic is linear on each region, :attr:`~hbgear.model.elements.ElementKind.piecewise_linear`)
the force :math:`f(\\theta) = m(\\theta)\\, g(u(\\theta))` is, with the indicators
:math:`\\chi_\\pm` of the contact arcs,

.. math::

    f(\\theta) = m(\\theta)\\,\\chi(\\theta)\\,u(\\theta)
                 - b\\, m(\\theta)\\,\\big(\\chi_+(\\theta) - \\chi_-(\\theta)\\big),
    \\qquad \\chi = \\chi_+ + \\chi_- ,

where :math:`\\chi_+ = 1` on :math:`u > b`, :math:`\\chi_- = 1` on :math:`u < -b`
(dead zone; the one-sided contact has :math:`\\chi_- = 0`, the linear kind
:math:`\\chi = \\chi_+ = 1` and :math:`b = 0`).  The arcs' ends are the roots of the
trigonometric polynomials :math:`u(\\theta) \\mp b` (bracketed on a grid, then Newton
on the series; a sub-grid excursion is caught at the extremum it contains).  Their
two-sided Fourier coefficients are exact,

.. math::

    \\hat\\chi_q = \\frac{1}{2\\pi}\\sum_{\\text{arcs}} \\int_{\\alpha}^{\\beta}
        e^{-iq\\theta}\\, d\\theta
      = \\frac{1}{2\\pi}\\sum_{\\text{arcs}} \\frac{e^{-iq\\alpha} - e^{-iq\\beta}}{iq},
    \\qquad \\hat s_p = \\sum_l \\hat m_l\\, \\hat\\chi_{p-l},

and so are the Galerkin matrix of the multiplication by :math:`s = m\\chi` and the force
harmonics (:math:`\\mathcal{G}(s)` the real-basis Galerkin matrix, ``c(.)`` the real
coefficients of :mod:`hbgear.hb.fourier`):

.. math::

    F = \\mathcal{G}(m\\chi)\\, U - b\\, c\\big(m(\\chi_+ - \\chi_-)\\big),
    \\qquad \\frac{\\partial F}{\\partial U} = \\mathcal{G}(m\\chi) .

The Jacobian has no crossing-time terms: by Leibniz's rule the derivative of
:math:`\\int_\\alpha^\\beta m (u \\mp b)\\,\\phi_j\\, d\\theta` with respect to an arc end
is :math:`\\pm m (u \\mp b)\\,\\phi_j` evaluated at that end, where :math:`u = \\pm b`: the
force is continuous at a crossing, so the boundary terms vanish (for the one-sided
contact as well).  The residual is then smooth in ``U`` away from grazing (a tangency of
``u`` with :math:`\\pm b`, where an arc is born or dies and the Jacobian is only
continuous), and its accuracy does not depend on the number of AFT samples ``N``.
The force lives in the phase :math:`\\theta`, so it does not depend on :math:`\\Omega`.

The Galerkin matrix is returned as the sums its assembly reads,
:math:`N [\\operatorname{Re} \\hat s_m; -\\operatorname{Im}\\hat s_m]_{m=0..2H}` (what
``dft @ s`` gives from ``N`` samples, :meth:`hbgear.hb.fourier.Fourier.galerkin_sums`),
so that the residuals and the compiled condensation take either form unchanged.
"""
from __future__ import annotations

import cmath
import math

import numpy as np

from .._backend import get_backend, use_compiled

BRACKET_SAMPLES_PER_HARMONIC = 16   # grid of the root brackets: 16 points per period of the
                                    # highest harmonic keep the secant start within ~1e-3 rad
MIN_BRACKET_SAMPLES = 256           # at least 256 cells per period for few harmonics
NEWTON_MAX_ITER = 64                # safeguarded Newton steps on a crossing or an extremum:
                                    # 3-4 from the secant start; near a tangency (a double
                                    # root) bisection takes over, log2(cell / tol) ~ 41 steps
NEWTON_TOL = 1e-14                  # step (rad) below which a root is converged: the next
                                    # step would be below round-off
EXACT_KINDS = ("deadzone", "unilateral", "linear")   # the piecewise-linear kinds


class _Grid:
    """The bracketing grid of one basis: phases, basis and derivative at the grid."""

    def __init__(self, fourier):
        H = fourier.H
        M = max(MIN_BRACKET_SAMPLES, BRACKET_SAMPLES_PER_HARMONIC * H)
        self.M = M
        self.theta = 2.0 * np.pi * np.arange(M + 1) / M       # closed: theta_M = 2 pi
        B, dB = fourier.basis(self.theta)
        self.Bt = np.ascontiguousarray(B.T)
        self.dBt = np.ascontiguousarray(dB.T)
        self.k = np.arange(1, H + 1, dtype=float)
        self.kpow = _powers(self.k)
        self.h = 2.0 * np.pi / M


def _grid(fourier):
    g = fourier.__dict__.get("_exact_grid")
    if g is None:
        g = fourier.__dict__["_exact_grid"] = _Grid(fourier)
    return g


def _powers(k):
    """The factors ``[1, i k, -k^2]`` (H, 3) that take a series' complex coefficients to
    those of :math:`u, u', u''`."""
    out = np.empty((k.size, 3), dtype=complex)
    out[:, 0], out[:, 1], out[:, 2] = 1.0, 1j * k, -(k * k)
    return out


def _coefficients(U, kpow):
    """``(U_0, C)`` of the series ``U`` (2H+1,): its mean and the complex coefficients
    :math:`c_k = a_k - i b_k` of :math:`u, u', u''` as the columns of ``C`` (H, 3), so that
    :math:`(u, u', u'') = U_0 e_0 + \\operatorname{Re}\\, e^{ik\\theta} C`; ``kpow`` the
    :func:`_powers` of the orders."""
    return float(U[0]), (U[1::2] - 1j * U[2::2])[:, None] * kpow


def _series(coef, th, k):
    """``u``, ``u'`` and ``u''`` at the phases ``th`` of the series with the
    :func:`_coefficients` ``coef``."""
    U0, C = coef
    R = (np.exp(1j * np.multiply.outer(th, k)) @ C).real
    return U0 + R[:, 0], R[:, 1], R[:, 2]


def _newton(coef, level, th, lo, hi, k, derivative=False):
    """Safeguarded Newton on ``u - level = 0`` (or ``u' = 0``) from ``th`` in the brackets
    ``[lo, hi]`` (the function changes sign across each; ``level`` a number or one per
    root): a step that leaves the bracket (or a zero slope) bisects instead, and every
    iterate shrinks the bracket.  Each root stops on its own once its step falls below
    :data:`NEWTON_TOL` (a step that small is taken even where it leaves the bracket, whose
    ends at the root are rounded values of the function's sign)."""
    th, lo, hi = th.copy(), lo.copy(), hi.copy()
    level = np.broadcast_to(np.asarray(level, dtype=float), th.shape)
    u, du, _ = _series(coef, lo, k)
    s_lo = np.sign(du if derivative else u - level)
    act = np.arange(th.size)
    for _ in range(NEWTON_MAX_ITER):
        t, a, b = th[act], lo[act], hi[act]
        u, du, ddu = _series(coef, t, k)
        f, df = (du, ddu) if derivative else (u - level[act], du)
        left = np.sign(f) == s_lo[act]
        a, b = np.where(left, t, a), np.where(left, b, t)
        ok = df != 0.0
        step = np.where(ok, f / np.where(ok, df, 1.0), np.inf)
        new = t - step
        # a step below the tolerance converges the root wherever the rounded bracket lies
        new = np.where((np.abs(step) < NEWTON_TOL) | ((new > a) & (new < b)), new, 0.5 * (a + b))
        new = np.where(f == 0.0, t, new)
        lo[act], hi[act], th[act] = a, b, new
        act = act[(np.abs(new - t) >= NEWTON_TOL) & (f != 0.0)]
        if not act.size:
            break
    return th


PLAIN_NEWTON_STEPS = 5     # plain Newton steps from the secant start before the safeguarded
                           # iteration takes over: 3-4 reach NEWTON_TOL from ~1e-3 rad


def _polish(coef, level, th, lo, hi, k):
    """The roots of ``u - level`` in the brackets ``[lo, hi]`` from the starts ``th``: plain
    Newton steps on each root (scalar arithmetic: a few roots, where array calls would cost
    more than the sums), and :func:`_newton` (safeguarded) for any root whose steps do not
    fall below :data:`NEWTON_TOL` within :data:`PLAIN_NEWTON_STEPS` or that leaves its
    bracket.  Both converge to the bracketed root (to rounding)."""
    U0, C = coef
    c0, c1 = C[:, 0].tolist(), C[:, 1].tolist()
    levels = np.broadcast_to(np.asarray(level, dtype=float), th.shape)
    out = th.copy()
    bad = []
    for r, (t, lv, a, b) in enumerate(zip(th.tolist(), levels.tolist(), lo.tolist(), hi.tolist())):
        done = False
        for _ in range(PLAIN_NEWTON_STEPS):
            z1 = cmath.exp(1j * t)                  # u, u' by the powers of e^{i theta}
            z, f, df = z1, U0 - lv, 0.0
            for a0, a1 in zip(c0, c1):
                f += (a0 * z).real
                df += (a1 * z).real
                z *= z1
            if df == 0.0:
                break
            step = f / df
            t -= step
            if abs(step) < NEWTON_TOL:
                done = a <= t <= b
                break
        if done:
            out[r] = t
        else:
            bad.append(r)
    if bad:
        out[bad] = _newton(coef, levels[bad], th[bad], lo[bad], hi[bad], k)
    return out


def _roots(U, levels, fourier):
    """The roots in :math:`[0, 2\\pi]` of :math:`u(\\theta) = \\text{level}`, sorted, for
    each of ``levels`` (one Newton iteration for all of them)."""
    levels = np.asarray(levels, dtype=float)
    nl = levels.size
    # |u - U_0| <= A, the sum of the harmonics' amplitudes: a level farther than A from the
    # mean is never reached (the common case away from contact loss: no grid needed)
    reach = math.fsum(np.hypot(U[1::2], U[2::2]).tolist())
    if all(abs(float(U[0]) - lv) > reach * (1.0 + 1e-12) for lv in levels.tolist()):
        return [np.empty(0) for _ in range(nl)]
    g = _grid(fourier)
    coef = _coefficients(U, g.kpow)
    V = (U @ g.Bt)[None, :] - levels[:, None]                  # (levels, M+1)
    P = V[:, :-1] * V[:, 1:]
    jl, i = np.nonzero(P < 0.0)           # level-major, cells ascending: each level's sorted
    th = np.empty(0)
    if i.size:
        lo, hi = g.theta[i], g.theta[i + 1]
        v0, v1 = V[jl, i], V[jl, i + 1]
        th = _polish(coef, levels[jl], lo + (hi - lo) * v0 / (v0 - v1), lo, hi, g.k)
    ends = np.searchsorted(jl, np.arange(nl + 1))
    found = [[th[ends[j]:ends[j + 1]]] for j in range(nl)]
    extra = False
    if not V.all():                                            # a grid point on a level
        for j, m in zip(*np.nonzero(V == 0.0)):
            found[j].append(g.theta[m:m + 1])
        extra = True
    # sub-cell excursions: u' changes sign in a cell with no sign change of u - level
    dv = U @ g.dBt
    turn = np.flatnonzero(dv[:-1] * dv[1:] < 0.0)
    if turn.size:
        bound = 0.5 * g.h * g.h * np.sum(g.k * g.k * np.hypot(U[1::2], U[2::2]))
        near = (P[:, turn] > 0.0) & (np.minimum(np.abs(V[:, turn]), np.abs(V[:, turn + 1])) <= bound)
        for j, jt in zip(*np.nonzero(near)):                   # (can reach the level)
            c = turn[jt:jt + 1]
            lo, hi = g.theta[c], g.theta[c + 1]
            te = _newton(coef, 0.0, 0.5 * (lo + hi), lo, hi, g.k, derivative=True)
            if (_series(coef, te, g.k)[0][0] - levels[j]) * V[j, c[0]] < 0.0:
                found[j].append(_newton(coef, levels[j], 0.5 * (lo + te), lo, te, g.k))
                found[j].append(_newton(coef, levels[j], 0.5 * (te + hi), te, hi, g.k))
                extra = True
    if not extra:
        return [f[0] for f in found]
    return [np.sort(np.concatenate(f)) for f in found]


def crossings(U, level, fourier):
    """The roots in :math:`[0, 2\\pi]` of :math:`u(\\theta) = \\text{level}`, sorted.

    Sign changes on the grid of :data:`BRACKET_SAMPLES_PER_HARMONIC` points per harmonic
    bracket the simple roots; a pair of roots inside one cell (an excursion shorter than
    the cell) shows as an extremum of ``u`` in the cell, located by Newton on ``u'``,
    beyond ``level``.

    Parameters
    ----------
    U : ndarray, shape (2H+1,)
    level : float
    fourier : Fourier

    Returns
    -------
    ndarray
    """
    return _roots(U, [level], fourier)[0]


def _level_arcs(U, levels, above, fourier, roots=None):
    """``(alpha, beta, which)``: the arcs of one period where ``u > level`` (``above``) or
    ``u < level``, for each of ``levels``, ``which`` the index of an arc's level; the
    arcs are classified at their midpoints (one series evaluation for all).  ``roots``:
    the levels' :func:`_roots`, when known."""
    two_pi = 2.0 * np.pi
    alpha, beta, which = [], [], []
    for j, r in enumerate(_roots(U, levels, fourier) if roots is None else roots):
        edges = np.concatenate([[0.0], r, [two_pi]])    # sorted; a repeated edge is an empty arc
        alpha.append(edges[:-1])
        beta.append(edges[1:])
        which.append(np.full(edges.size - 1, j))
    alpha, beta, which = np.concatenate(alpha), np.concatenate(beta), np.concatenate(which)
    g = _grid(fourier)
    d = _series(_coefficients(U, g.kpow), 0.5 * (alpha + beta), g.k)[0] - np.asarray(levels)[which]
    on = np.where(np.asarray(above)[which], d > 0.0, d < 0.0)
    return alpha[on], beta[on], which[on]


def arcs(U, level, above, fourier):
    """The arcs of one period where ``u > level`` (``above``) or ``u < level``.

    Returns
    -------
    alpha, beta : ndarray, shape (K,)
        The arcs' ends, ``0 <= alpha < beta <= 2 pi``.
    """
    return _level_arcs(U, [level], [above], fourier)[:2]


def arc_coefficients(alpha, beta, Q, weights=None):
    """:math:`\\hat\\chi_q`, ``q = -Q..Q`` (index ``q + Q``), of the indicator of the arcs;
    with ``weights`` (R, K), the R weighted sums of the arcs' indicators (R, 2Q+1)."""
    w = np.ones((1, alpha.size)) if weights is None else np.atleast_2d(weights)
    q = np.arange(1, Q + 1)
    ends = np.exp(-1j * np.multiply.outer(np.concatenate([alpha, beta]), q))
    pos = w @ (ends[:alpha.size] - ends[alpha.size:])
    pos /= 2j * np.pi * q
    out = np.empty((w.shape[0], 2 * Q + 1), dtype=complex)
    out[:, Q + 1:] = pos
    out[:, :Q] = np.conj(pos[:, ::-1])
    out[:, Q] = w @ (beta - alpha) / (2.0 * np.pi)
    return out[0] if weights is None else out


def modulation_coefficients(modulation, nu):
    """``(L, m_hat)``: the two-sided coefficients :math:`\\hat m_l`, ``l = -L..L`` (index
    ``l + L``), of :math:`m(\\theta) = \\bar m + \\sum a \\cos(o \\nu \\theta + \\varphi)`."""
    orders = [o * nu for o, _, _ in modulation.harmonics]
    L = max(orders, default=0)
    m_hat = np.zeros(2 * L + 1, dtype=complex)
    m_hat[L] = modulation.mean
    for (_, amp, ph), l in zip(modulation.harmonics, orders):
        m_hat[L + l] += 0.5 * amp * np.exp(1j * ph)
        m_hat[L - l] += 0.5 * amp * np.exp(-1j * ph)
    return L, m_hat


def supported(system):
    """Whether every element of ``system`` is piecewise linear (the exact force applies)."""
    return all(e.kind in EXACT_KINDS for e in system.elements)


class ExactForce:
    """The exact force harmonics and Galerkin sums of a system's piecewise-linear elements.

    Elements reading the same input through the same contact (the gear's mean and
    modulated mesh stiffness) share their arcs.

    Parameters
    ----------
    system : System
        Every element of kind :data:`EXACT_KINDS`.
    fourier : Fourier

    Raises
    ------
    ValueError
        For an element of another kind (``cubic``: use the sampled AFT).
    """

    def __init__(self, system, fourier):
        bad = sorted({e.kind for e in system.elements if e.kind not in EXACT_KINDS})
        if bad:
            raise ValueError(f"aft='exact' needs piecewise-linear elements {EXACT_KINDS}, "
                             f"got {bad}: use aft='sampled'")
        self.fourier = fourier
        H = fourier.H
        self.elements = system.elements
        mods = [modulation_coefficients(e.modulation, fourier.nu) for e in system.elements]
        self.L = max((L for L, _ in mods), default=0)
        L = self.L
        self.Q = 2 * H + L                               # orders of chi the products need
        self.m_hat = np.zeros((len(mods), 2 * L + 1), dtype=complex)
        for i, (Li, mh) in enumerate(mods):
            self.m_hat[i, L - Li:L + Li + 1] = mh
        # s_p = sum_l m_l chi_{p-l}, p = 0..2H: chi index p - l + Q
        p = np.arange(2 * H + 1)[:, None]
        l = np.arange(-L, L + 1)[None, :]
        self._conv = p - l + self.Q                        # (2H+1, 2L+1)
        self._groups = {}
        for i, e in enumerate(system.elements):
            self._groups.setdefault((e.kind, e.gap, e.direction.tobytes()), []).append(i)
        self._groups = list(self._groups.values())
        # m_p, p = 0..2H (columns: elements), and the Galerkin rows of the multiplication
        # by m: (m u)^_p = sum_k m_{p-k} u_k, p = 0..H, k = -H..H (index k + H)
        self._mpad = np.zeros((2 * H + 1, len(mods)), dtype=complex)
        self._mu = np.zeros((len(mods), H + 1, 2 * H + 1), dtype=complex)
        for i in range(len(mods)):
            for l in range(-L, L + 1):
                if 0 <= l <= 2 * H:
                    self._mpad[l, i] = self.m_hat[i, L + l]
                for p in range(H + 1):
                    if -H <= p - l <= H:
                        self._mu[i, p, p - l + H] = self.m_hat[i, L + l]
        # per group: its members, their modulations' coefficients as columns, and the gap
        # (0 for the linear kind) of the force's constant part
        self._group_modulations = [
            (members, np.ascontiguousarray(self.m_hat[members].T),
             float(system.elements[members[0]].gap)
             if system.elements[members[0]].kind != "linear" else 0.0)
            for members in self._groups]
        self._packed = None

    def _chi(self, U, e):
        """``(chi, chi_+ - chi_-)`` two-sided, orders ``-Q..Q``, of the input ``U``; two
        numbers where the contact state does not change over the period (the constant
        indicators)."""
        Q = self.Q
        if e.kind == "linear":
            return 1.0, 0.0
        levels = [e.gap] if e.kind == "unilateral" else [e.gap, -e.gap]
        roots = _roots(U, levels, self.fourier)
        if not any(r.size for r in roots):     # no crossing: one state the whole period,
            u0 = U[0] + U[1::2].sum()          # read at u(0); the constants themselves
            up, down = float(u0 > e.gap), float(len(levels) == 2 and u0 < -e.gap)
            return up + down, up - down
        alpha, beta, which = _level_arcs(U, levels, [True, False][:len(levels)], self.fourier,
                                         roots)
        weights = np.ones((2, which.size))
        weights[1, which == 1] = -1.0                          # chi_- counts against sgn
        chi, sgn = arc_coefficients(alpha, beta, Q, weights)
        return chi, sgn

    def packed(self):
        """The compiled kernel's arguments after the groups' inputs (made once), with
        ``self._first``, the groups' first elements, and ``self._one``, the one group's
        element when there is one group (None otherwise)."""
        if self._packed is None:
            fo = self.fourier
            g = _grid(fo)
            first = [m[0] for m in self._groups]
            group_of = np.empty(len(self.elements), dtype=np.int64)
            for j, members in enumerate(self._groups):
                group_of[members] = j
            self._first = np.array(first, dtype=np.int64)
            # the groups' inputs: a copy of one column (the gear's one mesh) is cheaper than
            # the fancy index, and the same numbers
            self._one = first[0] if len(first) == 1 else None
            self._packed = (g.theta, g.Bt, g.dBt, float(g.h),
                            np.array([self.elements[i].code for i in first], dtype=np.int64),
                            np.array([float(self.elements[i].gap) for i in first]), group_of,
                            np.ascontiguousarray(self.m_hat), int(self.L), float(fo.N),
                            NEWTON_MAX_ITER, NEWTON_TOL)
        return self._packed

    def harmonics(self, U):
        """Force harmonics and the Galerkin sums of the slopes: :meth:`harmonics_numpy`, by
        the compiled kernel (:mod:`hbgear.hb._exact_kernel`) where it pays
        (:func:`hbgear._backend.use_compiled`)."""
        fn = _kernel() if use_compiled() else None
        if fn is None:
            return self.harmonics_numpy(U)
        fo = self.fourier
        self.packed()
        E = len(self.elements)
        fh = np.empty((fo.size, E))
        v = np.empty((2 * fo.size, E))
        j = self._one
        Ug = U[:, j:j + 1].copy() if j is not None else np.ascontiguousarray(U[:, self._first])
        fn(Ug, *self._packed, fh, v)
        return fh, v

    def harmonics_numpy(self, U):
        """Force harmonics and the Galerkin sums of the slopes (the numpy reference).

        Parameters
        ----------
        U : ndarray, shape (2H+1, E)
            The coefficients of every element's input ``w_e . q``.

        Returns
        -------
        fh : ndarray, shape (2H+1, E)
            Real coefficients of :math:`m_e g_e(u_e)`.
        v : ndarray, shape (2 (2H+1), E)
            :math:`N [\\operatorname{Re}\\hat s_m; -\\operatorname{Im}\\hat s_m]`, the
            sums of :meth:`~hbgear.hb.fourier.Fourier.galerkin_sums` for
            :math:`s = m_e \\chi_e`.
        """
        fo = self.fourier
        H, N = fo.H, fo.N
        E = len(self.elements)
        s = np.empty((2 * H + 1, E), dtype=complex)          # (m chi)^_p, p = 0..2H
        t = np.empty((H + 1, E), dtype=complex)              # (m (chi+ - chi-))^_p, p = 0..H
        Uh = np.empty((2 * H + 1, E), dtype=complex)         # u_{-H..H}
        Uh[H] = U[0]
        Uh[H + 1:] = 0.5 * (U[1::2] - 1j * U[2::2])
        Uh[:H] = np.conj(Uh[:H:-1])
        prod = np.empty((H + 1, E), dtype=complex)           # (m g(u))^_p, p = 0..H
        for members, m_t, gap in self._group_modulations:
            e = self.elements[members[0]]
            chi, sgn = self._chi(U[:, members[0]], e)
            if np.isscalar(chi):        # one contact state all period: chi, sgn constants
                sg = chi * self._mpad[:, members]
                tg = sgn * self._mpad[:H + 1, members]
                s[:, members], t[:, members] = sg, tg
                for c, i in enumerate(members):      # (m chi u)^ = chi (m u)^
                    prod[:, i] = chi * (self._mu[i] @ Uh[:, i]) - gap * tg[:, c]
                continue
            sg = chi[self._conv] @ m_t                           # (2H+1, |members|)
            tg = sgn[self._conv[:H + 1]] @ m_t
            s[:, members], t[:, members] = sg, tg
            # (m chi u)^_p = sum_k s_{p-k} u_k, p = 0..H, k = -H..H: a convolution of the
            # two-sided s_{-2H..2H} and u_{-H..H}, read at p + 3H
            s2 = np.concatenate([np.conj(sg[:0:-1]), sg])
            for c, i in enumerate(members):
                prod[:, i] = np.convolve(s2[:, c], Uh[:, i])[3 * H:4 * H + 1] - gap * tg[:, c]
        v = N * np.concatenate([s.real, -s.imag])
        fh = np.empty((2 * H + 1, E))
        fh[0] = prod[0].real
        fh[1::2], fh[2::2] = 2.0 * prod[1:].real, -2.0 * prod[1:].imag
        return fh, v


_KERNEL = []


def _kernel():
    """The numba-compiled :func:`hbgear.hb._exact_kernel.harmonics` (compiled, or loaded from
    numba's cache, once), or None without numba (or with the ``scipy`` backend)."""
    if get_backend() != "numba":
        return None
    if not _KERNEL:
        from .._backend import jit_functions
        from . import _exact_kernel
        jit_functions(_exact_kernel, ("_value", "_newton", "_arcs_into", "harmonics"))
        _KERNEL.append(_exact_kernel.harmonics)
    return _KERNEL[0]
