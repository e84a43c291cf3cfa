"""The defining systems of period doubling and Neimark-Sacker points of harmonic-balance
solutions (docs: Bifurcation loci): the odd block of the balance of twice the period
(:class:`HBPDLocus`) and Hill's quadratic eigenproblem (:class:`HBNSLocus`).  Both
continue with :func:`hbgear.continuation.continuation` like the systems of
:mod:`hbgear.loci.systems`, whose conventions they share.
"""
from __future__ import annotations

import numpy as np

from .systems import Locus, _bordered, null_vectors


class HBPDLocus(Locus):
    """Period doubling of a harmonic-balance solution: the solution of period
    :math:`\\nu T`, embedded in the balance of period :math:`2\\nu T` (``2H``
    harmonics of half the frequency), has a Jacobian that does not couple the odd
    (half-frequency) harmonics to the even ones; its odd block
    :math:`A = [R^{(2)}_X]_{oo}` is singular exactly where a Floquet multiplier is -1
    (the variational equation then has a :math:`2\\nu T`-periodic solution of odd
    harmonics).  The same minimally augmented system as :class:`BorderedLocus` on it,
    with :math:`w^T A_X v = w^T [D_{\\hat v} R^{(2)}_X]_{o\\cdot} E` (``E`` the
    embedding, :math:`\\hat v` the null vector in the odd positions)."""

    def __init__(self, eq, options, y0, p0):
        super().__init__(eq, False, options)
        X, w, _ = self.split(np.asarray(y0, float))
        out = self._block(X, w, p0)
        if out is None:
            raise ValueError("the start of the locus cannot be evaluated")
        v, u = null_vectors(out[0])
        self.b, self.c = u, v

    def _block(self, X, w, p, direction=None):
        pb, embed, odd = self.eq.doubled(p)
        X2 = np.zeros(pb.size)
        X2[embed] = X
        if direction is not None:
            X2[odd] += direction
        try:
            _, J, dR = pb.residual(X2, w)
        except (ValueError, FloatingPointError):
            return None
        self.eq.nfev += 1
        return J[np.ix_(odd, odd)], J[odd], dR[odd], embed

    def values(self, y, p):
        X, w, _ = self.split(y)
        ev = self.eq.evaluate(X, w, p, 1)
        blk = self._block(X, w, p)
        if ev is None or blk is None:
            return None
        bs = _bordered(blk[0], self.b, self.c)
        return None if bs is None else np.append(ev.G, bs[2])

    def full(self, y, p):
        X, w, _ = self.split(y)
        ev = self.eq.evaluate(X, w, p, 2)
        blk = self._block(X, w, p)
        if ev is None or blk is None:
            return None
        A, Jo, dRo, embed = blk
        bs = _bordered(A, self.b, self.c)
        if bs is None:
            return None
        v, u, g = bs
        eps = self._eps(X, v)
        blk2 = self._block(X, w, p, eps * v)
        if blk2 is None:
            return None
        dJ = (blk2[1] - Jo) / eps                   # D_v R2_X, odd rows
        gX = -(u @ dJ[:, embed])
        gW = -float(u @ (blk2[2] - dRo)) / eps
        Fy = np.vstack([self._orbit_rows(ev), np.append(gX, gW)[None, :]])
        self.info = dict(y=y.copy(), p=float(p), v=v / np.linalg.norm(v),
                         w=u / np.linalg.norm(u), ev=ev)
        return np.append(ev.G, g), Fy

    def accept(self, y, p):
        """Re-border on the point's null vectors; the point's data."""
        info = self._rebordered(y, p)
        return {} if info is None else {"ev": info["ev"]}


