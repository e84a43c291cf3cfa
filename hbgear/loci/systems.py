"""The defining systems of codimension-1 points of periodic orbits
(docs: Bifurcation loci).

Each is an extended residual :math:`F(y, p) = 0` over the unknowns
:math:`y = (X, \\Omega, \\ldots)` with the second parameter ``p`` as the
continuation parameter, so that :func:`hbgear.continuation.continuation` follows
its solution curve, turning points in ``p`` included.  With ``G`` the orbit
equations (:mod:`hbgear.loci.equations`) and :math:`A` a matrix that is singular
at the point:

- **fold** (shooting: a multiplier at +1; HB: a turning point of the FRC):
  :math:`A = G_X`; **period doubling** (shooting): :math:`A = 2I - G_X = I + M`.
  The minimally augmented system (Govaerts 2000, *Numerical Methods for
  Bifurcations of Dynamical Equilibria*, section 3.3) appends the scalar
  :math:`g` of the bordered system

  .. math::

      \\begin{bmatrix} A & b \\\\ c^T & 0 \\end{bmatrix}
      \\begin{bmatrix} v \\\\ g \\end{bmatrix} =
      \\begin{bmatrix} 0 \\\\ 1 \\end{bmatrix}, \\qquad
      \\begin{bmatrix} A^T & c \\\\ b^T & 0 \\end{bmatrix}
      \\begin{bmatrix} w \\\\ g \\end{bmatrix} =
      \\begin{bmatrix} 0 \\\\ 1 \\end{bmatrix},

  :math:`g = 0` exactly where :math:`A` is singular, with :math:`g_z = -w^T A_z v`.
  The derivatives :math:`w^T A_z v` need the second derivatives of ``G``: by the
  symmetry of mixed partials they are one directional difference along ``v``,
  :math:`w^T A_X v \\approx \\pm w^T (G_X(X + \\epsilon v) - G_X(X))/\\epsilon` and
  :math:`w^T A_\\Omega v \\approx \\pm w^T (G_\\Omega(X + \\epsilon v) - G_\\Omega(X))
  /\\epsilon`.  The bordering vectors ``b, c`` are the last point's ``w, v``.
- **period doubling** (HB): the same on the odd block of the Jacobian of the balance of
  twice the period (:class:`HBPDLocus`).
- **Neimark-Sacker** (HB): an imaginary exponent of Hill's quadratic eigenproblem
  (:class:`hbgear.loci.hbsystems.HBNSLocus`).
- **Neimark-Sacker** (shooting): a complex pair :math:`e^{\\pm i\\theta}` of ``M``,
  with the eigenvector :math:`v = v_r + i v_i` and the angle :math:`\\theta` as
  unknowns: :math:`(M - e^{i\\theta}) v = 0`, :math:`\\bar c^T v = 1`.
- **grazing**: an extreme of ``lam`` at a dead-zone boundary :math:`\\pm b`, with the
  extreme's phase :math:`\\varphi` as unknown: :math:`\\lambda'(\\varphi) = 0`,
  :math:`\\lambda(\\varphi) = \\pm b`.

The derivatives in ``p`` are forward differences of ``F`` (the model is rebuilt at
``p + h``); all others are analytic (sensitivity equations, the HB Jacobians) apart
from the directional differences of the second derivatives above.

A **trivial orbit** (``X = 0`` for every parameter, a homogeneous linear system such
as the Mathieu equation) is not an isolated solution where a multiplier is +1; its
loci drop ``G`` and ``X`` from the unknowns and keep the conditions on ``A`` alone.
"""
from __future__ import annotations

import numpy as np

NONFINITE = np.nan


def _bordered(A, b, c):
    """``(v, w, g)`` of the bordered systems, or None where they are singular."""
    n = A.shape[0]
    B = np.zeros((n + 1, n + 1))
    B[:n, :n], B[:n, n], B[n, :n] = A, b, c
    e = np.zeros(n + 1)
    e[n] = 1.0
    try:
        z = np.linalg.solve(B, e)
        u = np.linalg.solve(B.T, e)
    except np.linalg.LinAlgError:
        return None
    return z[:n], u[:n], float(z[n])


