"""The points of a frequency-response curve: their stability (Hill's method or the
monodromy from the HB state), the bisection of stability and impact-state changes on
the branch, the SN/PD/NS and grazing points between points, the assembled
:class:`~hbgear.frc.FRCResult`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _lapack
from .. import metrics as _metrics
from ..continuation import SpecialPoint, point_between
from ..hb import hill
from ..hb.hill import STABILITY_TOL
from ..hb.reduction import invariant_split, observable_split
from ..model.system import cached_on
from .options import MONODROMY_RTOL
from .result import FRCResult



def corrector_residual(problem):
    """``problem.residual`` as the continuation's corrector takes it: a function carrying the
    problem's compiled Newton iteration (``bordered_newton``, where it has one; see
    :meth:`hbgear.continuation.corrector._Arc._newton`), for the steps of a curve and for the
    points :func:`_refine` inserts alike."""
    def residual(x, p):
        return problem.residual(x, p)
    residual.bordered_newton = getattr(problem, "bordered_newton", None)
    return residual


def _full(problem, X, omega):
    return problem.expand(X, omega) if hasattr(problem, "expand") else np.asarray(X, float)


def _lam_extremes(problem, X):
    """Sampled ``(lam_min, lam_max)`` of one solution (no Newton polish: the grazing
    step hook needs them to about 1e-5 of ``b``; the result's come from :func:`_all_extremes`)."""
    lo, hi = problem.extrema(X, refine=False)
    return float(lo), float(hi)


def _all_extremes(problem, Xs):
    """``(lam_min, lam_max)`` of every solution, arrays of shape (m,), in one batched call."""
    lo, hi = problem.extrema(np.asarray(Xs, dtype=float).reshape(len(Xs), -1))
    return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)


def _assemble(model, problem, method, segments, opts, b):
    omegas, Xs, Xfull, branch, specials, mults, stabs = [], [], [], [], [], [], []
    stability = _stability_function(model, problem, opts)
    n2 = 2 * model.ndof
    no_mult = np.full(n2, np.nan + 0j)
    offset = 0
    for k, (br, keep) in enumerate(segments):
        idx = np.flatnonzero(keep)
        pts = []
        for i in idx:
            d = br.data[i] if i < len(br.data) else {}
            xf = d["X_full"] if "X_full" in d else _full(problem, br.x[i], br.p[i])
            mu, st = stability(br.x[i], xf, float(br.p[i])) if stability else (no_mult, False)
            pts.append(_Pt(br.x[i], float(br.p[i]), br.tangent[i], xf, mu, st, int(i),
                           d.get("lam_min_sampled")))
        if stability and opts.locate_stability is not None:
            pts = _refine(problem, br, pts, opts, b, stability)
        remap = {}
        for j, pt in enumerate(pts):
            omegas.append(pt.p)
            Xs.append(pt.x)
            Xfull.append(pt.xf)
            mults.append(pt.mu)
            stabs.append(pt.stable)
            branch.append(k)
            if pt.orig is not None:
                remap[pt.orig] = offset + j
        for sp in br.special_points:
            if sp.index in remap:
                specials.append(SpecialPoint(kind=sp.kind, p=sp.p, index=remap[sp.index],
                                             x=sp.x, bracket=sp.bracket, data=sp.data))
        offset += len(pts)
    omegas = np.array(omegas)
    m = omegas.size
    lam_min, lam_max = _all_extremes(problem, Xs)
    mult = np.array(mults).reshape(m, n2)
    stable = np.array(stabs, dtype=bool).reshape(m)
    mesh_lo, mesh_hi, impact = _mesh_extremes(model, problem, np.array(Xfull), lam_min, lam_max, b)
    branch = np.array(branch)
    fold_idx = {sp.index for sp in specials if sp.kind == "fold"}
    specials += [sp for sp in _stability_changes(omegas, branch, stable, mult, opts.stability)
                 if not (sp.kind == "sn" and fold_idx & {sp.index - 1, sp.index, sp.index + 1})]
    first = _grazing_points(omegas, branch, lam_min, lam_max, b)
    specials += first
    meshes = 0 if mesh_lo is None else mesh_lo.shape[1]
    if meshes > 1:              # a train: every grazing point names its mesh, as on a branch
        for sp in first:
            sp.data["mesh"] = 0
    for j in range(1, meshes):
        for sp in _grazing_points(omegas, branch, mesh_lo[:, j], mesh_hi[:, j],
                                  model.meshes[j].b):
            sp.data["mesh"] = j
            specials.append(sp)
    specials.sort(key=lambda s: (s.index, s.p))
    success = all(br.success for br, _ in segments)
    messages = "; ".join(f"branch {k}: {br.stop_reason}" for k, (br, _) in enumerate(segments))
    return FRCResult(omega=omegas, X=np.array(Xfull), lam_min=lam_min, lam_max=lam_max,
                     stable=stable, multipliers=mult, impact_state=impact, branch=branch,
                     special_points=specials, method=method,
                     harmonics=getattr(getattr(problem, "fourier", None), "H", 1),
                     subharmonic=getattr(getattr(problem, "fourier", None), "nu", 1),
                     dof_names=tuple(model.dof_names), b=b, success=success, message=messages,
                     system_name=model.name, mesh_info=tuple(model.meshes),
                     mesh_lam_min=mesh_lo, mesh_lam_max=mesh_hi)


