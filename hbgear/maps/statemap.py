"""State maps on a parameter plane: ``I/P`` cell maps (CPNF) and ``n/I`` planes (HB).

:func:`state_map` splits the plane into rows (one value of the second
parameter ``y`` each), runs every row as an independent task
(:func:`hbgear.maps.rows.compute_row`) through any
:class:`concurrent.futures.Executor`, writes each finished row to the store
at once, and assembles a :class:`StateMap` of shape ``(ny, nx)``.
The cell methods are described in :mod:`hbgear.maps.rows`.
"""
from __future__ import annotations

import concurrent.futures as cf
import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import SUCCESS
from .options import check_plane, method_name
from .rows import MESH_FIELDS, RowTask, compute_row
from .store import RowStore, manifest

CELL_FIELDS = ("label", "period", "impact", "n", "nmdc", "bmdc", "dlc", "lam_min", "lam_max",
               "state")


@dataclass
class StateMap:
    """A map of states on the plane ``(x, y)``.

    Attributes
    ----------
    x_name, y_name : str
    x : ndarray, shape (nx,)
    y : ndarray, shape (ny,)
    method : {"shooting", "harmonic_balance"}
        How the cells were computed (a map stored under the old names ``"cpnf"``
        and ``"hb"`` loads with the new ones).
    direction : {"up", "down"}
    label : ndarray of str, shape (ny, nx)
        ``I/P`` (e.g. ``"1/1"``, ``"0*/2"`` at grazing), ``QP``, ``C``, ``P``
        (periodic above ``pmax``) for ``shooting``; ``n/I`` (e.g. ``"2/1-0"``)
        for ``harmonic_balance``.
    period : ndarray of int, shape (ny, nx)
        ``P`` (0 for QP, C and cells with no stable solution).
    impact : ndarray of int, shape (ny, nx)
        Impact state ``I`` (-1 when none; for ``harmonic_balance`` the largest of the cell's).
    n : ndarray of int, shape (ny, nx)
        Stable solutions found at the cell (``shooting``: 1 or 0).
    nmdc, bmdc, dlc, lam_min, lam_max : ndarray, shape (ny, nx)
        Duty and load metrics of the cell's orbit (NaN for QP/C and for
        ``harmonic_balance``); of the first mesh for a gear train (``impact`` and
        ``label`` are the train's).
    meshes : list of dict
        Per mesh of the model (model order), a dict of ndarrays of shape (ny, nx):
        ``lam_min``, ``lam_max``, ``impact`` (int, -1 when none), ``impact_state``
        (str such as ``"1*"``, ``""`` when none), ``nmdc``, ``bmdc``, ``dlc``
        (:data:`hbgear.maps.rows.MESH_FIELDS`; NaN where the cell has no periodic orbit,
        and for ``harmonic_balance``).  Empty for a map stored before the per-mesh
        fields; :meth:`mesh_field` reads them with the first mesh's fallback.
    state : ndarray, shape (ny, nx, 2n)
        The orbit's state ``[q, q']`` at phase 0 (NaN when none).
    special_points : list of list of dict
        Per row, the bifurcation points in the row's range:
        ``{"kind", x_name: position, "period"}``, and for ``shooting`` the
        ``"bracket"`` of the two cells they lie between.
    counts : dict of ndarray, shape (ny,)
        Per row work counters (``shooting``: steps, tracks, switches, transients,
        lyapunov).
    seconds : ndarray, shape (ny,)
        Wall time of each row (where it was computed).
    curves : list of dict
        The boundary curves continued from the located bifurcations
        (``state_map(..., curves=True)``; :mod:`hbgear.maps.curves`).
    recomputed_rows : list of int
        The rows a resume found damaged in the store (a checksum mismatch, or a
        file that does not load) and computed again; ``message`` names them.
    success, status, message
        Every cell of the plane was computed (``status`` ``SUCCESS``; a cell whose
        state could not be classified carries its own label, e.g. ``"-"``).
    """

    x_name: str
    x: np.ndarray
    y_name: str
    y: np.ndarray
    method: str
    direction: str
    label: np.ndarray
    period: np.ndarray
    impact: np.ndarray
    n: np.ndarray
    nmdc: np.ndarray
    bmdc: np.ndarray
    dlc: np.ndarray
    lam_min: np.ndarray
    lam_max: np.ndarray
    state: np.ndarray
    special_points: list = field(default_factory=list)
    counts: dict = field(default_factory=dict)
    seconds: np.ndarray | None = None
    success: bool = True
    status: int = SUCCESS
    message: str = ""
    recomputed_rows: list = field(default_factory=list)
    curves: list = field(default_factory=list)
    meshes: list = field(default_factory=list)

    @property
    def shape(self):
        return self.label.shape

    def mesh_field(self, name, mesh=0):
        """The ``(ny, nx)`` array of one per-mesh field (:attr:`meshes`) of mesh ``mesh``.

        A map without per-mesh fields (stored before them) gives the first mesh's
        ``lam_min``, ``lam_max``, ``nmdc``, ``bmdc``, ``dlc`` from the map's own arrays
        and raises ValueError otherwise.
        """
        if name not in MESH_FIELDS:
            raise ValueError(f"name must be one of {MESH_FIELDS}, got {name!r}")
        if isinstance(mesh, bool) or not isinstance(mesh, (int, np.integer)) or mesh < 0:
            raise ValueError(f"mesh must be an integer >= 0, got {mesh!r}")
        if self.meshes:
            if mesh >= len(self.meshes):
                raise ValueError(f"mesh must be < {len(self.meshes)} (the model's meshes), "
                                 f"got {mesh!r}")
            return self.meshes[mesh][name]
        if mesh == 0 and name in ("lam_min", "lam_max", "nmdc", "bmdc", "dlc"):
            return getattr(self, name)
        raise ValueError(f"this map has no per-mesh fields (stored before them): mesh={mesh!r}, "
                         f"field {name!r} -- compute it again")

    def labels(self):
        """The distinct labels present, sorted."""
        return sorted(set(self.label.ravel().tolist()))

    def to_json_cells(self):
        """The cells as JSON-ready dicts (``hbgear map --json``): ``omega`` (the x
        axis), the second parameter, ``label``, ``period``, ``impact_state``,
        ``nmdc``, ``bmdc``, ``dlc`` (None for NaN), ``meshes`` (one record per mesh,
        :data:`hbgear.metrics.MESH_KEYS`: ``lam_min``, ``lam_max``, ``impact_state`` as
        ``"1*"``, ``nmdc``, ``bmdc``, ``dlc``, None where absent; empty for a map stored
        before the per-mesh fields); ``harmonic_balance`` cells add ``n``."""
        def num(v):
            v = float(v)
            return v if math.isfinite(v) else None

        def record(m, i, j):
            r = {key: num(m[key][i, j]) for key in ("lam_min", "lam_max", "nmdc", "bmdc", "dlc")}
            r["impact_state"] = str(m["impact_state"][i, j]) or None
            return {key: r[key] for key in ("lam_min", "lam_max", "impact_state", "nmdc",
                                            "bmdc", "dlc")}
        cells = []
        for i, yv in enumerate(self.y):
            for j, xv in enumerate(self.x):
                d = {self.x_name: float(xv), self.y_name: float(yv),
                     "label": str(self.label[i, j]), "period": int(self.period[i, j]),
                     "impact_state": int(self.impact[i, j]), "nmdc": num(self.nmdc[i, j]),
                     "bmdc": num(self.bmdc[i, j]), "dlc": num(self.dlc[i, j])}
                d["meshes"] = [record(m, i, j) for m in self.meshes]
                if self.method == "harmonic_balance":
                    d["n"] = int(self.n[i, j])
                cells.append(d)
        return cells


