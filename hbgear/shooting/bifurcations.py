"""Bifurcations of periodic orbits along a branch, and branch switching at PD.

From the Floquet multipliers :math:`\\mu_i` of consecutive branch points
(docs: Theory, bifurcations; section 3.3 of *Parametric Solution Domain Structures for
Bifurcation and Non-Meshing Dynamic Characteristics of Miter Gear Systems*):

=========  ==============================================  ======================================
kind       test function                                   event
=========  ==============================================  ======================================
``sn``     :math:`\\psi_+ = \\det(I - M) = \\prod (1-\\mu_i)`  a real multiplier through +1: a fold
                                                           of the branch (``data["fold"]``) or,
                                                           if the branch passes, a branch point
``pd``     :math:`\\psi_- = \\det(I + M) = \\prod (1+\\mu_i)`  a real multiplier through -1
``ns``     number of :math:`|\\mu_i| > 1` changes by an    a complex pair through the unit circle
           even number, :math:`\\psi_\\pm` keep their sign
``grazing`` :math:`\\lambda_{min} \\mp b`,                  an extreme of ``lam`` crossing a
           :math:`\\lambda_{max} \\mp b`                     dead-zone boundary
=========  ==============================================  ======================================

The grazing points are looked for on every mesh of a gear train (the extremes of each
mesh's :math:`\\lambda_j`), each marked with its mesh index ``data["mesh"]``.

A sign change between two points is located on the segment joining them:
the orbit at fraction :math:`\\sigma` solves :math:`G = 0` together with the
hyperplane :math:`d \\cdot (z - z_a - \\sigma d) = 0`, :math:`z = (X_0/S, p)`,
:math:`d = z_b - z_a` (this works through a fold as well), and
:math:`\\sigma` is found by Brent's bracketing method (bisection for the NS
count) until the parameter is known to ``locate_tol``.  Folds come located
from the pseudo-arclength continuation (a sign change of :math:`dp/ds`).

Branch switching at PD: the period-:math:`2P` orbit is started from the PD
point perturbed along the eigenvector :math:`v` of the multiplier -1, with the
amplitude along :math:`v` fixed and the parameter free (the doubled branch is a
pitchfork of :math:`G_{2P} = 0`, tangent to :math:`v`), accepted once it is not
the period-:math:`P` orbit, then continued away from the PD point (and
switched again, up to ``pmax``).
"""
from __future__ import annotations

import math

import numpy as np

from ..continuation import SpecialPoint
from ..timedomain import IntegrationError
from .branch import mesh_extremes
from .orbit import floquet
from .periodmap import OMEGA
from .tracer import trace

SEGMENT_MAX_ITER = 12      # Newton iterations of a point on a segment (a short one: 2-3 suffice)
BISECTION_MAX_ITER = 60    # halvings of the NS bracket (2^-60 of a step)
SWITCH_AMPLITUDES = tuple(1e-3 * 2.0 ** np.arange(11))  # the one PD-switching ladder: starts
                           # of the period-2P orbit along the -1 eigenvector, relative to
                           # 1 + |X0|, 1e-3 to 1 (smooth: |p - p*| ~ h^2); the maps' cells,
                           # past the PD at fixed p, climb its rungs CELL_SWITCH_RUNGS
CELL_SWITCH_RUNGS = slice(3, 9)  # 0.008 to 0.256: a cell lies a finite step past the PD, where
                           # the doubled orbit already has a finite amplitude
REAL_TOL = 1e-8            # a multiplier with |Im mu| <= REAL_TOL |mu| is real
SWITCH_MIN_OFFSET = 1e-5   # the first orbit of the new branch is at least this far (times
                           # 1 + |p|) from the PD point, so its side and tangent are clear ...
SWITCH_MAX_OFFSET = 5e-3   # ... and at most this far (bisecting the amplitude)
SWITCH_BISECTIONS = 20
PERIOD_SEPARATION = 1e-6   # |X - Phi_P(X)| above this (1 + |X|) is a genuine period-2P orbit


def psi_sn(mu):
    """:math:`\\prod_i (1 - \\mu_i)` (real): changes sign when a real multiplier passes +1."""
    return float(np.prod(1.0 - np.asarray(mu)).real)


def psi_pd(mu):
    """:math:`\\prod_i (1 + \\mu_i)` (real): changes sign when a real multiplier passes -1."""
    return float(np.prod(1.0 + np.asarray(mu)).real)


