"""One row of a state map: every cell at one value of the second parameter.

A row is an independent task (:func:`compute_row`): a picklable
:class:`RowTask` in, a dict of arrays out, so any
:class:`concurrent.futures.Executor` (a process pool, a dask client) runs it.

``shooting`` rows (alias ``cpnf``; the cell mapping of the ``I/P`` maps)
    One continuation step per cell along a stable orbit, seeded by transients
    where it is lost, PD switching, Lyapunov QP/C labels
    (:mod:`hbgear.maps.cells`).  ``direction="both"`` sweeps the row up and
    down; where the two sweeps land on different attractors the cell's label
    is ``"up|down"`` (e.g. ``"0/1|1/1"``) and its metrics are the up sweep's.
``harmonic_balance`` rows (alias ``hb``; the harmonic-balance ``n/I`` planes)
    One frequency response (AFT) over the row; each cell's ``n/I`` label is
    :meth:`~hbgear.frc.FRCResult.states_at` (all cells at once).  Cells in an
    Omega interval the curve does not cover (``FRCResult.unresolved``: a branch that
    stopped early, e.g. climbing an asymptote) are labelled ``"unknown"`` with ``n = -1``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .._backend import compile_now
from ..frc import frequency_response
from .cells import sweep_row
from .options import OMEGA, method_name

LABEL_WIDTH = 24         # characters of a stored label ("2/1-0", "1*/2", "QP")
NAN = float("nan")
FAILED = "failed"          # label of a cell whose integrations all failed
# per-mesh cell fields, stored as "mesh_" + name with shape (nx, meshes)
MESH_FIELDS = ("lam_min", "lam_max", "impact", "impact_state", "nmdc", "bmdc", "dlc")
STATE_WIDTH = 2            # characters of a stored impact state ("1*")


@dataclass(frozen=True)
class RowTask:
    """Everything one row needs, picklable (a module-level builder and a parameters dataclass).

    Attributes
    ----------
    builder : callable
        ``builder(params) -> System`` (``System.builder``, e.g. ``gear_system``).
    params : dataclass
        The model's parameters (``System.params``).
    xname : str
    xgrid : tuple of float
    yname : str
    y : float
        The row's value of the second parameter.
    method : {"shooting", "harmonic_balance"} (or the aliases "cpnf", "hb")
    direction : {"up", "down"}
    options : MapOptions
    index : int
        Row number (for the store).
    """

    builder: object
    params: object
    xname: str
    xgrid: tuple
    yname: str
    y: float
    method: str
    direction: str
    options: object
    index: int = 0

    def values(self, xv):
        return {self.xname: float(xv), self.yname: float(self.y)}

    def omega(self, xv):
        return self.values(xv).get(OMEGA, self.options.omega)

    def system(self, xv=None):
        """The model at the row (``xv`` None) or at one cell.  The row's model is built
        once and kept (with ``x = "omega"`` every cell shares it)."""
        if xv is None or self.xname == OMEGA:
            cached = self.__dict__.get("_row_system")
            if cached is None:
                over = {k: v for k, v in self.values(0.0).items() if k not in (OMEGA, self.xname)}
                cached = self.builder(self.params.replace(**over))
                object.__setattr__(self, "_row_system", cached)
            return cached
        over = {k: v for k, v in self.values(xv).items() if k != OMEGA}
        return self.builder(self.params.replace(**over))

    def __getstate__(self):       # the cached model is rebuilt where the task runs
        return {k: v for k, v in self.__dict__.items() if k != "_row_system"}

    def __setstate__(self, state):
        self.__dict__.update(state)


def _empty_row(nx, n2, nm=1):
    row = dict(label=np.full(nx, "", dtype=f"<U{LABEL_WIDTH}"), period=np.zeros(nx, int),
               impact=np.full(nx, -1, int), n=np.zeros(nx, int),
               nmdc=np.full(nx, NAN), bmdc=np.full(nx, NAN), dlc=np.full(nx, NAN),
               lam_min=np.full(nx, NAN), lam_max=np.full(nx, NAN),
               state=np.full((nx, n2), NAN))
    for key in MESH_FIELDS:
        row["mesh_" + key] = (np.full((nx, nm), -1, int) if key == "impact" else
                              np.full((nx, nm), "", dtype=f"<U{STATE_WIDTH}")
                              if key == "impact_state" else np.full((nx, nm), NAN))
    return row


def _record(row, j, orbit):
    row["label"][j] = orbit.label if orbit.label is not None else f"-/{orbit.period}"
    row["period"][j] = orbit.period
    row["impact"][j] = orbit.impact_state
    row["n"][j] = 1
    for key in ("nmdc", "bmdc", "dlc", "lam_min", "lam_max"):
        row[key][j] = getattr(orbit, key)
    row["state"][j] = orbit.x0
    m = orbit.metrics
    for k, mm in enumerate(() if m is None else (m.meshes or (m,))):
        for key in MESH_FIELDS:
            row["mesh_" + key][j, k] = getattr(mm, key)


def _fill(row, st):
    """Write the cells and special points of a :class:`~hbgear.maps.cells.RowState` into ``row``."""
    for j, orbit in st.orbits.items():
        _record(row, j, orbit)
    for j, label in st.labels.items():
        row["label"][j] = label


def _same_attractor(a, b):
    """Whether two sweeps' results at a cell are one attractor (orbit invariants agree)."""
    if a is None or b is None:
        return a is None and b is None
    if a.period != b.period or a.label != b.label:
        return False
    scale = 1e-6 * (1.0 + abs(a.lam_min) + abs(a.lam_max))
    return abs(a.lam_min - b.lam_min) <= scale and abs(a.lam_max - b.lam_max) <= scale