def _assemble(xname, xg, yname, yg, method, direction, rows):
    ny = yg.size
    out = {}
    for key in CELL_FIELDS:
        out[key] = np.stack([rows[i][key] for i in range(ny)])
    out["label"] = out["label"].astype(object)
    meshes = []
    if all("mesh_impact" in rows[i] for i in range(ny)):   # not in a store written before them
        per = {key: np.stack([rows[i]["mesh_" + key] for i in range(ny)]) for key in MESH_FIELDS}
        meshes = [{key: per[key][:, :, k] for key in MESH_FIELDS}
                  for k in range(per["impact"].shape[2])]
    special = []
    for i in range(ny):
        r = rows[i]
        brackets = r.get("sp_bracket")
        sp_mesh = r.get("sp_mesh")
        pts = []
        for m, (k, p, q) in enumerate(zip(r["sp_kind"], r["sp_p"], r["sp_period"])):
            d = {"kind": str(k), xname: float(p), "period": int(q)}
            if brackets is not None and len(brackets) > m:
                d["bracket"] = [float(brackets[m][0]), float(brackets[m][1])]
            if len(meshes) > 1 and sp_mesh is not None and len(sp_mesh) > m and sp_mesh[m] >= 0:
                d["mesh"] = int(sp_mesh[m])     # the mesh of a train's grazing point
            pts.append(d)
        special.append(pts)
    counts = {}
    for key in rows[0]:
        if key.startswith("n_"):
            counts[key[2:]] = np.array([int(rows[i][key]) for i in range(ny)])
    seconds = np.array([float(rows[i]["seconds"]) for i in range(ny)])
    return StateMap(xname, np.array(xg), yname, np.array(yg), method, direction,
                    special_points=special, counts=counts, seconds=seconds, meshes=meshes,
                    **out)


