"""The result of :func:`hbgear.frequency_response`, its file format and ``n/I`` states.

File format (``FRCResult.save(path)``, JSON, UTF-8)::

    {"format": "hbgear-frc", "version": 1,
     "system": str, "method": "df" | "aft", "harmonics": int, "subharmonic": int,
     "dof_names": [str, ...], "b": float | null, "success": bool, "message": str,
     "status": int,                       # hbgear.errors code (may be absent: derived)
     "omega": [m floats], "branch": [m ints], "lam_min": [...], "lam_max": [...],
     "stable": [m bools], "impact_state": [m ints],
     "multipliers": [m lists of [re, im] pairs],
     "X": [m lists of (2H+1) n floats],   # harmonic-major: X.reshape(2H+1, n)[j]
     "special_points": [{"kind": str, "omega": float, "index": int,
                         "bracket": [lo, hi] | null, "data": {...}}],
     "unresolved": [[lo, hi], ...]}       # Omega intervals not covered (may be absent)

``to_csv`` writes one row per point: ``omega, branch, lam_min, lam_max, stable,
impact_state, max_abs_multiplier`` and the fundamental amplitude of every DOF.
"""
from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field

import numpy as np

from ..continuation import SpecialPoint
from ..errors import INCOMPLETE, INITIAL_FAILED, SUCCESS
from ..metrics import GRAZING_TOL, impact_state

UNKNOWN = "unknown"     # n/I label where the curve does not cover Omega (FRCResult.unresolved)
FORMAT = "hbgear-frc"
VERSION = 1