def _mesh_extremes(model, problem, Xfull, lam_min, lam_max, b):
    """Every mesh's extremes, shape (m, meshes) (None without a mesh), and the impact
    states of the points: the train's most severe mesh (:func:`hbgear.metrics.train_state`)."""
    if b is None or not model.meshes:
        return None, None, np.full(lam_min.size, -1)
    lo, hi = [lam_min], [lam_max]
    m, n = lam_min.size, model.ndof
    if m and len(model.meshes) > 1:
        Q = Xfull.reshape(m, -1, n)
        for mesh in model.meshes[1:]:
            a, c = problem.fourier.extrema(Q[:, :, mesh.dof])
            lo.append(np.asarray(a, dtype=float))
            hi.append(np.asarray(c, dtype=float))
    lo, hi = np.stack(lo, axis=1), np.stack(hi, axis=1)
    impact = np.array([int(_metrics.train_state(_metrics.impact_state(v, mesh.b)
                                                for v, mesh in zip(row, model.meshes))[0])
                       for row in lo], dtype=int)
    return lo, hi, impact


@dataclass
class _Pt:
    """One point of a segment being assembled (``orig``: its index on the branch, None if
    inserted by :func:`_refine`)."""

    x: np.ndarray
    p: float
    t: np.ndarray
    xf: np.ndarray
    mu: np.ndarray
    stable: bool
    orig: int | None
    lo: float | None = None     # the sampled lam_min (_lam_extremes), when already known


MAX_BISECTIONS = 12     # per stability or impact-state change: 2^-12 of a segment


def _refine(problem, br, pts, opts, b, stability):
    """Bisect every pair of consecutive branch points whose stability or impact state
    differ until they are at most ``opts.locate_stability`` apart in Omega.

    ``state_at`` interpolates between the points, and where a pair of multipliers
    collides on the real axis and leaves the unit circle, ``max |mu|`` grows like a square
    root: linear interpolation across a long segment puts the change far off (0.03 in
    Omega on the miter7 preset at alpha = 0.2).  Inserted points are corrected on the branch
    (:func:`hbgear.continuation.point_between`)."""
    tol = float(opts.locate_stability)
    residual = corrector_residual(problem)

    def key(pt):
        if b is None:
            return pt.stable, None
        lo = pt.lo if pt.lo is not None else _lam_extremes(problem, pt.x)[0]
        return pt.stable, _metrics.impact_state(lo, b)[0]

    out = [pts[0]] if pts else []
    keys = [key(pts[0])] if pts else []
    for nxt in pts[1:]:
        a, ka = out[-1], keys[-1]
        kc = key(nxt)
        adjacent = a.orig is not None and nxt.orig == a.orig + 1
        inserted = []
        c, kcur = nxt, kc
        for _ in range(MAX_BISECTIONS if adjacent else 0):
            if ka == kcur or abs(c.p - a.p) <= tol:
                break
            pair = _Pair(np.array([a.x, c.x]), np.array([a.p, c.p]), np.array([a.t, c.t]), br.scale)
            got = point_between(residual, pair, 0, 0.5, opts.continuation)
            if got is None:
                break
            x, p, t = got
            xf = _full(problem, x, p)
            mu, st = stability(x, xf, p)
            mid = _Pt(x, p, t, xf, mu, st, None)
            km = key(mid)
            inserted.append(mid)
            if km != ka:
                c, kcur = mid, km
            else:
                a, ka = mid, km
        if inserted:
            y0 = np.append(out[-1].x / br.scale, out[-1].p)
            t0 = out[-1].t
            inserted.sort(key=lambda q: float(t0 @ (np.append(q.x / br.scale, q.p) - y0)))
            for q in inserted:
                out.append(q)
                keys.append(key(q))
        out.append(nxt)
        keys.append(kc)
    return out