def unstable_count(mu, tol=0.0):
    """Number of multipliers with :math:`|\\mu| > 1 + tol`."""
    return int(np.sum(np.abs(np.asarray(mu)) > 1.0 + tol))


class _Segment:
    """Orbits on the segment between branch points ``a`` and ``b`` (scaled coordinates)."""

    def __init__(self, ev, xa, pa, xb, pb, scale, tol):
        self.ev, self.scale, self.tol = ev, scale, tol
        self.za = np.append(xa / scale, pa)
        self.zb = np.append(xb / scale, pb)
        self.d = self.zb - self.za
        self.pa, self.pb = pa, pb
        self.last = None   # (sigma, z) of the last solved point, a warm start

    def solve(self, sigma):
        """``(x, p)`` on the hyperplane at ``sigma``, or None if Newton fails."""
        zs = self.za + sigma * self.d
        z = zs.copy()
        if self.last is not None:
            s0, z0 = self.last
            z = z0 + (sigma - s0) * self.d
        d = self.d
        z = bordered_newton(self.ev.residual, z, d, lambda z: d @ (z - zs), self.scale, self.tol,
                            lambda z, c: abs(c) <= 1e-14 * (1.0 + np.max(np.abs(z))),
                            SEGMENT_MAX_ITER)
        if z is None:
            return None
        self.last = (sigma, z.copy())
        return self.scale * z[:-1], z[-1]

    def sigma_tol(self, locate_tol):
        dp = abs(self.pb - self.pa)
        return min(1e-3, locate_tol / dp) if dp > 0 else 1e-10


def is_real(mu):
    """Whether each multiplier is real (:data:`REAL_TOL`)."""
    mu = np.asarray(mu)
    return np.abs(mu.imag) <= REAL_TOL * np.abs(mu)


def critical_kind(mu):
    """The kind of the stability loss that the multipliers ``mu`` outside the unit circle
    show: ``"pd"`` if one is real and below -1, else ``"sn"`` if one is real (above +1),
    else ``"ns"`` (a complex pair)."""
    mu = np.asarray(mu)
    out = np.abs(mu) > 1.0
    real = is_real(mu)
    if np.any(out & real & (mu.real < 0)):
        return "pd"
    if np.any(out & real):
        return "sn"
    return "ns"


def _critical(mu, target):
    """The multiplier nearest ``target`` (+1, -1) or, for None, the complex one nearest
    the unit circle."""
    mu = np.asarray(mu)
    if target is None:
        cand = mu[~is_real(mu)]
        if cand.size == 0:
            cand = mu
        return cand[np.argmin(np.abs(np.abs(cand) - 1.0))]
    return mu[np.argmin(np.abs(mu - target))]


def pd_eigenvector(M, real_only=False):
    """``(mu, v)``: the multiplier of ``M`` nearest -1 and its (real part of the)
    eigenvector, of unit 2-norm; with ``real_only`` among the real multipliers, and
    ``(mu, None)`` unless that multiplier is below -1 (past the period doubling)."""
    w, V = np.linalg.eig(M)
    j = int(np.argmin(np.abs(w + 1.0) + (~is_real(w)) * 1e9 if real_only else np.abs(w + 1.0)))
    if real_only and not w[j].real < -1.0:
        return w[j], None
    v = V[:, j].real
    return w[j], v / np.linalg.norm(v)


def _make_point(ev, kind, seg, i, x, p, located, extra):
    fam = ev.family
    try:
        v = ev.value(x, p, 1)
        mu = floquet(v.monodromy)
        M = v.monodromy
    except IntegrationError:
        mu, M = np.zeros(0, complex), None
    data = dict(multipliers=mu, omega=fam.omega_at(p), period=fam.period, located=located)
    data.update(extra)
    if kind == "pd" and M is not None:
        data["eigenvector"] = pd_eigenvector(M)[1]
        data["mu"] = complex(_critical(mu, -1.0))
    elif kind == "sn" and mu.size:
        data["mu"] = complex(_critical(mu, 1.0))
    elif kind == "ns" and mu.size:
        c = _critical(mu, None)
        data["mu"] = complex(c)
        data["angle"] = float(abs(np.angle(c)))
    if isinstance(data.get("mu"), complex):
        c = data.pop("mu")
        data["mu_re"], data["mu_im"] = float(c.real), float(c.imag)
    return SpecialPoint(kind=kind, p=float(p), index=int(i), x=np.asarray(x, float),
                        bracket=(float(seg.pa), float(seg.pb)), data=data)