class HBNSLocus(Locus):
    """Neimark-Sacker of a harmonic-balance solution by Hill's method: an exponent
    :math:`\\lambda = i\\omega` of the quadratic eigenproblem
    :math:`(\\lambda^2\\Delta_2 + \\lambda\\Delta_1 + \\Delta_0)\\Phi = 0`
    (:mod:`hbgear.hb.hill`; :math:`\\Delta_0 = R_X`, :math:`\\Delta_1 = I\\otimes C +
    2w\\,D\\otimes M`, :math:`\\Delta_2 = I\\otimes M`, :math:`w = \\Omega/\\nu`), with
    :math:`\\Phi = \\Phi_r + i\\Phi_i` and :math:`\\omega` as unknowns:

    .. math::

        (\\Delta_0 - \\omega^2\\Delta_2)\\Phi_r - \\omega\\Delta_1\\Phi_i = 0,\\quad
        (\\Delta_0 - \\omega^2\\Delta_2)\\Phi_i + \\omega\\Delta_1\\Phi_r = 0,\\quad
        \\bar c^T\\Phi = 1,

    on the uncondensed problem (``X`` all DOFs' harmonics).  The multipliers are
    :math:`e^{\\pm i\\omega\\nu T}`."""

    def __init__(self, eq, options, y0, p0):
        super().__init__(eq, False, options)
        from ..hb.hill import harmonic_centroid

        pb = eq.problem(p0)
        if getattr(pb, "_fric", None) is not None:
            raise ValueError("a Neimark-Sacker locus by HB does not cover tooth friction: "
                             "use method='shooting'")
        fo, sysm = pb.fourier, pb.system
        I = np.eye(fo.size)
        self.nu = fo.nu
        self.D2 = np.kron(I, sysm.M)
        self.C1 = np.kron(I, sysm.C)
        self.DM = np.kron(fo.D, sysm.M)          # Delta_1 = C1 + 2 w DM
        X, w, _ = self.split(np.asarray(y0, float))
        ev = eq.evaluate(X, w, p0, 1)
        if ev is None:
            raise ValueError("the start of the locus cannot be evaluated")
        K = eq.n
        D2inv = np.linalg.inv(self.D2)
        L = np.block([[np.zeros((K, K)), np.eye(K)],
                      [-D2inv @ ev.GX, -D2inv @ self._D1(w)]])
        lam, V = np.linalg.eig(L)
        kappa = harmonic_centroid(V[:K], fo.H, pb.n)
        ok = (np.abs(kappa) < 0.5) & (lam.imag > 1e-8 * np.abs(lam))
        if not np.any(ok):
            raise ValueError("no complex Hill exponent at the start of the Neimark-Sacker locus")
        j = np.flatnonzero(ok)[np.argmin(np.abs(lam[ok].real))]
        phi = V[:K, j] / np.linalg.norm(V[:K, j])
        self.c = phi.copy()
        self.extra = 2 * K + 1
        self.start_extra = np.concatenate([phi.real, phi.imag, [lam[j].imag]])

    def _D1(self, w):
        return self.C1 + 2.0 * (w / self.nu) * self.DM

    def _parts(self, y):
        X, w, z = self.split(y)
        K = self.eq.n
        return X, w, z[:K], z[K:2 * K], float(z[2 * K])

    def _eqs(self, D0, w, pr, pi, om):
        Q = D0 - om * om * self.D2
        D1 = self._D1(w)
        cr, ci = self.c.real, self.c.imag
        return np.concatenate([Q @ pr - om * (D1 @ pi), Q @ pi + om * (D1 @ pr),
                               [cr @ pr + ci @ pi - 1.0, cr @ pi - ci @ pr]])

    def values(self, y, p):
        X, w, pr, pi, om = self._parts(y)
        ev = self.eq.evaluate(X, w, p, 1)
        return None if ev is None else np.concatenate([ev.G, self._eqs(ev.GX, w, pr, pi, om)])

    def full(self, y, p):
        X, w, pr, pi, om = self._parts(y)
        K = self.eq.n
        ev = self.eq.evaluate(X, w, p, 2)
        if ev is None:
            return None
        d = []
        for vec in (pr, pi):        # D_vec R_X and D_vec R_Omega (mixed partials)
            eps = self._eps(X, vec)
            e2 = self.eq.evaluate(X + eps * vec, w, p, 2)
            if e2 is None:
                return None
            d.append(((e2.GX - ev.GX) / eps, (e2.GW - ev.GW) / eps))
        D1, dD1 = self._D1(w), 2.0 / self.nu * self.DM
        Q = ev.GX - om * om * self.D2
        size = K + 1 + 2 * K + 1
        J = np.zeros((size, size))
        J[:K, :K], J[:K, K] = ev.GX, ev.GW
        r, o = K, K + 1
        (dXr, dWr), (dXi, dWi) = d
        J[r:r + K, :K], J[r + K:r + 2 * K, :K] = dXr, dXi
        J[r:r + K, K] = dWr - om * (dD1 @ pi)
        J[r + K:r + 2 * K, K] = dWi + om * (dD1 @ pr)
        J[r:r + K, o:o + K], J[r:r + K, o + K:o + 2 * K] = Q, -om * D1
        J[r + K:r + 2 * K, o:o + K], J[r + K:r + 2 * K, o + K:o + 2 * K] = om * D1, Q
        J[r:r + K, -1] = -2.0 * om * (self.D2 @ pr) - D1 @ pi
        J[r + K:r + 2 * K, -1] = -2.0 * om * (self.D2 @ pi) + D1 @ pr
        cr, ci = self.c.real, self.c.imag
        J[r + 2 * K, o:o + K], J[r + 2 * K, o + K:o + 2 * K] = cr, ci
        J[r + 2 * K + 1, o:o + K], J[r + 2 * K + 1, o + K:o + 2 * K] = -ci, cr
        F = np.concatenate([ev.G, self._eqs(ev.GX, w, pr, pi, om)])
        self.info = dict(y=y.copy(), p=float(p), ev=ev)
        return F, J

    def accept(self, y, p):
        X, w, pr, pi, om = self._parts(y)
        v = pr + 1j * pi
        self.c = v / np.linalg.norm(v)
        angle = float(np.angle(np.exp(1j * om * self.nu * 2.0 * np.pi / w)))
        info = getattr(self, "info", None)
        return {"angle": abs(angle),
                "ev": info["ev"] if info and np.array_equal(info["y"], y) else None}