@dataclass
class _Pair:
    """Two consecutive points in the form :func:`~hbgear.continuation.point_between` reads."""

    x: np.ndarray
    p: np.ndarray
    tangent: np.ndarray
    scale: np.ndarray


def _stability_function(model, problem, opts):
    """``f(X, X_full, omega) -> (multipliers, stable)`` of one point (see
    FRCOptions.stability), or None without stability."""
    if not opts.stability:
        return None
    nu = getattr(getattr(problem, "fourier", None), "nu", 1)
    if opts.stability == "monodromy":
        from ..timedomain import Flow, IntegratorOptions   # here: loaded for monodromies only
        integ = IntegratorOptions(rtol=opts.monodromy_rtol, atol=opts.monodromy_rtol * 1e-2)

        def flow(system, ncol):     # one packed model for the whole curve, re-targeted per point
            try:
                return Flow(system, 1.0, integ, ncol=ncol)
            except ValueError:      # an element the time integrator does not support
                return None
        observed = _observed(model)
        obase = None if observed is None else flow(observed[0].system, 2 * observed[0].system.ndof)
        if obase is not None:       # the observed system's monodromy, and the rest exact
            obs, null_exponents = observed

            def monodromy(X, Xf, omega):
                mu = _observed_multipliers(model, obs, null_exponents, Xf, float(omega), nu,
                                           obase)
                return mu, bool(np.max(np.abs(mu)) < 1 + STABILITY_TOL)
            return monodromy
        split = invariant_split(model)
        base = flow(model, 2 * model.ndof if split is None else split.basis.shape[1])
        if base is not None:
            def monodromy(X, Xf, omega):
                mu = _monodromy_multipliers(model, Xf, float(omega), nu, base, split)
                return mu, bool(np.max(np.abs(mu)) < 1 + STABILITY_TOL)
            return monodromy

    def by_hill(X, Xf, omega):
        hr = hill(problem, X, omega, harmonics=opts.hill_harmonics)
        return hr.multipliers, hr.stable
    return by_hill


def _state_at_zero(model, X, omega, nu, out=None):
    """``[q(0), q'(0)]`` of a harmonic-major solution vector (written into the first ``2n``
    entries of ``out`` when given)."""
    n = model.ndof
    Q = np.asarray(X).reshape(-1, n)               # [q0, qc1, qs1, ...] at theta = 0:
    H = (Q.shape[0] - 1) // 2                      # q(0) = q0 + sum qc_k,
    out = np.empty(2 * n) if out is None else out  # q'(0) = w sum k qs_k
    np.add(Q[0], Q[1::2].sum(axis=0), out=out[:n])
    np.multiply(np.arange(1.0, H + 1.0) @ Q[2::2], omega / nu, out=out[n:2 * n])
    return out


def _monodromy_multipliers(model, X, omega, nu, base=None, split=None):
    """Eigenvalues of the monodromy of the period ``nu T`` from the HB state, sorted by
    modulus.  ``base``: a flow of the model to re-target, with 2n tangent columns, or with
    one per basis vector of ``split`` (:func:`hbgear.hb.reduction.invariant_split`: the
    columns then start along the invariant subspace, and the other multipliers are
    those of the time-invariant quotient)."""
    n2 = 2 * model.ndof
    if base is None:
        from ..timedomain import Flow, IntegratorOptions   # here: loaded for monodromies only
        base = Flow(model, 1.0, IntegratorOptions(rtol=MONODROMY_RTOL, atol=MONODROMY_RTOL * 1e-2),
                    ncol=n2 if split is None else split.basis.shape[1])
    flow = base.retarget(omega)            # the curve's one flow, moved in place
    start = _start_columns(split, n2)      # one column per row
    y0 = np.empty(n2 + start.size)
    _state_at_zero(model, X, omega, nu, out=y0)
    y0[n2:] = start
    y1, _ = flow.advance(y0, 0.0, nu * flow.period)
    cols = y1[n2:].reshape(-1, n2).T                                 # Phi @ start.T
    mu = np.linalg.eigvals(cols) if split is None else \
        split.multipliers(split.basis.T @ cols, nu * flow.period)
    return mu[np.argsort(-np.abs(mu), kind="stable")]