def _locate_root(seg, f, fa, fb, xtol):
    """Brent on ``sigma -> f(point(sigma))``; returns ``(x, p, located)``."""
    from scipy.optimize import brentq   # here: scipy.optimize is slow to import

    cache = {}

    def g(s):
        if s == 0.0:
            return fa
        if s == 1.0:
            return fb
        pt = seg.solve(s)
        if pt is None:
            raise RuntimeError("segment point did not converge")
        cache[s] = pt
        return f(*pt)

    try:
        s = brentq(g, 0.0, 1.0, xtol=xtol, maxiter=100)
        pt = cache.get(s) or seg.solve(s)
        if pt is None:
            raise RuntimeError
        return pt[0], pt[1], True
    except (RuntimeError, ValueError):
        pt = seg.solve(0.5)
        if pt is None:
            z = seg.za + 0.5 * seg.d
            pt = (seg.scale * z[:-1], z[-1])
        return pt[0], pt[1], False


def _locate_count(seg, ev, na, xtol):
    """Bisection on ``unstable_count(mu) == na`` (no tolerance); ``(x, p, located)``."""
    lo, hi = 0.0, 1.0
    best = None
    for _ in range(BISECTION_MAX_ITER):
        if hi - lo <= xtol:
            break
        mid = 0.5 * (lo + hi)
        pt = seg.solve(mid)
        if pt is None:
            break
        best = pt
        mu = floquet(ev.value(pt[0], pt[1], 1).monodromy)
        if unstable_count(mu) == na:
            lo = mid
        else:
            hi = mid
    pt = seg.solve(0.5 * (lo + hi))
    if pt is None:
        pt = best
    if pt is None:
        z = seg.za + 0.5 * seg.d
        return seg.scale * z[:-1], z[-1], False
    return pt[0], pt[1], hi - lo <= xtol


def _grazing_points(ev, branch, seg, i, xtol, meshes, shooting):
    """The grazing points between branch points ``i`` and ``i + 1``: an extreme of a mesh's
    ``lam`` crossing ``+b`` or ``-b``, located by Brent on the segment.  The first mesh's
    extremes come from the period map's located extrema; the other meshes' of a train from
    samples of the orbit (:func:`~hbgear.shooting.branch.mesh_extremes`), and every point
    of a train carries its mesh index in ``data["mesh"]``."""
    out = []
    if len(meshes) > 1:
        lo, hi = branch.mesh_array("lam_min"), branch.mesh_array("lam_max")
    else:
        lo, hi = branch.lam_min[:, None], branch.lam_max[:, None]
    for m, mesh in enumerate(meshes):
        b = mesh.b
        ea, eb = (lo[i, m], hi[i, m]), (lo[i + 1, m], hi[i + 1, m])
        for j, name in enumerate(("lam_min", "lam_max")):
            for level, label in ((b, "+b"), (-b, "-b")):
                fa, fb = ea[j] - level, eb[j] - level
                if not fa * fb < 0:
                    continue
                if m == 0:
                    def f(x, q, j=j, level=level):
                        v = ev.value(x, q, 1)
                        return (v.lam_min, v.lam_max)[j] - level
                else:
                    def f(x, q, j=j, level=level, m=m):
                        return mesh_extremes(ev.family, x, q, shooting)[m, j] - level
                x, pp, ok = _locate_root(seg, f, fa, fb, xtol)
                extra = {"extreme": name, "boundary": label}
                if len(meshes) > 1:
                    extra["mesh"] = m
                out.append(_make_point(ev, "grazing", seg, i, x, pp, ok, extra))
    return out