def null_vectors(A):
    """Right and left singular vectors of the smallest singular value of ``A``."""
    U, _, Vt = np.linalg.svd(A)
    return Vt[-1].copy(), U[:, -1].copy()


class Locus:
    """An extended residual ``F(y, p)`` with ``(F, F_y, F_p)`` for the continuation.

    Parameters
    ----------
    eq : ShootingEquations or HBEquations
    trivial : bool
        The orbit is ``X = 0`` throughout: ``X`` is not an unknown.
    options : LocusOptions
    """

    extra = 0          # unknowns after (X, Omega)

    def __init__(self, eq, trivial, options):
        self.eq, self.trivial, self.opts = eq, bool(trivial), options
        self.nx = 0 if trivial else eq.n
        self.last = None

    def split(self, y):
        X = np.zeros(self.eq.n) if self.trivial else y[:self.nx]
        return X, float(y[self.nx]), y[self.nx + 1:]

    def _eps(self, X, v):
        return self.opts.fd_state * (1.0 + np.max(np.abs(X))) / max(np.max(np.abs(v)), 1e-300)

    def residual(self, y, p):
        out = self.full(y, p)
        size = y.size
        if out is None:
            return np.full(size, NONFINITE), np.full((size, size), NONFINITE), np.full(size, NONFINITE)
        F, Fy = out
        h = self.opts.fd_param * (1.0 + abs(p))
        Fh = self.values(y, p + h)
        if Fh is None:
            h = -h
            Fh = self.values(y, p + h)
        Fp = np.full(size, NONFINITE) if Fh is None else (Fh - F) / h
        self.last = (y.copy(), float(p), F)
        return F, Fy, Fp

    def _rebordered(self, y, p):
        """Re-border on the null vectors of the point ``(y, p)`` (computed again unless the
        last :meth:`full` was there): its ``info``, or None where it cannot be evaluated."""
        info = getattr(self, "info", None)
        if info is None or info["p"] != p or not np.array_equal(info["y"], y):
            if self.full(y, p) is None:
                return None
            info = self.info
        self.b, self.c = info["w"], info["v"]
        return info

    def _orbit_rows(self, ev):
        """``[G_X, G_Omega]`` rows (none for a trivial orbit)."""
        if self.trivial:
            return np.zeros((0, self.nx + 1))
        return np.hstack([ev.GX, ev.GW[:, None]])


class BorderedLocus(Locus):
    """Fold (``sign = +1``, :math:`A = G_X`) or period doubling (``sign = -1``,
    :math:`A = 2I - G_X`) by the minimally augmented system."""

    def __init__(self, eq, trivial, options, sign, y0, p0):
        super().__init__(eq, trivial, options)
        self.sign = sign
        X, w, _ = self.split(np.asarray(y0, float))
        ev = eq.evaluate(X, w, p0, 1)
        if ev is None:
            raise ValueError("the start of the locus cannot be evaluated")
        v, u = null_vectors(self._A(ev))
        self.b, self.c = u, v

    def _A(self, ev):
        return ev.GX if self.sign > 0 else 2.0 * np.eye(self.eq.n) - ev.GX

    def values(self, y, p):
        X, w, _ = self.split(y)
        ev = self.eq.evaluate(X, w, p, 1)
        if ev is None:
            return None
        bs = _bordered(self._A(ev), self.b, self.c)
        if bs is None:
            return None
        return np.append(np.zeros(0) if self.trivial else ev.G, bs[2])

    def full(self, y, p):
        X, w, _ = self.split(y)
        ev = self.eq.evaluate(X, w, p, 2)
        if ev is None:
            return None
        bs = _bordered(self._A(ev), self.b, self.c)
        if bs is None:
            return None
        v, u, g = bs
        eps = self._eps(X, v)
        evv = self.eq.evaluate(X + eps * v, w, p, 2)
        if evv is None:
            eps = -eps
            evv = self.eq.evaluate(X + eps * v, w, p, 2)
            if evv is None:
                return None
        # w^T A_z v = sign * w^T D_v(G_z) (mixed partials), and g_z = -w^T A_z v
        dGX = (evv.GX - ev.GX) / eps
        dGW = (evv.GW - ev.GW) / eps
        gX = -self.sign * (u @ dGX)
        gW = -self.sign * float(u @ dGW)
        rows = self._orbit_rows(ev)
        last = np.append(np.zeros(0) if self.trivial else gX, gW)
        Fy = np.vstack([rows, last[None, :]])
        F = np.append(np.zeros(0) if self.trivial else ev.G, g)
        nv, nu = np.linalg.norm(v), np.linalg.norm(u)
        self.info = dict(y=y.copy(), p=float(p), v=v / nv, w=u / nu, ev=ev,
                         quadratic=float(u @ dGX @ v) / (nu * nv * nv),
                         transversal=float(u @ ev.GW) / nu)
        return F, Fy

    def accept(self, y, p):
        """Re-border on the point's null vectors; the point's data."""
        info = self._rebordered(y, p)
        if info is None:
            return {}
        return {"quadratic": info["quadratic"], "transversal": info["transversal"],
                "ev": info["ev"]}