@dataclass
class FRCResult:
    """A frequency-response curve: every branch point, unstable ones included.

    Attributes
    ----------
    omega : ndarray, shape (m,)
        ``Omega`` at each point, in branch order.
    X : ndarray, shape (m, (2H+1) n)
        Full harmonic vectors (harmonic-major, ``[q0, qc1, qs1, ...]``).
    lam_min, lam_max : ndarray, shape (m,)
        Extremes of ``lam`` over the period, from the reconstructed signal.
    stable : ndarray of bool, shape (m,)
    multipliers : ndarray of complex, shape (m, 2n)
        Hill's Floquet multipliers (NaN when stability was not computed).
    impact_state : ndarray of int, shape (m,)
        0, 1 or 2 (no impact, single-sided, double-sided); -1 for models without a mesh.
    branch : ndarray of int, shape (m,)
        0 for the curve continued up from ``lo``; 1 for the points only the
        continuation down from ``hi`` found; 2, 3, ... for the branches seeded inside
        an uncovered interval (both directions from the seed), points not already found.
    mesh_info : tuple of MeshInfo
        The model's meshes, in model order.
    mesh_lam_min, mesh_lam_max : ndarray, shape (m, len(mesh_info)), or None
        The extremes of every mesh's ``lam`` (column 0 is ``lam_min``, ``lam_max``).
        ``impact_state`` is the train's: the most severe mesh's
        (:func:`hbgear.metrics.train_state`); :attr:`meshes` has every mesh's metrics.
    special_points : list of SpecialPoint
        Folds, stability changes (``sn``, ``pd``, ``ns``), grazing and corners.
    unresolved : list of (float, float)
        Omega intervals the curve does not cover (a branch stopped early: unbounded
        growth, a failed step; see :func:`hbgear.frc.frequency_response`).  The states
        there are unknown: :meth:`states_at` says so.
    success, status, message
        ``status`` (:mod:`hbgear.errors`) follows ``success``: ``SUCCESS``, ``INCOMPLETE``
        (part of the range is missing, see ``message``) or ``INITIAL_FAILED`` (no point).
    """

    omega: np.ndarray
    X: np.ndarray
    lam_min: np.ndarray
    lam_max: np.ndarray
    stable: np.ndarray
    multipliers: np.ndarray
    impact_state: np.ndarray
    branch: np.ndarray
    special_points: list = field(default_factory=list)
    method: str = "aft"
    harmonics: int = 1
    subharmonic: int = 1
    dof_names: tuple = ()
    b: float | None = None
    success: bool = True
    message: str = ""
    system_name: str = ""
    verification: dict | None = None   # frequency_response(..., verify="shooting")
    unresolved: list = field(default_factory=list)
    mesh_info: tuple = ()               # the model's meshes (System.meshes)
    mesh_lam_min: np.ndarray | None = None   # (m, meshes): every mesh's extremes
    mesh_lam_max: np.ndarray | None = None
    _meshes: list | None = field(default=None, init=False, repr=False)   # .meshes, cached

    @classmethod
    def empty(cls, model, method, problem, message):
        n = model.ndof
        z = np.zeros(0)
        return cls(z, np.zeros((0, n)), z, z, z.astype(bool), np.zeros((0, 2 * n), complex),
                   z.astype(int), z.astype(int), [], method, dof_names=tuple(model.dof_names),
                   b=model.mesh.b if model.mesh is not None else None, success=False,
                   message=message, system_name=model.name)

    # ------------------------------------------------------------ derived data
    @property
    def status(self):
        """``SUCCESS``, ``INCOMPLETE`` (a partial curve) or ``INITIAL_FAILED`` (no point)."""
        if self.success:
            return SUCCESS
        return INITIAL_FAILED if self.omega.size == 0 else INCOMPLETE

    @property
    def n(self):
        return len(self.dof_names)

    def harmonic_amplitudes(self):
        """Amplitudes ``sqrt(c_k^2 + s_k^2)`` of harmonics ``k = 1..H`` of ``Omega/nu``.

        Returns
        -------
        ndarray, shape (m, H, n)
        """
        m, n = self.omega.size, self.n
        Q = self.X.reshape(m, -1, n)
        c, s = Q[:, 1::2], Q[:, 2::2]
        return np.sqrt(c ** 2 + s ** 2)

    @property
    def amplitude(self):
        """Amplitude of the response at the excitation frequency ``Omega``, per DOF, shape (m, n)."""
        return self.harmonic_amplitudes()[:, self.subharmonic - 1]

    @property
    def meshes(self):
        """One record per mesh (model order): ``{lam_min, lam_max, impact_state, nmdc, bmdc,
        dlc}``, each a list over the points (``impact_state`` as in
        :func:`hbgear.metrics.impact_state`, e.g. ``"1*"``).

        The duty coefficients and the load come from the reconstructed signal of each
        point (:data:`MESH_SAMPLES` samples per period of ``Omega / nu``), computed on
        first use.
        """
        if self._meshes is None:
            self._meshes = _mesh_records(self)
        return self._meshes

    @property
    def folds(self):
        return [s for s in self.special_points if s.kind == "fold"]

    def state_at(self, omega, tol=0.0):
        """``n/I`` at one ``Omega``: the stable solutions there and their impact states.

        Every branch segment whose end points bracket ``omega`` contributes one
        solution if it is stable there: both ends stable, or, across a change of
        stability, ``omega`` on the stable side of the crossing of ``max |mu| = 1``
        interpolated linearly between the ends.  Its impact state comes from
        ``lam_min`` interpolated linearly.

        Returns
        -------
        label : str
            e.g. ``"1/0"``, ``"2/1-0"`` (states in decreasing order), ``"0/-"`` if none,
            :data:`UNKNOWN` inside an interval of :attr:`unresolved`.
        states : list of int, or None where unknown
        """
        if any(a <= omega <= c for a, c in self.unresolved):
            return UNKNOWN, None
        states = []
        w = self.omega
        for i in range(w.size - 1):
            if self.branch[i] != self.branch[i + 1]:
                continue
            a, c = w[i], w[i + 1]
            if not (min(a, c) - tol <= omega <= max(a, c) + tol) or a == c:
                continue
            if omega == c and i + 2 < w.size and self.branch[i + 2] == self.branch[i]:
                continue    # a node shared with the next interval counts once, there
            t = (omega - a) / (c - a)
            if not _stable_at(self.stable, self.multipliers, i, t):
                continue
            states.append(int(_train_states(self, np.array([i]), np.array([t]))[0]))
        if not states:
            return "0/-", []
        states.sort(reverse=True)
        if self.b is None:          # no backlash, no impact state
            return f"{len(states)}/-", states
        return f"{len(states)}/" + "-".join(str(s) for s in states), states

    def states_at(self, omegas, tol=0.0):
        """:meth:`state_at` at many ``Omega`` at once (the same rules, vectorised).

        A state map row asks for 501 cells; the scalar loop over the segments costs
        about 0.15 ms per cell, this about 5 us.

        Parameters
        ----------
        omegas : array_like, shape (k,)
        tol : float

        Returns
        -------
        labels : list of str, length k
        states : list, length k
            The impact states of the stable solutions at each ``Omega``, decreasing
            (a list of int), or None inside an interval of :attr:`unresolved`.
        """
        q = np.asarray(omegas, dtype=float).ravel()
        per = _segment_states(self, q, tol)
        for a, c in self.unresolved:
            for k in np.flatnonzero((q >= a) & (q <= c)):
                per[k] = None
        labels = []
        cache = {}
        for states in per:
            if states is None:
                labels.append(UNKNOWN)
                continue
            key = tuple(states)
            if key not in cache:
                if not states:
                    cache[key] = "0/-"
                elif self.b is None:
                    cache[key] = f"{len(states)}/-"
                else:
                    cache[key] = f"{len(states)}/" + "-".join(str(s) for s in states)
            labels.append(cache[key])
        return labels, per

    # ------------------------------------------------------------ files
    def to_dict(self):
        return {
            "format": FORMAT, "version": VERSION, "system": self.system_name,
            "method": self.method, "harmonics": int(self.harmonics),
            "subharmonic": int(self.subharmonic), "dof_names": list(self.dof_names),
            "b": self.b, "success": bool(self.success), "message": self.message,
            "status": int(self.status), "omega": self.omega.tolist(), "branch": self.branch.tolist(),
            "lam_min": self.lam_min.tolist(), "lam_max": self.lam_max.tolist(),
            "stable": [bool(v) for v in self.stable],
            "impact_state": [int(v) for v in self.impact_state],
            "multipliers": [[[float(z.real), float(z.imag)] for z in row] for row in self.multipliers],
            "X": self.X.tolist(),
            "special_points": [_sp_dict(s) for s in self.special_points],
            "unresolved": [[float(a), float(c)] for a, c in self.unresolved],
            "meshes": self.meshes,
        }

    def save(self, path):
        """Write the JSON file format of this module's docstring."""
        with open(path, "w") as fh:
            json.dump(self.to_dict(), fh)
        return path

    @classmethod
    def load(cls, path):
        with open(path) as fh:
            d = json.load(fh)
        if d.get("format") != FORMAT:
            raise ValueError(f"{path} is not an hbgear FRC file (format {d.get('format')!r})")
        mult = np.array([[complex(re, im) for re, im in row] for row in d["multipliers"]])
        sps = [SpecialPoint(kind=s["kind"], p=s["omega"], index=s["index"], x=None,
                            bracket=tuple(s["bracket"]) if s["bracket"] else None,
                            data=s.get("data") or {}) for s in d["special_points"]]
        out = cls(np.array(d["omega"]), np.array(d["X"]), np.array(d["lam_min"]),
                  np.array(d["lam_max"]), np.array(d["stable"], dtype=bool), mult,
                  np.array(d["impact_state"], dtype=int), np.array(d["branch"], dtype=int),
                  sps, d["method"], d["harmonics"], d["subharmonic"], tuple(d["dof_names"]),
                  d["b"], d["success"], d["message"], d["system"])
        out.unresolved = [tuple(v) for v in d.get("unresolved", [])]
        out._meshes = d.get("meshes", [])
        return out

    def to_csv(self, path):
        amp = self.amplitude
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["omega", "branch", "lam_min", "lam_max", "stable", "impact_state",
                        "max_abs_multiplier"] + [f"amp_{d}" for d in self.dof_names])
            for i in range(self.omega.size):
                mu = np.abs(self.multipliers[i])
                w.writerow([repr(float(self.omega[i])), int(self.branch[i]),
                            repr(float(self.lam_min[i])), repr(float(self.lam_max[i])),
                            int(self.stable[i]), int(self.impact_state[i]),
                            repr(float(np.max(mu))) if np.all(np.isfinite(mu)) else "nan"]
                           + [repr(float(a)) for a in amp[i]])
        return path

    def to_json_summary(self):
        """The CLI's JSON object: lists per point plus the special points."""
        return {"success": bool(self.success), "status": int(self.status),
                "message": self.message, "method": self.method,
                "omega": self.omega.tolist(), "lam_min": self.lam_min.tolist(),
                "lam_max": self.lam_max.tolist(), "stable": [bool(v) for v in self.stable],
                "impact_state": [int(v) for v in self.impact_state],
                "branch": self.branch.tolist(), "meshes": self.meshes,
                "special_points": [{"kind": s.kind, "omega": float(s.p)} for s in self.special_points]}

    def plot(self, ax=None, **kwargs):
        from ..plots import frc as _frc
        return _frc(self, ax=ax, **kwargs)