def detect_special_points(ev, branch, folds, opts):
    """SN, PD, NS and grazing points of ``branch``, located, in branch order.

    Parameters
    ----------
    ev : Evaluator
    branch : OrbitBranch
    folds : list of SpecialPoint
        The folds located by the pseudo-arclength continuation.
    opts : CPNFOptions

    Returns
    -------
    list of SpecialPoint
    """
    sh = opts.shooting
    kinds = opts.detect
    fam = ev.family
    mesh = fam.system.mesh
    meshes = fam.system.meshes
    scale = branch.scale if branch.scale is not None else np.ones(branch.x.shape[1])
    fold_at = {sp.index: sp for sp in folds}
    out = []
    mus = branch.multipliers
    p, X = branch.p, branch.x
    for i in range(len(p) - 1):
        mua, mub = mus[i], mus[i + 1]
        seg = _Segment(ev, X[i], p[i], X[i + 1], p[i + 1], scale, sh.tol)
        xtol = seg.sigma_tol(opts.locate_tol)
        found = []
        if "sn" in kinds and i in fold_at:
            sp = fold_at[i]
            pt = _make_point(ev, "sn", seg, i, sp.x, sp.p, bool(sp.data.get("located", True)),
                             {"fold": True})
            found.append(pt)
        sa, sb = psi_sn(mua), psi_sn(mub)
        sn_change = sa * sb < 0
        if "sn" in kinds and sn_change and i not in fold_at:
            x, pp, ok = _locate_root(seg, lambda x, q: psi_sn(floquet(ev.value(x, q, 1).monodromy)),
                                     sa, sb, xtol)
            found.append(_make_point(ev, "sn", seg, i, x, pp, ok, {"fold": False}))
        da, db = psi_pd(mua), psi_pd(mub)
        pd_change = da * db < 0
        if "pd" in kinds and pd_change:
            x, pp, ok = _locate_root(seg, lambda x, q: psi_pd(floquet(ev.value(x, q, 1).monodromy)),
                                     da, db, xtol)
            found.append(_make_point(ev, "pd", seg, i, x, pp, ok, {}))
        na, nb = unstable_count(mua, sh.stability_tol), unstable_count(mub, sh.stability_tol)
        if "ns" in kinds and na != nb and (na - nb) % 2 == 0 and not sn_change and not pd_change \
                and i not in fold_at:
            x, pp, ok = _locate_count(seg, ev, unstable_count(mua), xtol)
            found.append(_make_point(ev, "ns", seg, i, x, pp, ok, {}))
        if "grazing" in kinds and mesh is not None:
            found.extend(_grazing_points(ev, branch, seg, i, xtol, meshes, sh))
        sgn = 1.0 if p[i + 1] >= p[i] else -1.0
        found.sort(key=lambda sp: sgn * sp.p)
        out.extend(found)
    return out


def _bordered_switch(fam2, x_pd, p_pd, v, h, tol, max_iter):
    """Newton on :math:`[G_{2P}(X, p);\\ v \\cdot (X - X^*) - h] = 0`: the period-doubled
    branch leaves the PD point tangent to ``v`` (a pitchfork of the doubled map),
    so fixing its amplitude along ``v`` and freeing ``p`` picks it out."""
    n2 = x_pd.size

    def residual(x, p):
        if fam2.param == OMEGA and p <= 0:
            return None
        try:
            val = fam2.at(p)(x, 2)
        except IntegrationError:
            return None
        return x - val.x1, np.eye(n2) - val.monodromy, -val.dphi_dp

    c = np.append(v, 0.0)
    z = bordered_newton(residual, np.append(x_pd + h * v, p_pd), c,
                        lambda z: v @ (z[:-1] - x_pd) - h, np.ones(n2), tol,
                        lambda z, g: abs(g) <= 1e-12 * (1 + abs(h)), max_iter)
    return None if z is None else (z[:-1], z[-1])


def bordered_newton(residual, z, c, gap, scale, tol, gap_ok, max_iter):
    """Newton on the bordered system :math:`[G(S z_x, p);\\ g(z)] = 0` with the linear
    constraint :math:`g` of gradient ``c`` (a hyperplane through a branch, or a fixed
    amplitude along an eigenvector), in the scaled unknowns :math:`z = (x / S, p)`.

    Parameters
    ----------
    residual : callable
        ``residual(x, p) -> (G, G_x, G_p)``, or None where it cannot be evaluated.
    z : ndarray, shape (n + 1,)
        The start.
    c : ndarray, shape (n + 1,)
    gap : callable
        ``gap(z)``, the constraint's value.
    scale : ndarray, shape (n,)
        :math:`S`.
    tol : float
        Converged when :math:`|G|_\\infty \\le` ``tol`` :math:`(1 + |x|_\\infty)` and
        ``gap_ok(z, gap(z))``.
    max_iter : int

    Returns
    -------
    ndarray or None
        The solution ``z``, None when Newton fails (a residual that cannot be evaluated
        or is not finite, a singular bordered matrix, or ``max_iter`` reached).
    """
    for _ in range(max_iter):
        x, p = scale * z[:-1], z[-1]
        out = residual(x, p)
        if out is None:
            return None
        G, Gx, Gp = out
        if not np.all(np.isfinite(G)):
            return None
        g = gap(z)
        if np.max(np.abs(G)) <= tol * (1.0 + np.max(np.abs(x))) and gap_ok(z, g):
            return z
        J = np.vstack([np.column_stack([Gx * scale, Gp]), c])
        try:
            dz = np.linalg.solve(J, -np.append(G, g))
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(dz)):
            return None
        z = z + dz
    return None


