"""The data of a map's page: every cell's values and the orbits of the precomputed cells.

The cells come from the store as they are (:func:`hbgear.maps.load_map`).  The
orbit of a precomputed cell is solved again by shooting
(:func:`hbgear.shooting.periodic_orbit`) at the cell's parameters, started the
way the map found it:

- a ``shooting`` map stores each cell's orbit state at phase 0 and its period,
  so Newton starts there and converges at once;
- a ``harmonic_balance`` map stores no state: the orbit is the attractor that
  a transient from the static equilibrium reaches (one of the cell's ``n``
  stable solutions), and the page says so.

The store keeps no multipliers, so ``max |mu|`` is known at the precomputed
cells only.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..defaults import REPORT_ORBITS
from ..errors import HbgearError
from .cells import choose_cells, locate_cells, parse_cells

ORBIT_SAMPLES = 128       # samples of lam and lam' per excitation period in the page: the
                          # plots are at most ~800 px wide, and a period-32 orbit stays 8k points
DEFAULT_ORBITS = REPORT_ORBITS   # orbits computed besides the requested cells (hbgear.defaults)
MAX_ORBIT_BYTES = 15e6    # the orbits' share of the page (the page stays under ~20 MB)
DIGITS = 6                # significant digits of the numbers in the page


def rounded(values, digits=DIGITS):
    """A list of floats rounded to ``digits`` significant digits, None for NaN and inf."""
    a = np.asarray(values, dtype=float).ravel()
    out = []
    for v in a.tolist():
        out.append(float(f"{v:.{digits}g}") if math.isfinite(v) else None)
    return out


def _curves(sm, extra=None):
    """The continued bifurcation curves of the map, if it has any (``sm.curves``, else
    ``extra``: those of the store's manifest), as ``{kind, x, y}`` polylines.  A curve is a
    dict or an object with ``kind`` and its points under the axes' names (or ``x``, ``y``)."""
    found = getattr(sm, "curves", None) or extra or []
    out = []
    for c in found:
        get = c.get if isinstance(c, dict) else (lambda k, d=None, c=c: getattr(c, k, d))
        xs, ys = get(sm.x_name), get(sm.y_name)
        if xs is None or ys is None:
            xs, ys = get("x"), get("y")
        if xs is None or ys is None:
            continue
        xs, ys = np.ravel(xs), np.ravel(ys)
        if xs.size != ys.size or xs.size < 2:
            continue
        out.append(dict(kind=str(get("kind", "")), x=rounded(xs), y=rounded(ys)))
    return out


def cell_data(sm, curves=None):
    """The map's cells and special points as JSON-ready columns (row-major, ``i * nx + j``)."""
    flat = sm.label.ravel().tolist()
    counts = {lab: flat.count(lab) for lab in sm.labels()}
    labels = sorted(counts, key=lambda lab: (-counts[lab], lab))   # the legend's order
    code = {lab: k for k, lab in enumerate(labels)}
    special = []
    for i, pts in enumerate(sm.special_points):
        for sp in pts:
            special.append(dict(kind=sp["kind"], x=float(sp[sm.x_name]), y=float(sm.y[i]), row=i,
                                period=int(sp.get("period", 0)),
                                bracket=[float(v) for v in sp["bracket"]] if sp.get("bracket")
                                else None))
    return dict(kind="map", method=sm.method, direction=sm.direction,
                x_name=sm.x_name, y_name=sm.y_name, x=[float(v) for v in sm.x],
                y=[float(v) for v in sm.y], nx=int(sm.x.size), ny=int(sm.y.size),
                labels=labels, label_counts=[counts[lab] for lab in labels],
                label=[code[v] for v in flat],
                period=sm.period.ravel().tolist(), impact=sm.impact.ravel().tolist(),
                n=sm.n.ravel().tolist(),
                **{k: rounded(getattr(sm, k)) for k in ("nmdc", "bmdc", "dlc", "lam_min",
                                                         "lam_max")},
                special=special, curves=_curves(sm, curves))


class OrbitSolver:
    """The orbit of one cell of a map, by shooting (:func:`hbgear.shooting.periodic_orbit`)."""

    def __init__(self, sm, model, options):
        self.sm, self.model, self.options = sm, model, options
        self._systems = {}

    def system(self, i, j):
        """The model at cell ``(i, j)`` (one per row when ``x`` is omega) and its omega."""
        sm = self.sm
        values = {sm.x_name: float(sm.x[j]), sm.y_name: float(sm.y[i])}
        omega = values.pop("omega", None)
        if omega is None:
            omega = self.options.omega
        key = tuple(sorted(values.items()))
        if key not in self._systems:
            self._systems[key] = self.model.replace(**values) if values else self.model
        return self._systems[key], float(omega)

    def orbit(self, i, j):
        """The :class:`~hbgear.shooting.OrbitResult` of cell ``(i, j)`` with its samples."""
        from ..shooting import periodic_orbit

        system, omega = self.system(i, j)
        shooting = self.options.cpnf.shooting
        if self.sm.method == "shooting":
            return periodic_orbit(system, omega, period=int(self.sm.period[i, j]),
                                  guess=self.sm.state[i, j], options=shooting, throw=False,
                                  samples=True)
        return periodic_orbit(system, omega, options=shooting, throw=False, samples=True)


def orbit_record(sm, i, j, orbit, system, reasons):
    """The page's record of one orbit: lam and lam' on ``ORBIT_SAMPLES`` per period,
    the multipliers, and the orbit's own label and metrics."""
    P = int(orbit.period)
    T = 2.0 * math.pi / orbit.omega
    tau = np.linspace(0.0, P * T, P * ORBIT_SAMPLES + 1)
    n = system.ndof
    dof = system.mesh.dof if system.mesh is not None else 0
    lam = np.interp(tau, orbit.tau, orbit.x[:, dof])
    dlam = np.interp(tau, orbit.tau, orbit.x[:, n + dof])
    mu = np.asarray(orbit.multipliers)
    return dict(i=int(i), j=int(j), reasons=list(reasons), omega=float(orbit.omega), T=T,
                period=P, samples=ORBIT_SAMPLES, label=orbit.label, stable=bool(orbit.stable),
                lam=rounded(lam), dlam=rounded(dlam),
                mu=[[float(f"{z.real:.6g}"), float(f"{z.imag:.6g}")] for z in mu],
                max_mu=float(np.max(np.abs(mu))) if mu.size else None,
                nmdc=rounded([orbit.nmdc])[0], bmdc=rounded([orbit.bmdc])[0],
                dlc=rounded([orbit.dlc])[0], lam_min=rounded([orbit.lam_min])[0],
                lam_max=rounded([orbit.lam_max])[0], impact=int(orbit.impact_state),
                started="stored state" if sm.method == "shooting" else "transient from rest")


def _record_bytes(P):
    return 2 * (P * ORBIT_SAMPLES + 1) * 10 + 400


def map_data(sm, model, options, *, orbits=DEFAULT_ORBITS, cells=None, curves=None):
    """``(data, info)``: the page data of a map and what computing it cost.

    Parameters
    ----------
    sm : StateMap
    model : System or None
        The model of the map; None writes the cells without orbits.
    options : MapOptions
    orbits : int
        The budget of precomputed cells besides ``cells``.
    cells : str or list of dict, optional
        Cells whose orbits the page must hold (``"omega=1.5,alpha=0.2;..."``).
    curves : list, optional
        Bifurcation curves to draw when ``sm`` has none of its own.
    """
    if isinstance(orbits, bool) or not isinstance(orbits, (int, np.integer)) or orbits < 0:
        raise ValueError(f"orbits must be an integer >= 0, got {orbits!r}")
    user = locate_cells(sm, parse_cells(cells))
    data = cell_data(sm, curves)
    notes = []
    t0 = time.perf_counter()
    records, failed = [], []
    if model is None:
        if user or orbits:
            notes.append("the store's model could not be rebuilt: no orbits")
        chosen = {}
    else:
        chosen = choose_cells(sm, int(orbits), user)
        solver = OrbitSolver(sm, model, options)
        size = 0.0
        data["b"] = float(model.mesh.b) if model.mesh is not None else None
        for (i, j), reasons in chosen.items():
            if sm.method == "shooting" and not (sm.period[i, j] > 0 and
                                                np.all(np.isfinite(sm.state[i, j]))):
                failed.append(dict(i=i, j=j, message=f"the cell is {sm.label[i, j]}: no "
                                                     "periodic orbit"))
                continue
            if size + _record_bytes(max(int(sm.period[i, j]), 1)) > MAX_ORBIT_BYTES and \
                    "requested" not in reasons:
                continue
            try:
                orbit = solver.orbit(i, j)
            except HbgearError as err:     # an integration that failed (IntegrationError)
                failed.append(dict(i=i, j=j, message=f"{type(err).__name__}: {err}"))
                continue
            if not orbit.success or orbit.tau is None:
                failed.append(dict(i=i, j=j, message=orbit.message))
                continue
            system, _ = solver.system(i, j)
            rec = orbit_record(sm, i, j, orbit, system, reasons)
            size += _record_bytes(rec["period"])
            records.append(rec)
    data.setdefault("b", None)
    data["orbits"] = records
    data["failed"] = failed
    if sm.method == "harmonic_balance" and records:
        notes.append("harmonic-balance cells store no state: each orbit shown is the attractor "
                     "a transient from rest reaches, one of the cell's stable solutions")
    data["notes"] = notes
    info = dict(orbits=len(records), failed=len(failed), orbit_seconds=time.perf_counter() - t0)
    return data, info


__all__ = ["DEFAULT_ORBITS", "ORBIT_SAMPLES", "cell_data", "map_data", "orbit_record", "rounded"]