_IDENTITY = {}


def _start_columns(split, n2):
    """The monodromy's tangent columns at the start, flattened one column per row: the
    ``split``'s basis vectors, or the identity's columns (made once)."""
    if split is None:
        if n2 not in _IDENTITY:
            _IDENTITY[n2] = np.eye(n2).ravel()
        return _IDENTITY[n2]
    return cached_on(split, "_start_columns", lambda sp: np.ascontiguousarray(sp.basis.T).ravel())


def _observed(model):
    """``(ObservedSystem, exponents of the unobservable part)`` of ``model``
    (:func:`hbgear.shooting.observed_system`), or None where it has none."""
    from ..hb.observed import observed_system   # here: loaded for monodromies only
    obs = observed_system(model)
    if obs is None:
        return None
    return obs, observable_split(model).null_exponents


def _observed_multipliers(model, obs, null_exponents, X, omega, nu, base):
    """The multipliers of :func:`_monodromy_multipliers` from the observed system ``obs``
    (:mod:`hbgear.hb.observed`): the Jacobian is block triangular in the observable
    split, so the monodromy's eigenvalues are those of the observed system's monodromy (``o``
    states and ``o`` tangent columns: 4 and 4 on the gear, where the full system carries 14
    and 4) and :math:`e^{\\lambda \\nu T}` for the exponents ``null_exponents`` of the
    unobservable part.  ``base``: a flow of ``obs.system`` with ``o`` tangent columns."""
    n2, o = 2 * model.ndof, 2 * obs.system.ndof
    flow = base.retarget(omega)
    x0 = _state_at_zero(model, X, omega, nu, out=np.empty(n2))
    y0 = np.empty(o * (1 + o))
    np.matmul(obs.project, x0, out=y0[:o])
    y0[o:] = _start_columns(None, o)
    y1, _ = flow.advance(y0, 0.0, nu * flow.period)
    mu = np.concatenate([_lapack.eigvals(y1[o:].reshape(o, o).T),
                         np.exp(null_exponents * (nu * flow.period))])
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def _stability_changes(omega, branch, stable, mult, computed):
    """Stability changes between consecutive points, classified by the multiplier
    that crosses the unit circle: real > 0 (SN / fold), real < 0 (PD), complex (NS)."""
    if not computed:
        return []
    out = []
    for i in range(omega.size - 1):
        if branch[i] != branch[i + 1] or stable[i] == stable[i + 1]:
            continue
        j = i + 1 if stable[i] else i       # the unstable side holds the crossing multiplier
        mu = mult[j][np.argmax(np.abs(mult[j]))]
        if abs(mu.imag) > 1e-6 * max(1.0, abs(mu)):
            kind = "ns"
        elif mu.real < 0:
            kind = "pd"
        else:
            kind = "sn"
        out.append(SpecialPoint(kind=kind, p=0.5 * (omega[i] + omega[i + 1]), index=i, x=None,
                                bracket=(float(omega[i]), float(omega[i + 1])),
                                data={"multiplier": [float(mu.real), float(mu.imag)]}))
    return out


def _grazing_points(omega, branch, lam_min, lam_max, b):
    """``lam_min`` or ``lam_max`` crossing ``+-b`` between consecutive points (linear
    interpolation); of the first mesh, or of the mesh whose extremes are given (the
    caller tags each grazing point of a train with its mesh, ``data["mesh"]``)."""
    if b is None:
        return []
    out = []
    for i in range(omega.size - 1):
        if branch[i] != branch[i + 1]:
            continue
        for name, v in (("lam_min", lam_min), ("lam_max", lam_max)):
            for level in (b, -b):
                a, c = v[i] - level, v[i + 1] - level
                if a == 0 or a * c < 0:
                    t = a / (a - c) if a != c else 0.0
                    w = omega[i] + t * (omega[i + 1] - omega[i])
                    out.append(SpecialPoint(kind="grazing", p=float(w), index=i, x=None,
                                            bracket=(float(omega[i]), float(omega[i + 1])),
                                            data={"extreme": name, "level": float(level)}))
    return out