def _sp_dict(s):
    data = {}
    for k, v in (s.data or {}).items():
        data[k] = v.tolist() if isinstance(v, np.ndarray) else v
    return {"kind": s.kind, "omega": float(s.p), "index": int(s.index),
            "bracket": [float(v) for v in s.bracket] if s.bracket is not None else None,
            "data": data}


def _stable_at(stable, multipliers, i, t):
    """Stability at fraction ``t`` of segment ``i`` (see :meth:`FRCResult.state_at`)."""
    if stable[i] and stable[i + 1]:
        return True
    if not stable[i] and not stable[i + 1]:
        return False
    r0 = float(np.max(np.abs(multipliers[i]))) - 1.0
    r1 = float(np.max(np.abs(multipliers[i + 1]))) - 1.0
    if not (np.isfinite(r0) and np.isfinite(r1)) or r0 == r1:
        return False
    t_cross = r0 / (r0 - r1)                 # where max |mu| = 1 on the segment
    return t <= t_cross if stable[i] else t >= t_cross


def _impact_states(lam_min, b):
    """:func:`hbgear.metrics.impact_state` of many minima as ints (grazing ``0*``/``1*``
    count as 0 and 1, as in :meth:`FRCResult.state_at`)."""
    m = np.asarray(lam_min, dtype=float)
    if not np.all(np.isfinite(m)):
        raise ValueError(f"lam_min must be finite, got {m[~np.isfinite(m)][:3].tolist()}")
    eps = GRAZING_TOL * b
    s = np.where(m > b, 0, np.where(m > -b, 1, 2))
    s = np.where(np.abs(m + b) <= eps, 1, s)
    return np.where(np.abs(m - b) <= eps, 0, s)