def switch_at_pd(ev, sp, opts):
    """The period-doubled orbit next to the PD point ``sp``.

    The branch of period :math:`2P` leaves the PD point tangent to the
    eigenvector :math:`v` of the multiplier -1: for a smooth system it is a
    pitchfork of :math:`G_{2P} = 0` (:math:`p - p^* \\propto h^2`); for a
    piecewise-linear one (the gear in one contact regime) it is a straight
    segment at :math:`p = p^*` until the orbit grazes, then it bends.  It is
    followed by Newton on :math:`G_{2P} = 0` with the amplitude
    :math:`v \\cdot (X - X^*) = h` fixed and :math:`p` free, for growing
    :math:`h` (``SWITCH_AMPLITUDES``), until :math:`|p - p^*|` is at least
    ``SWITCH_MIN_OFFSET`` (bisecting :math:`h` when it jumps past
    ``SWITCH_MAX_OFFSET``), and accepted when it is not the period-:math:`P` orbit.

    Parameters
    ----------
    ev : Evaluator
        Of the branch of period ``P``.
    sp : SpecialPoint
        Of kind ``"pd"`` with its ``eigenvector``.
    opts : CPNFOptions

    Returns
    -------
    (family, x0, p0) or None
        The period-``2P`` family and its first orbit.
    """
    fam = ev.family
    fam2 = fam.with_period(2 * fam.period)
    v = sp.data.get("eigenvector")
    if v is None:
        return None
    x_pd = sp.x
    xs = 1.0 + np.max(np.abs(x_pd))
    tol = opts.shooting.tol
    lo_off = SWITCH_MIN_OFFSET * (1.0 + abs(sp.p))
    hi_off = SWITCH_MAX_OFFSET * (1.0 + abs(sp.p))

    def attempt(h):
        out = _bordered_switch(fam2, x_pd, sp.p, v, h, tol, SEGMENT_MAX_ITER)
        if out is None:
            return None
        x, p = out
        try:
            x1 = fam.at(p)(x, 0).x1
        except IntegrationError:
            return None
        if np.max(np.abs(x - x1)) <= PERIOD_SEPARATION * (1.0 + np.max(np.abs(x))):
            return None
        return x, p

    def refine(h_lo, h_hi, best):
        """Bisect the amplitude between a point still at p* and one too far or failed."""
        for _ in range(SWITCH_BISECTIONS):
            h_mid = math.copysign(math.sqrt(h_lo * h_hi), h_hi)
            mid = attempt(h_mid)
            off = abs(mid[1] - sp.p) if mid is not None else np.inf
            if off < lo_off:
                h_lo = h_mid
                continue
            h_hi = h_mid
            if mid is not None:
                best = mid
                if off <= hi_off:
                    break
        return best

    for sign in (1.0, -1.0):
        h_lo = None          # largest amplitude whose orbit is still at p = p*
        for amp in SWITCH_AMPLITUDES:
            h = sign * amp * xs
            pt = attempt(h)
            off = abs(pt[1] - sp.p) if pt is not None else np.inf
            if pt is not None and off < lo_off:
                h_lo = h
                continue
            if pt is None and h_lo is None:
                continue
            if h_lo is not None and (pt is None or off > hi_off):
                pt = refine(h_lo, h, pt)
            if pt is not None:
                return fam2, pt[0], pt[1]
    return None


def switch_branches(ev, branch, p_end, opts):
    """Continue the period-doubled branch born at each PD point of ``branch``.

    The new branch is continued away from the PD point: towards ``p_end``
    when it lies past the point in the branch direction, towards the start
    of ``branch`` otherwise.  Cascades continue while ``2P <= pmax``.
    """

    if 2 * ev.family.period > opts.pmax:
        return []
    children = []
    p0 = float(branch.p[0])
    for sp in branch.special_points:
        if sp.kind != "pd" or not sp.data.get("located", False):
            continue
        forward = 1.0 if p_end > p0 else -1.0
        found = switch_at_pd(ev, sp, opts)
        if found is None:
            continue
        fam2, x0, p_start = found
        side = forward if (p_start - sp.p) * forward >= 0 else -forward
        target = p_end if side == forward else p0
        if (target - p_start) * side <= 0:
            continue
        child = trace(fam2, x0, p_start, target, opts, detect=detect_special_points,
                      switch=switch_branches)
        child.origin = sp
        children.append(child)
    return children