def _merge(row, up, down):
    """Cells of a ``both`` row: the up sweep's, with ``"A|B"`` labels where the down sweep
    lands on another attractor (``n`` counts the distinct stable periodic orbits)."""
    _fill(row, up)
    for j in range(row["label"].size):
        a, b = up.orbits.get(j), down.orbits.get(j)
        la = a.label if a is not None else up.labels.get(j, "")
        lb = b.label if b is not None else down.labels.get(j, "")
        if _same_attractor(a, b) and la == lb:
            continue
        row["label"][j] = f"{la}|{lb}"
        row["n"][j] = int(a is not None) + int(b is not None)
        if a is None and b is not None:     # only the down sweep found a periodic orbit
            _record(row, j, b)
            row["label"][j] = f"{la}|{lb}"
            row["n"][j] = 1


def cpnf_row(task):
    """The cells of one ``shooting`` row (:mod:`hbgear.maps.cells`)."""
    grid = np.asarray(task.xgrid, dtype=float)
    row = _empty_row(grid.size, 2 * task.system().ndof, len(task.system().meshes))
    up, down = np.arange(grid.size), np.arange(grid.size)[::-1]
    if task.direction == "both":
        sweeps = [sweep_row(task, up), sweep_row(task, down)]
        _merge(row, *sweeps)
    else:
        sweeps = [sweep_row(task, up if task.direction == "up" else down)]
        _fill(row, sweeps[0])
    lo, hi = float(grid[0]), float(grid[-1])
    special = {(k, round(p, 12), q, a, b, m) for st in sweeps for k, p, q, a, b, _, m in st.special
               if lo <= p <= hi}
    special = sorted(special, key=lambda s: (s[1], s[0], s[2]))
    row["sp_kind"] = np.array([s[0] for s in special], dtype="<U16")
    row["sp_p"] = np.array([s[1] for s in special], dtype=float)
    row["sp_period"] = np.array([s[2] for s in special], dtype=int)
    row["sp_bracket"] = np.array([(s[3], s[4]) for s in special], dtype=float).reshape(-1, 2)
    row["sp_mesh"] = np.array([s[5] for s in special], dtype=int)
    for key in sweeps[0].counts:
        row["n_" + key] = np.array(sum(st.counts[key] for st in sweeps))
    return row


def hb_row(task):
    """The ``n/I`` cells of one ``harmonic_balance`` row from one frequency response."""
    compile_now()        # a map is a long run: its rows use the compiled kernels from the start
    opts = task.options
    grid = np.asarray(task.xgrid, dtype=float)
    system = task.system()
    row = _empty_row(grid.size, 2 * system.ndof, len(system.meshes))
    frc = frequency_response(system, (float(grid[0]), float(grid[-1])), method="aft",
                             harmonics=opts.harmonics, options=opts.frc, throw=False)
    if frc.omega.size == 0:
        row["label"][:] = FAILED
    else:
        labels, per = frc.states_at(grid)
        for j, (label, states) in enumerate(zip(labels, per)):
            row["label"][j] = label
            if states is None:          # Omega not covered by the curve: "unknown", n = -1
                row["n"][j] = -1
                continue
            row["n"][j] = len(states)
            row["period"][j] = frc.subharmonic if states else 0
            row["impact"][j] = max(states) if states else -1
    sps = [(sp.kind, float(sp.p)) for sp in frc.special_points
           if grid[0] <= sp.p <= grid[-1]]
    row["sp_kind"] = np.array([s[0] for s in sps], dtype="<U16")
    row["sp_p"] = np.array([s[1] for s in sps], dtype=float)
    row["sp_period"] = np.full(len(sps), frc.subharmonic, dtype=int)
    row["frc_success"] = np.array(bool(frc.success))
    row["frc_message"] = np.array(str(frc.message))        # why it did not succeed, in the store
    row["frc_unresolved"] = np.array(frc.unresolved, dtype=float).reshape(-1, 2)
    return row


def compute_row(task):
    """Compute one row: a dict of arrays (one entry per cell, plus the special points).

    Parameters
    ----------
    task : RowTask

    Returns
    -------
    dict
        ``label`` (nx,) str, ``period``, ``impact``, ``n`` (nx,) int,
        ``nmdc``, ``bmdc``, ``dlc``, ``lam_min``, ``lam_max`` (nx,) float,
        ``state`` (nx, 2n) float (the orbit's state at phase 0, NaN if none),
        the per-mesh fields ``mesh_lam_min``, ``mesh_lam_max``, ``mesh_impact``,
        ``mesh_impact_state`` (str, ``""`` if none), ``mesh_nmdc``, ``mesh_bmdc``,
        ``mesh_dlc`` (nx, meshes) (:data:`MESH_FIELDS`; NaN and -1 where no orbit, and for
        ``harmonic_balance`` rows), ``sp_kind``, ``sp_p``, ``sp_period`` (k,) the special
        points in the row's range (``shooting``: ``sp_mesh``, the mesh of a grazing point,
        -1 for the others), ``index``, ``y`` and ``seconds`` (the wall time).
    """
    t0 = time.perf_counter()
    row = cpnf_row(task) if method_name(task.method) == "shooting" else hb_row(task)
    row["index"] = np.array(task.index)
    row["y"] = np.array(float(task.y))
    row["seconds"] = np.array(time.perf_counter() - t0)
    return row


__all__ = ["RowTask", "compute_row", "cpnf_row", "hb_row"]