def _segment_states(res, q, tol):
    """Per query ``Omega`` (shape (k,)) the sorted (decreasing) impact states of the stable
    segments that bracket it, by the rules of :meth:`FRCResult.state_at`."""
    out = [[] for _ in range(q.size)]
    w, br = res.omega, res.branch
    m = w.size
    if m < 2 or q.size == 0:
        return out
    i = np.flatnonzero((br[:-1] == br[1:]) & (w[:-1] != w[1:]))
    if i.size == 0:
        return out
    a, c = w[i], w[i + 1]
    order = np.argsort(q, kind="stable")
    qs = q[order]
    j0 = np.searchsorted(qs, np.minimum(a, c) - tol, side="left")
    j1 = np.searchsorted(qs, np.maximum(a, c) + tol, side="right")
    counts = np.maximum(j1 - j0, 0)
    total = int(counts.sum())
    if total == 0:
        return out
    seg = np.repeat(np.arange(i.size), counts)
    start = np.cumsum(counts) - counts
    pos = j0[seg] + (np.arange(total) - start[seg])
    qi, om = order[pos], qs[pos]
    s = i[seg]
    shared = (s + 2 < m) & (br[np.minimum(s + 2, m - 1)] == br[s])
    keep = ~((om == w[s + 1]) & shared)        # a node shared with the next interval counts there
    t = (om - w[s]) / (w[s + 1] - w[s])
    st0, st1 = res.stable[s], res.stable[s + 1]
    with np.errstate(all="ignore"):
        rad = np.max(np.abs(res.multipliers), axis=1) - 1.0 if res.multipliers.size else \
            np.full(m, np.nan)
        r0, r1 = rad[s], rad[s + 1]
        t_cross = r0 / (r0 - r1)
    mixed = st0 != st1
    ok_cross = np.isfinite(r0) & np.isfinite(r1) & (r0 != r1)
    stable_mixed = ok_cross & np.where(st0, t <= t_cross, t >= t_cross)
    stable = np.where(mixed, stable_mixed, st0 & st1) & keep
    if not stable.any():
        return out
    qi, s, t = qi[stable], s[stable], t[stable]
    states = _train_states(res, s, t)
    for k in np.lexsort((-states, qi)):
        out[int(qi[k])].append(int(states[k]))
    return out