class _Serial:
    """In-process execution with the Executor interface (``workers=1``)."""

    def submit(self, fn, *args):
        f = cf.Future()
        try:
            f.set_result(fn(*args))
        except BaseException as err:   # noqa: BLE001 -- re-raised by result()
            f.set_exception(err)
        return f


def _as_executor(executor, workers):
    """``(executor, owned)``: a concurrent.futures-like executor and whether we shut it down."""
    if executor is not None:
        if not isinstance(executor, cf.Executor) and hasattr(executor, "get_executor"):
            return executor.get_executor(), False   # a dask.distributed Client
        if not hasattr(executor, "submit"):
            raise ValueError(f"executor must have a submit method (an Executor), got {executor!r}")
        return executor, False
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    if workers == 1:
        return _Serial(), False
    return cf.ProcessPoolExecutor(int(workers)), True


def _finished(futures):
    """Yield the futures as they finish (concurrent.futures ones), else in order."""
    if all(isinstance(f, cf.Future) for f in futures):
        yield from cf.as_completed(futures)
    else:
        yield from futures


def state_map(model, x=("omega", None), y=("alpha", None), *, method="shooting", direction="up",
              executor=None, workers=1, store=None, resume=False, overwrite=False,
              options=None, force=False, progress=None, curves=False):
    """The state of every cell of the plane ``x`` by ``y``.

    Parameters
    ----------
    model : System
        A model built from parameters (:func:`hbgear.preset`); each row is
        rebuilt from ``model.builder`` and ``model.params`` with ``y`` set.
    x, y : (str, array_like)
        ``(name, grid)``: ``name`` is ``"omega"`` or a field of ``model.params``,
        ``grid`` strictly increasing. ``method="harmonic_balance"`` needs ``x`` = omega.
    method : {"shooting", "harmonic_balance"}
        ``"shooting"``: the ``I/P`` cell mapping, each cell one CPNF step along the
        stable orbit; ``"harmonic_balance"``: the ``n/I`` labels from one AFT
        frequency response per row (:mod:`hbgear.maps.rows`). The old names
        ``"cpnf"`` and ``"hb"`` are aliases of these two.
    direction : {"up", "down", "both"}
        Sweep direction of the ``shooting`` rows (which attractor a cell reports
        where several coexist); ``"both"`` sweeps each row both ways and
        labels a cell with coexisting attractors ``"up|down"``.
    executor : Executor, optional
        Anything with ``submit(fn, *args) -> future``; a
        ``dask.distributed.Client`` is used through ``client.get_executor()``.
    workers : int
        Without ``executor``: a process pool of this size (1: in-process).
    store : str or os.PathLike, optional
        Directory receiving every finished row at once (:mod:`hbgear.maps.store`).
    resume : bool
        Compute only the rows missing from ``store`` (same plane, model and
        options).  Every stored row is verified first (its SHA-256 against the
        manifest, and that it loads); damaged ones are computed again and
        listed in ``recomputed_rows`` and ``message``.
    overwrite : bool
        Discard the rows of an existing ``store``.
    options : MapOptions, optional
    force : bool
        Allow more than ``MAX_CELLS`` cells.
    progress : callable, optional
        Called as ``progress(done, total)`` after each row.
    curves : bool
        Continue every bifurcation located between cells across the plane
        (:func:`hbgear.maps.curves.map_curves`, by shooting for ``shooting`` maps and
        by HB for ``harmonic_balance`` ones), merge the duplicates, and keep the curves
        in ``StateMap.curves`` and the store.

    Returns
    -------
    StateMap

    Raises
    ------
    ValueError
        Bad grids or names, too many cells, an existing store without
        ``resume``/``overwrite``, or a store made for another map.
    """
    method = method_name(method)
    xname, xg, yname, yg, opts = check_plane(model, x, y, method, direction, options, force)
    if curves and xname != "omega":
        raise ValueError(f"curves=True needs omega as the x axis, got x = {xname!r}")
    if (resume or overwrite) and store is None:
        raise ValueError("resume and overwrite need a store, got store=None")
    tasks = [RowTask(model.builder, model.params, xname, tuple(float(v) for v in xg), yname,
                     float(yv), method, direction, opts, i) for i, yv in enumerate(yg)]
    st = None
    if store is not None:
        st = RowStore(store, manifest(tasks[0], xg, yg), resume=resume, overwrite=overwrite)
    rows = {}
    todo = []
    damaged = {}
    for t in tasks:
        if st is not None and resume:
            row, problem = st.check(t.index)
            if row is not None:
                rows[t.index] = row
                continue
            if problem != "missing":
                damaged[t.index] = problem
        todo.append(t)
    done = len(rows)
    if progress is not None:
        progress(done, len(tasks))
    if todo:
        ex, owned = _as_executor(executor, workers)
        try:
            futures = {}
            for t in todo:
                futures[ex.submit(compute_row, t)] = t.index
            for f in _finished(list(futures)):
                i = futures[f]
                row = f.result()
                if st is not None:
                    st.write(i, row)
                    row = st.read(i)     # what a resume reads back: identical maps
                rows[i] = row
                done += 1
                if progress is not None:
                    progress(done, len(tasks))
        finally:
            if owned:
                ex.shutdown(cancel_futures=True)
    sm = _assemble(xname, xg, yname, yg, method, direction, rows)
    sm.recomputed_rows = sorted(damaged)
    if damaged:
        sm.message = damaged_rows_message(st, damaged)
    if curves:
        from .curves import map_curves
        sm.curves = map_curves(model, sm, method="hb" if method == "harmonic_balance" else "shooting",
                               harmonics=opts.harmonics, shooting=opts.cpnf.shooting)
        if st is not None:
            st.write_curves(sm.curves)
    return sm


