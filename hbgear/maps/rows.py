"""One row of a state map: every cell at one value of the second parameter.

A row is an independent task (:func:`compute_row`): a picklable
:class:`RowTask` in, a dict of arrays out, so any
:class:`concurrent.futures.Executor` (a process pool, a dask client) runs it.

``cpnf`` rows (seed 000, section 3.4, simplified)
    The cells are visited in the sweep direction.  A cell on a stable part of
    an already continued branch (or of its PD-switched children) is solved
    exactly by shooting (:func:`~hbgear.shooting.periodic_orbit`, the period
    of the branch, from the branch state interpolated at the cell): its label
    and metrics are those of the solved orbit.  A cell no stable branch covers
    is seeded by a transient from the previous cell's state (the attractor a
    sweep would land on, period detected up to ``pmax``); a periodic seed is
    solved by shooting and continued (:func:`~hbgear.shooting.continue_orbit`,
    switching at PD) to the end of the row.  A cell with no periodic attractor
    is labelled by its largest Lyapunov exponent: ``QP`` or ``C`` (``P`` when
    the exponent is negative, i.e. periodic above ``pmax`` or unsolved).
``hb`` rows (seed 004)
    One frequency response (AFT) over the row; each cell's ``n/I`` label is
    :meth:`~hbgear.frc_result.FRCResult.state_at`.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..frc import frequency_response
from ..shooting import continue_orbit, lyapunov_exponent, periodic_orbit
from ..shooting.orbit import NO_PERIOD, ShootingError
from ..timedomain import IntegrationError, IntegratorOptions, static_state
from .options import OMEGA

LABEL_WIDTH = 24         # characters of a stored label ("2/1-0", "1*/2", "QP")
NAN = float("nan")
FAILED = "failed"          # label of a cell whose integrations all failed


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
    method : {"cpnf", "hb"}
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
        """The model at the row (``xv`` None) or at one cell."""
        over = {k: v for k, v in self.values(0.0 if xv is None else xv).items() if k != OMEGA}
        if xv is None or self.xname == OMEGA:
            over.pop(self.xname, None)
        return self.builder(self.params.replace(**over))


def _empty_row(nx, n2):
    return dict(label=np.full(nx, "", dtype=f"<U{LABEL_WIDTH}"), period=np.zeros(nx, int),
                impact=np.full(nx, -1, int), n=np.zeros(nx, int),
                nmdc=np.full(nx, NAN), bmdc=np.full(nx, NAN), dlc=np.full(nx, NAN),
                lam_min=np.full(nx, NAN), lam_max=np.full(nx, NAN),
                state=np.full((nx, n2), NAN))


def _record(row, j, orbit):
    row["label"][j] = orbit.label if orbit.label is not None else f"-/{orbit.period}"
    row["period"][j] = orbit.period
    row["impact"][j] = orbit.impact_state
    row["n"][j] = 1
    for key in ("nmdc", "bmdc", "dlc", "lam_min", "lam_max"):
        row[key][j] = getattr(orbit, key)
    row["state"][j] = orbit.x0


def _stable_guesses(branches, p):
    """``(period, x)`` interpolated at ``p`` on every stable segment bracketing ``p``."""
    out = []
    for br in branches:
        ps, st = br.p, br.stable
        for i in range(ps.size - 1):
            a, b = ps[i], ps[i + 1]
            if not (st[i] and st[i + 1]) or not min(a, b) <= p <= max(a, b):
                continue
            t = 0.0 if a == b else (p - a) / (b - a)
            out.append((br.period, br.x[i] + t * (br.x[i + 1] - br.x[i])))
        if ps.size == 1 and st[0] and ps[0] == p:
            out.append((br.period, br.x[0]))
    return out


def _on_branches(task, branches, xv, prev, shooting):
    """The stable orbit at ``xv`` continued from a branch (nearest ``prev``), or None."""
    guesses = _stable_guesses(branches, xv)
    if prev is not None:
        guesses.sort(key=lambda g: float(np.max(np.abs(g[1] - prev))))
    for period, guess in guesses:
        orbit = periodic_orbit(task.system(xv), task.omega(xv), period, guess,
                               options=shooting, throw=False)
        if orbit.success and orbit.stable:
            return orbit
    return None


def _special(br, task):
    out = []
    for b in br.all_branches():
        for sp in b.special_points:
            out.append((sp.kind, float(sp.p), int(b.period)))
    return out


def _lyapunov(system, omega, start, transient, opts):
    sh = opts.cpnf.shooting.integrator
    try:
        return lyapunov_exponent(system, omega, start, transient=transient,
                                 periods=opts.lyapunov_periods,
                                 options=IntegratorOptions(rtol=sh.rtol, atol=sh.atol))
    except IntegrationError:
        return None


def cpnf_row(task):
    """The cells of one ``cpnf`` row; see the module docstring."""
    opts = task.options
    shooting = opts.cpnf.shooting
    grid = np.asarray(task.xgrid, dtype=float)
    order = np.arange(grid.size) if task.direction == "up" else np.arange(grid.size)[::-1]
    end = float(grid[order[-1]])
    row_system = task.system()
    row = _empty_row(grid.size, 2 * row_system.ndof)
    branches, special = [], []
    counts = dict(continuations=0, failed_continuations=0, transients=0, lyapunov=0)
    prev = static_state(row_system)
    for j in order:
        xv = float(grid[j])
        system, omega = task.system(xv), task.omega(xv)
        orbit = _on_branches(task, branches, xv, prev, shooting)
        if orbit is None:
            counts["transients"] += 1
            seed = periodic_orbit(system, omega, None, prev, options=shooting, throw=False)
            if seed.success and seed.stable:
                orbit = seed
                if xv != end:
                    counts["continuations"] += 1
                    kw = dict(param=task.xname, period=seed.period, guess=seed.x0,
                              options=opts.cpnf)
                    if task.xname != OMEGA:
                        kw["omega"] = omega
                    try:
                        br = continue_orbit(row_system if task.xname == OMEGA else system, xv,
                                            end, **kw)
                    except (ValueError, IntegrationError, ShootingError):
                        # the continuation wandered out of the model's domain (e.g. omega
                        # < 0 past a fold): the cells it would have covered are seeded
                        counts["failed_continuations"] += 1
                    else:
                        branches.extend(br.all_branches())
                        special.extend(_special(br, task))
        if orbit is not None:
            _record(row, j, orbit)
            prev = orbit.x0
            continue
        counts["lyapunov"] += 1
        # no period found: the seed ends on the attractor; else (a period, but no stable
        # orbit solved) start again from the previous cell with a transient
        settled = seed.status == NO_PERIOD and np.all(np.isfinite(seed.x0))
        start, transient = (seed.x0, 0) if settled else (prev, shooting.transient)
        ly = _lyapunov(system, omega, start, transient, opts)
        if ly is None:     # the integration failed from there: again from the static state
            ly = _lyapunov(system, omega, static_state(system), shooting.transient, opts)
        if ly is None:
            row["label"][j] = FAILED
        else:
            row["label"][j] = ly.label
            prev = ly.state
    lo, hi = float(grid[0]), float(grid[-1])
    special = sorted({s for s in special if lo <= s[1] <= hi}, key=lambda s: (s[1], s[0], s[2]))
    row["sp_kind"] = np.array([s[0] for s in special], dtype="<U16")
    row["sp_p"] = np.array([s[1] for s in special], dtype=float)
    row["sp_period"] = np.array([s[2] for s in special], dtype=int)
    for key, v in counts.items():
        row["n_" + key] = np.array(v)
    return row


def hb_row(task):
    """The ``n/I`` cells of one ``hb`` row from one frequency response."""
    opts = task.options
    grid = np.asarray(task.xgrid, dtype=float)
    system = task.system()
    row = _empty_row(grid.size, 2 * system.ndof)
    frc = frequency_response(system, (float(grid[0]), float(grid[-1])), method="aft",
                             harmonics=opts.harmonics, options=opts.frc, throw=False)
    for j, w in enumerate(grid):
        if not frc.success and frc.omega.size == 0:
            row["label"][j] = FAILED
            continue
        label, states = frc.state_at(float(w))
        row["label"][j] = label
        row["n"][j] = len(states)
        row["period"][j] = frc.subharmonic if states else 0
        row["impact"][j] = max(states) if states else -1
    sps = [(sp.kind, float(sp.p)) for sp in frc.special_points
           if grid[0] <= sp.p <= grid[-1]]
    row["sp_kind"] = np.array([s[0] for s in sps], dtype="<U16")
    row["sp_p"] = np.array([s[1] for s in sps], dtype=float)
    row["sp_period"] = np.full(len(sps), frc.subharmonic, dtype=int)
    row["frc_success"] = np.array(bool(frc.success))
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
        ``sp_kind``, ``sp_p``, ``sp_period`` (k,) the special points in the
        row's range, ``index``, ``y`` and ``seconds`` (the wall time).
    """
    t0 = time.perf_counter()
    row = cpnf_row(task) if task.method == "cpnf" else hb_row(task)
    row["index"] = np.array(task.index)
    row["y"] = np.array(float(task.y))
    row["seconds"] = np.array(time.perf_counter() - t0)
    return row


__all__ = ["RowTask", "compute_row", "cpnf_row", "hb_row"]