def _train_states(res, s, t):
    """The impact states (ints) at fraction ``t`` of the segments ``s`` (arrays), from
    ``lam_min`` interpolated linearly: of the train's most severe mesh when ``res`` has
    several (:func:`hbgear.metrics.train_state`), -1 without a backlash."""
    if res.b is None:
        return np.full(np.size(s), -1)
    cols = [(res.lam_min, res.b)]
    if res.mesh_lam_min is not None and len(res.mesh_info) > 1:
        cols = [(res.mesh_lam_min[:, j], mesh.b) for j, mesh in enumerate(res.mesh_info)]
    out = None
    for lam, b in cols:
        lm = lam[s] + t * (lam[s + 1] - lam[s])
        st = _impact_states(lm, b)
        out = st if out is None else np.maximum(out, st)
    return out


# Samples per period of Omega / nu of the reconstructed signals behind FRCResult.meshes:
# the Hermite interpolant of a signal with H harmonics errs by ~(pi H / N)^4 of it,
# 1e-5 for H = 15 at N = 512.
MESH_SAMPLES = 512


def _mesh_records(res):
    """The per-mesh records of :attr:`FRCResult.meshes` (empty without the model's meshes)."""
    from ..metrics import periodic_metrics_rows
    if not res.mesh_info or res.omega.size == 0:
        return []
    m, n, H, nu = res.omega.size, res.n, int(res.harmonics), int(res.subharmonic)
    Q = res.X.reshape(m, 2 * H + 1, n)
    theta = 2 * np.pi * np.arange(MESH_SAMPLES + 1) / MESH_SAMPLES
    # the harmonic-major basis [1, cos(theta), sin(theta), cos(2 theta), ...] and its derivative
    k = np.arange(1, H + 1)
    c, s = np.cos(np.outer(theta, k)), np.sin(np.outer(theta, k))
    B = np.ones((theta.size, 2 * H + 1))
    dB = np.zeros((theta.size, 2 * H + 1))
    B[:, 1::2], B[:, 2::2] = c, s
    dB[:, 1::2], dB[:, 2::2] = -k * s, k * c
    lo = res.mesh_lam_min if res.mesh_lam_min is not None else res.lam_min[:, None]
    hi = res.mesh_lam_max if res.mesh_lam_max is not None else res.lam_max[:, None]
    omega = np.asarray(res.omega, dtype=float)
    w = omega / nu
    tau = theta[None, :] / w[:, None]
    out = []
    for j, mesh in enumerate(res.mesh_info):
        lam, dlam = np.empty(tau.shape), np.empty(tau.shape)
        for i in range(m):
            lam[i] = B @ Q[i, :, mesh.dof]
            dlam[i] = w[i] * (dB @ Q[i, :, mesh.dof])
        pms = periodic_metrics_rows(tau, lam, dlam, b=mesh.b, f_m=mesh.f_m, xi_h=mesh.xi_h,
                                    k=mesh.stiffness(tau, omega[:, None]), period=nu,
                                    extremes=np.column_stack([lo[:, j], hi[:, j]]))  # the series' own
        out.append({"lam_min": [float(v) for v in lo[:, j]],
                    "lam_max": [float(v) for v in hi[:, j]],
                    "impact_state": [impact_state(float(v), mesh.b) for v in lo[:, j]],
                    "nmdc": [pm.nmdc for pm in pms], "bmdc": [pm.bmdc for pm in pms],
                    "dlc": [pm.dlc for pm in pms]})
    return out
