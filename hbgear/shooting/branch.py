"""Records of shooting branches: the points, their multipliers and metrics, the special points.

:class:`OrbitBranch` is what :func:`hbgear.shooting.continue_orbit` returns;
:class:`Evaluator` caches the map evaluations ``(G, G_X, G_p)`` of a
:class:`~hbgear.shooting.periodmap.ParameterFamily` for the continuation, the
point records and the location of special points.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import continuation as _cont
from .. import metrics as _metrics
from ..timedomain import IntegrationError, orbit_samples_and_metrics, periodic_samples
from .orbit import floquet, is_stable
from .periodmap import OMEGA

CACHE = 8                # map evaluations kept for the point hooks


@dataclass
class OrbitBranch:
    """A continued branch of periodic orbits, unstable parts included.

    Attributes
    ----------
    param : str
        ``"omega"`` or the model parameter continued.
    period : int
    p : ndarray, shape (m,)
        Parameter along the branch; ``omega`` (m,) the excitation frequency.
    x : ndarray, shape (m, 2n)
        Initial states (phase 0).
    multipliers : ndarray of complex, shape (m, 2n)
        Floquet multipliers, by decreasing modulus.
    stable : ndarray of bool, shape (m,)
    lam_min, lam_max, nmdc, bmdc, dlc : ndarray, shape (m,)
        The first mesh's (of a gear train: see ``meshes``).
    impact_state : ndarray of int, shape (m,)
        The train's: its most severe mesh (:func:`hbgear.metrics.train_state`).
    label : list of str or None
    meshes : list of list of dict
        Per point, one record per mesh of the model (model order; empty for a model
        without a mesh): :data:`hbgear.metrics.MESH_KEYS` ``lam_min``, ``lam_max``,
        ``impact_state`` (e.g. ``"1*"``), ``nmdc``, ``bmdc``, ``dlc`` (None where not
        computed: ``ShootingOptions(metrics=False)``).  :meth:`mesh_array` gives one
        key as an array.
    nit : ndarray of int, shape (m,)
        Corrector iterations of each point.
    special_points : list of SpecialPoint
        SN, PD, NS and grazing points in branch order.
    children : list of OrbitBranch
        Period-doubled branches started at the PD points (``switch=True``).
    success, status, message, stop_reason
    method : str
    """

    param: str
    period: int
    p: np.ndarray
    omega: np.ndarray
    x: np.ndarray
    multipliers: np.ndarray
    stable: np.ndarray
    lam_min: np.ndarray
    lam_max: np.ndarray
    impact_state: np.ndarray
    label: list
    nmdc: np.ndarray
    bmdc: np.ndarray
    dlc: np.ndarray
    nit: np.ndarray
    special_points: list
    success: bool
    status: int
    message: str
    stop_reason: str
    method: str
    children: list = field(default_factory=list)
    scale: np.ndarray | None = None
    origin: object = None      # the PD SpecialPoint a switched branch starts from
    meshes: list = field(default_factory=list)

    def __len__(self):
        return self.p.size

    def mesh_array(self, key):
        """One key of the per-mesh records as an array of shape (m, meshes): floats (NaN
        for None) for the numbers, str for ``impact_state``."""
        if key not in _metrics.MESH_KEYS:
            raise ValueError(f"key must be one of {_metrics.MESH_KEYS}, got {key!r}")
        rows = [[r[key] for r in pt] for pt in self.meshes]
        if key == "impact_state":
            return np.array(rows, dtype=str).reshape(len(rows), -1)
        return np.array([[np.nan if v is None else v for v in r] for r in rows],
                        dtype=float).reshape(len(rows), -1)

    def all_branches(self):
        """This branch and its descendants, depth first."""
        out = [self]
        for c in self.children:
            out.extend(c.all_branches())
        return out

    def to_dict(self):
        """JSON-ready dict: one list entry per point, special points and child branches."""
        def nums(a):
            return [float(v) if math.isfinite(v) else None for v in np.asarray(a, dtype=float)]
        return dict(
            success=bool(self.success), status=int(self.status), message=self.message,
            stop_reason=self.stop_reason, method=self.method, param=self.param,
            period=int(self.period), p=nums(self.p), omega=nums(self.omega),
            stable=[bool(s) for s in self.stable],
            impact_state=[int(i) for i in self.impact_state], label=list(self.label),
            lam_min=nums(self.lam_min), lam_max=nums(self.lam_max), nmdc=nums(self.nmdc),
            bmdc=nums(self.bmdc), dlc=nums(self.dlc),
            multipliers=[[[float(m.real), float(m.imag)] for m in row] for row in self.multipliers],
            special_points=[special_point_dict(sp) for sp in self.special_points],
            meshes=[[dict(r) for r in pt] for pt in self.meshes],
            branches=[c.to_dict() for c in self.children])


def special_point_dict(sp):
    """JSON-ready dict of a shooting special point."""
    d = dict(kind=sp.kind, p=float(sp.p), index=int(sp.index),
             bracket=[float(b) for b in sp.bracket])
    for key, v in sp.data.items():
        if key in ("eigenvector", "tangent"):
            continue
        if key == "multipliers":
            d[key] = [[float(m.real), float(m.imag)] for m in v]
        elif isinstance(v, (bool, np.bool_)):
            d[key] = bool(v)
        elif isinstance(v, (int, np.integer)):
            d[key] = int(v)
        elif isinstance(v, (float, np.floating)):
            d[key] = float(v) if math.isfinite(v) else None
        elif isinstance(v, str):
            d[key] = v
    return d


class Evaluator:
    """``G, G_X, G_p`` of a :class:`ParameterFamily`, with a small cache of the last
    evaluations (the point hooks read the corrector's last one)."""

    def __init__(self, family):
        self.family = family
        self._cache = []
        self.nfev = 0

    def _lookup(self, x, p, order, state):
        for (xc, pc, oc, v) in reversed(self._cache):
            if pc == p and oc >= order and (v.exact or not state) and np.array_equal(xc, x):
                return v
        return None

    def value(self, x, p, order=2, state=True):
        """The :class:`~hbgear.shooting.periodmap.MapValue` at ``(x, p)`` (``state``: see
        :meth:`~hbgear.shooting.periodmap.PeriodMap.__call__`)."""
        x = np.asarray(x, dtype=float)
        p = float(p)
        v = self._lookup(x, p, order, state)
        if v is None:
            v = self.family.at(p)(x, order, state)
            self.nfev += 1
            self._cache.append((x.copy(), p, order, v))
            del self._cache[:-CACHE]
        return v

    def residual(self, x, p):
        """``(G, G_X, G_p)``; non-finite values when the integration fails."""
        n2 = np.size(x)
        try:
            v = self.value(x, p, 2)
        except IntegrationError:
            nan = np.full(n2, np.nan)
            return nan, np.full((n2, n2), np.nan), nan
        return np.asarray(x) - v.x1, np.eye(n2) - v.monodromy, -v.dphi_dp


@dataclass
class PointData:
    """What is recorded at each branch point."""

    multipliers: np.ndarray
    stable: bool
    lam_min: float
    lam_max: float
    impact_state: int = -1
    label: str | None = None
    nmdc: float = float("nan")
    bmdc: float = float("nan")
    dlc: float = float("nan")
    meshes: list = field(default_factory=list)   # one MESH_KEYS record per mesh


def mesh_extremes(family, x, p, shooting):
    """``(lam_min, lam_max)`` of every mesh of the orbit from ``x`` at ``p``, shape
    (meshes, 2): the Hermite-refined extremes of ``shooting.samples_per_period`` samples
    per period (:func:`hbgear.metrics.extremes`), as the train's metrics measure them."""
    pm = family.at(p)
    flow = pm.flow(0)
    flow.reset(x)
    tau, xs = periodic_samples(flow, x, family.period, shooting.samples_per_period,
                               refine=False)
    n = pm.system.ndof
    return np.array([_metrics.extremes(tau, xs[:, m.dof], xs[:, n + m.dof])
                     for m in pm.system.meshes]).reshape(-1, 2)


def point_data(ev, x, p, shooting, value=None):
    """Multipliers, stability, extremes and (gears) metrics of the orbit at ``(x, p)``;
    ``value``: the map's :class:`~hbgear.shooting.periodmap.MapValue` there with its
    monodromy, when the continuation has it already."""
    fam = ev.family
    mesh = fam.at(p).system.mesh
    # the metrics integrate the orbit again, so the extremes of a looser tangent run will do
    state = not (mesh is not None and shooting.metrics)
    v = value
    if v is None or v.monodromy is None or not (v.exact or not state):
        v = ev.value(x, p, 1, state=state)
    mu = floquet(v.monodromy)
    d = PointData(mu, is_stable(mu, shooting.stability_tol), v.lam_min, v.lam_max)
    system = fam.at(p).system
    mesh = system.mesh
    if mesh is None:
        return d
    if shooting.metrics:
        flow = fam.at(p).flow(0)
        _, _, m = orbit_samples_and_metrics(flow, x, fam.period, shooting.samples_per_period)
        d.lam_min, d.lam_max = m.lam_min, m.lam_max
        d.impact_state, d.label = m.impact, m.label
        d.nmdc, d.bmdc, d.dlc = m.nmdc, m.bmdc, m.dlc
        d.meshes = _metrics.mesh_records(m)
        return d
    first = dict(lam_min=d.lam_min, lam_max=d.lam_max,
                 impact_state=_metrics.impact_state(d.lam_min, mesh.b), nmdc=None, bmdc=None,
                 dlc=None)
    d.meshes = [first]
    if len(system.meshes) > 1:     # the other meshes' extremes from samples of the orbit
        ext = mesh_extremes(fam, x, p, shooting)
        for j, m in enumerate(system.meshes[1:], start=1):
            d.meshes.append(dict(lam_min=float(ext[j, 0]), lam_max=float(ext[j, 1]),
                                 impact_state=_metrics.impact_state(ext[j, 0], m.b),
                                 nmdc=None, bmdc=None, dlc=None))
    state = _metrics.train_state(r["impact_state"] for r in d.meshes)
    d.impact_state, d.label = int(state[0]), _metrics.label(state, fam.period)
    return d


def assemble(family, xs, ps, nits, data, reason, msg, status, method, scale):
    m = len(ps)
    n2 = 2 * family.system.ndof
    mu = np.array([d.multipliers for d in data]).reshape(m, n2) if m else np.zeros((0, n2), complex)
    omega = ps.copy() if family.param == OMEGA else np.full(m, family.omega)
    return OrbitBranch(
        param=family.param, period=family.period, p=np.asarray(ps, float), omega=omega,
        x=np.asarray(xs, float).reshape(m, n2), multipliers=mu,
        stable=np.array([d.stable for d in data], dtype=bool),
        lam_min=np.array([d.lam_min for d in data]), lam_max=np.array([d.lam_max for d in data]),
        impact_state=np.array([d.impact_state for d in data], dtype=int),
        label=[d.label for d in data], nmdc=np.array([d.nmdc for d in data]),
        bmdc=np.array([d.bmdc for d in data]), dlc=np.array([d.dlc for d in data]),
        nit=np.asarray(nits, dtype=int), special_points=[], success=status >= 0, status=status,
        message=msg, stop_reason=reason, method=method, scale=scale,
        meshes=[d.meshes for d in data])


def empty_branch(param, period, msg, method):
    z = np.zeros(0)
    return OrbitBranch(param=param, period=int(period or 0), p=z, omega=z, x=np.zeros((0, 0)),
                       multipliers=np.zeros((0, 0), complex), stable=np.zeros(0, bool), lam_min=z,
                       lam_max=z, impact_state=np.zeros(0, int), label=[], nmdc=z, bmdc=z, dlc=z,
                       nit=np.zeros(0, int), special_points=[], success=False,
                       status=_cont.INITIAL_FAILED, message=msg,
                       stop_reason=_cont.STOP_INITIAL_FAILED, method=method)