class NSLocus(Locus):
    """Neimark-Sacker: :math:`(M - e^{i\\theta})(v_r + i v_i) = 0`, :math:`\\bar c^T v = 1`;
    unknowns ``(X, Omega, v_r, v_i, theta)`` (shooting, ``M = I - G_X``)."""

    def __init__(self, eq, trivial, options, y0, p0):
        super().__init__(eq, trivial, options)
        n = eq.n
        self.extra = 2 * n + 1
        X, w, _ = self.split(np.asarray(y0, float)[:self.nx + 1])
        ev = eq.evaluate(X, w, p0, 1)
        if ev is None:
            raise ValueError("the start of the locus cannot be evaluated")
        mu, V = np.linalg.eig(np.eye(n) - ev.GX)
        cand = np.flatnonzero(np.abs(mu.imag) > 1e-8 * np.abs(mu))
        if cand.size == 0:
            raise ValueError("no complex multiplier pair at the start of the Neimark-Sacker locus")
        j = cand[np.argmin(np.abs(np.abs(mu[cand]) - 1.0))]
        if mu[j].imag < 0:
            mu, V = mu.conj(), V.conj()
        v = V[:, j] / np.linalg.norm(V[:, j])
        self.c = v.copy()
        self.start_extra = np.concatenate([v.real, v.imag, [float(np.angle(mu[j]))]])

    def _parts(self, y):
        X, w, z = self.split(y)
        n = self.eq.n
        return X, w, z[:n], z[n:2 * n], float(z[2 * n])

    def _eqs(self, M, vr, vi, th):
        c, s = np.cos(th), np.sin(th)
        e1 = M @ vr - c * vr + s * vi
        e2 = M @ vi - s * vr - c * vi
        cr, ci = self.c.real, self.c.imag
        return np.concatenate([e1, e2, [cr @ vr + ci @ vi - 1.0, cr @ vi - ci @ vr]])

    def values(self, y, p):
        X, w, vr, vi, th = self._parts(y)
        ev = self.eq.evaluate(X, w, p, 1)
        if ev is None:
            return None
        M = np.eye(self.eq.n) - ev.GX
        return np.concatenate([np.zeros(0) if self.trivial else ev.G, self._eqs(M, vr, vi, th)])

    def full(self, y, p):
        X, w, vr, vi, th = self._parts(y)
        n, nx = self.eq.n, self.nx
        ev = self.eq.evaluate(X, w, p, 2)
        if ev is None:
            return None
        M = np.eye(n) - ev.GX
        I = np.eye(n)
        d = []
        for vec in (vr, vi):      # D_vec M = -D_vec G_X, D_vec (dM/dOmega) = -D_vec G_Omega
            eps = self._eps(X, vec)
            e2 = self.eq.evaluate(X + eps * vec, w, p, 2)
            if e2 is None:
                return None
            d.append((-(e2.GX - ev.GX) / eps, -(e2.GW - ev.GW) / eps))
        c, s = np.cos(th), np.sin(th)
        size = nx + 1 + 2 * n + 1
        J = np.zeros((size, size))
        r = 0
        if not self.trivial:
            J[:n, :nx], J[:n, nx] = ev.GX, ev.GW
            r = n
        for k, (dM, dMw) in enumerate(d):        # rows of e1 (k = 0), e2 (k = 1)
            rr = slice(r + k * n, r + (k + 1) * n)
            if not self.trivial:
                J[rr, :nx] = dM
            J[rr, nx] = dMw
        o = nx + 1
        J[r:r + n, o:o + n] = M - c * I
        J[r:r + n, o + n:o + 2 * n] = s * I
        J[r:r + n, -1] = s * vr + c * vi
        J[r + n:r + 2 * n, o:o + n] = -s * I
        J[r + n:r + 2 * n, o + n:o + 2 * n] = M - c * I
        J[r + n:r + 2 * n, -1] = -c * vr + s * vi
        cr, ci = self.c.real, self.c.imag
        J[r + 2 * n, o:o + n], J[r + 2 * n, o + n:o + 2 * n] = cr, ci
        J[r + 2 * n + 1, o:o + n], J[r + 2 * n + 1, o + n:o + 2 * n] = -ci, cr
        F = np.concatenate([np.zeros(0) if self.trivial else ev.G, self._eqs(M, vr, vi, th)])
        self.info = dict(y=y.copy(), p=float(p), ev=ev, theta=th)
        return F, J

    def accept(self, y, p):
        _, _, vr, vi, th = self._parts(y)
        v = vr + 1j * vi
        self.c = v / np.linalg.norm(v)
        info = getattr(self, "info", None)
        return {"angle": abs(th), "ev": info["ev"] if info and np.array_equal(info["y"], y) else None}