def damaged_rows_message(st, damaged):
    """The message of a resume that recomputed the damaged rows ``{index: problem}``."""
    parts = [f"row {i} ({os.path.basename(st.row_path(i))}: {damaged[i]})" for i in sorted(damaged)]
    return f"recomputed {len(damaged)} damaged row(s) of store {st.path!r}: " + "; ".join(parts)


def load_map(store):
    """The :class:`StateMap` of a complete store (ValueError if rows are missing)."""
    from .store import read_manifest
    m = read_manifest(store)
    (xname, xv), (yname, yv) = m["x"], m["y"]
    ny = len(yv)
    st = RowStore.__new__(RowStore)
    st.path = str(store)
    st.checksums = {str(k): str(v) for k, v in (m.get("checksums") or {}).items()}
    rows, bad = {}, {}
    for i in range(ny):
        rows[i], problem = st.check(i)
        if problem is not None:
            bad[i] = problem
    missing = [i for i, p in bad.items() if p == "missing"]
    if missing:
        raise ValueError(f"store {store!r} misses rows {missing}: resume it")
    if bad:
        raise ValueError(f"store {store!r} has damaged rows: "
                         + "; ".join(f"row {i}: {p}" for i, p in sorted(bad.items()))
                         + " -- resume it to recompute them")
    sm = _assemble(xname, np.array(xv), yname, np.array(yv), method_name(m["method"]),
                   m["direction"], rows)
    sm.curves, problem = st.read_curves()
    if problem is not None:
        raise ValueError(f"store {store!r}: {problem} -- compute the map again with curves=True")
    return sm


__all__ = ["StateMap", "load_map", "state_map"]
