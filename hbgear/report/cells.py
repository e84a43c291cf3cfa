"""Which cells of a map the report stores orbits of, and the parsing of ``--cells``.

The page shows the orbit of a *precomputed* cell; a click elsewhere shows the
nearest precomputed one.  :func:`choose_cells` picks them, in this order of
priority, until the budget is spent:

1. the cells the user names (always, outside the budget);
2. one representative cell of every label (the cell of that label nearest the
   label's centroid on the grid);
3. the extremes of NMDC, BMDC, DLC and of ``lam_min`` and ``lam_max``;
4. the two cells on either side of every bifurcation point of the rows
   (spread evenly over the list when there are more than the budget allows);
5. a regular sub-grid over the plane with the rest of the budget.

Only cells that hold an orbit can be chosen: for a ``shooting`` map those with
a period and a stored state, for a ``harmonic_balance`` map those with at
least one stable solution.
"""
from __future__ import annotations

import math

import numpy as np

BIFURCATION_SHARE = 0.4   # at most this fraction of the budget goes to the bifurcations' cells
EXTREME_FIELDS = ("nmdc", "bmdc", "dlc", "lam_min", "lam_max")


def eligible(sm):
    """Boolean (ny, nx): the cells whose orbit the report can compute."""
    if sm.method == "shooting":
        return (sm.period > 0) & np.all(np.isfinite(sm.state), axis=-1)
    return sm.n > 0


def parse_cells(text, arg="cells"):
    """``"omega=1.5,alpha=0.2;omega=1.6,alpha=0.3"`` -> a list of ``{name: value}``."""
    if text is None:
        return []
    if isinstance(text, (list, tuple)):
        out = []
        for item in text:
            if not isinstance(item, dict):
                raise ValueError(f"{arg} must be a list of {{name: value}} dicts, got {item!r}")
            out.append({str(k): _number(v, arg, item) for k, v in item.items()})
        return out
    if not isinstance(text, str):
        raise ValueError(f"{arg} must be a string 'x=..,y=..;...' or a list of dicts, got {text!r}")
    out = []
    for part in filter(None, (p.strip() for p in text.split(";"))):
        d = {}
        for kv in filter(None, (s.strip() for s in part.split(","))):
            if "=" not in kv:
                raise ValueError(f"{arg}: expected name=value, got {kv!r} in {text!r}")
            k, v = (s.strip() for s in kv.split("=", 1))
            d[k] = _number(v, arg, text)
        out.append(d)
    return out


def _number(v, arg, whole):
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{arg}: {v!r} is not a number in {whole!r}") from None
    if not math.isfinite(f):
        raise ValueError(f"{arg}: {v!r} is not finite in {whole!r}")
    return f


def locate_cells(sm, wanted, arg="cells"):
    """The grid indices ``(i, j)`` nearest each ``{x_name: .., y_name: ..}`` of ``wanted``.

    Raises
    ------
    ValueError
        A name that is not an axis of the map, a missing axis, or a value outside the grid.
    """
    out = []
    for d in wanted:
        names = {sm.x_name, sm.y_name}
        extra = sorted(set(d) - names)
        if extra or set(d) != names:
            raise ValueError(f"{arg}: each cell names {sm.x_name} and {sm.y_name}, got {d!r}")
        idx = []
        for name, grid in ((sm.y_name, sm.y), (sm.x_name, sm.x)):
            v = d[name]
            step = float(np.min(np.diff(grid))) if grid.size > 1 else 0.0
            if v < grid[0] - 0.5 * step or v > grid[-1] + 0.5 * step:
                raise ValueError(f"{arg}: {name}={v!r} is outside the map's grid "
                                 f"[{grid[0]!r}, {grid[-1]!r}]")
            idx.append(int(np.argmin(np.abs(grid - v))))
        out.append(tuple(idx))
    return out


def _representatives(sm, ok):
    out = []
    for lab in sm.labels():
        ii, jj = np.nonzero((sm.label == lab) & ok)
        if ii.size == 0:
            continue
        ci, cj = ii.mean(), jj.mean()
        k = int(np.argmin((ii - ci) ** 2 + (jj - cj) ** 2))
        out.append(((int(ii[k]), int(jj[k])), f"label {lab}"))
    return out


def _extremes(sm, ok):
    out = []
    for name in EXTREME_FIELDS:
        v = np.where(ok, getattr(sm, name), np.nan)
        if not np.any(np.isfinite(v)):
            continue
        for what, k in (("min", np.nanargmin(v)), ("max", np.nanargmax(v))):
            i, j = np.unravel_index(int(k), v.shape)
            out.append(((int(i), int(j)), f"{what} {name}"))
    return out


def _bifurcation_cells(sm, ok):
    out = []
    x = sm.x
    for i, pts in enumerate(sm.special_points):
        for sp in pts:
            lo, hi = sp.get("bracket") or (sp[sm.x_name], sp[sm.x_name])
            j0 = int(np.argmin(np.abs(x - lo)))
            j1 = int(np.argmin(np.abs(x - hi)))
            if j0 == j1:
                j0, j1 = max(j0 - 1, 0), min(j1 + 1, x.size - 1)
            for j in (j0, j1):
                if ok[i, j]:
                    out.append(((i, j), f"next to {sp['kind']}"))
    return out


def _subgrid(shape, count):
    ny, nx = shape
    if count <= 0:
        return []
    k = max(1, int(math.floor(math.sqrt(count))))
    ii = np.unique(np.round(np.linspace(0, ny - 1, min(k, ny))).astype(int))
    jj = np.unique(np.round(np.linspace(0, nx - 1, min(k, nx))).astype(int))
    return [((int(i), int(j)), "sub-grid") for i in ii for j in jj]


def _spread(items, count):
    """``count`` items spread evenly over ``items`` (all of them when they fit)."""
    if len(items) <= count:
        return items
    if count <= 0:
        return []
    pick = np.unique(np.round(np.linspace(0, len(items) - 1, count)).astype(int))
    return [items[k] for k in pick]


def choose_cells(sm, budget, user=()):
    """The precomputed cells: ``{(i, j): [reasons]}`` in the order of priority.

    Parameters
    ----------
    sm : StateMap
    budget : int
        Cells chosen besides ``user`` (at most: the sub-grid is square and keeps only
        the cells that hold an orbit).
    user : sequence of (i, j)
        Cells the user names; each is kept (with the reason ``"requested"``), even one
        that holds no orbit (the page then says so).
    """
    ok = eligible(sm)
    chosen = {tuple(cell): ["requested"] for cell in user}
    n_user = len(chosen)

    def add(items):
        for cell, why in items:
            if cell in chosen:
                if why not in chosen[cell]:
                    chosen[cell].append(why)
            elif len(chosen) - n_user < budget:
                chosen[cell] = [why]

    add(_representatives(sm, ok))
    add(_extremes(sm, ok))
    room = min(budget - (len(chosen) - n_user), int(BIFURCATION_SHARE * budget))
    add(_spread([c for c in _bifurcation_cells(sm, ok) if c[0] not in chosen], max(room, 0)))
    rest = budget - (len(chosen) - n_user)
    n_ok = int(ok.sum())
    if rest > 0 and n_ok:
        # a sub-grid of the whole plane whose cells with an orbit number about ``rest``
        add([c for c in _subgrid(sm.shape, rest * sm.label.size // n_ok) if ok[c[0]]])
    return chosen


__all__ = ["choose_cells", "eligible", "locate_cells", "parse_cells"]