class GrazingLocus(Locus):
    """An extreme of ``lam`` at the boundary ``sign * b`` (``b`` of the model at ``p``):
    unknowns ``(X, Omega, phi)``."""

    extra = 1

    def __init__(self, eq, options, sign):
        super().__init__(eq, False, options)
        self.sign = float(sign)

    def _rows(self, y, p, order):
        X, w, z = self.split(y)
        phi = float(z[0])
        eq = self.eq
        level = self.sign * eq.b(p)
        if eq.method == "shooting":
            out = eq.grazing(X, w, p, phi, order)
            if out is None:
                return None
            ev, xg, Yg, dxg, fg = out
            i, j = eq.lam_index()
            r = np.array([xg[j], xg[i] - level])
            if order == 0:
                return ev, r, None
            dr = np.zeros((2, self.nx + 2))
            dr[0, :self.nx], dr[1, :self.nx] = Yg[j], Yg[i]
            dr[0, self.nx], dr[1, self.nx] = dxg[j], dxg[i]
            dr[0, -1], dr[1, -1] = fg[j] / w, fg[i] / w
            return ev, r, dr
        ev = eq.evaluate(X, w, p, 2 if order else 1)
        if ev is None:
            return None
        B = eq.lam_basis(p, phi)
        r = np.array([B[1] @ X, B[0] @ X - level])
        if order == 0:
            return ev, r, None
        dr = np.zeros((2, self.nx + 2))
        dr[0, :self.nx], dr[1, :self.nx] = B[1], B[0]
        dr[0, -1], dr[1, -1] = B[2] @ X, B[1] @ X
        return ev, r, dr

    def values(self, y, p):
        out = self._rows(y, p, 0)
        return None if out is None else np.concatenate([out[0].G, out[1]])

    def full(self, y, p):
        out = self._rows(y, p, 2)
        if out is None:
            return None
        ev, r, dr = out
        J = np.vstack([np.hstack([ev.GX, ev.GW[:, None], np.zeros((self.nx, 1))]), dr])
        self.info = dict(y=y.copy(), p=float(p), ev=ev)
        return np.concatenate([ev.G, r]), J

    def accept(self, y, p):
        info = getattr(self, "info", None)
        return {"phase": float(y[-1]),
                "ev": info["ev"] if info and np.array_equal(info["y"], y) else None}
