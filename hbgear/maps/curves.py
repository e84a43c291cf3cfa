"""The boundary curves of a state map: every bifurcation the rows locate between cells is
continued across the plane as a curve (:func:`hbgear.loci.bifurcation_curve`), the
duplicates merged (:func:`map_curves`).  The grazing loci follow the first mesh's
``lam``: the grazing points of a train's other meshes (``"mesh"`` >= 1) start no curve.

A curve is stored with the map as a dict (``StateMap.curves``, the store's
``curves.json``)::

    {"kind": "fold" | "pd" | "ns" | "grazing", "method": "shooting" | "hb",
     "period": P, "x_name": "omega", "y_name": NAME, "x": [...], "y": [...],
     "special_points": [...], "success": bool, "message": str, "start": [x0, y0]}
"""
from __future__ import annotations

import numpy as np

# the map's special-point kinds -> the locus kind
MAP_KINDS = {"sn": "fold", "fold": "fold", "pd": "pd", "ns": "ns", "grazing": "grazing"}
DUPLICATE_CELLS = 1.5   # a start within this many cells of a curve of its kind is on it


def _distance(curve, x0, y0, hx, hy):
    """The least distance, in cells, from ``(x0, y0)`` to the curve's polyline."""
    P = np.column_stack([np.asarray(curve["x"]) / hx, np.asarray(curve["y"]) / hy])
    q = np.array([x0 / hx, y0 / hy])
    if len(P) == 1:
        return float(np.linalg.norm(P[0] - q))
    a, b = P[:-1], P[1:]
    d = b - a
    L = np.einsum("ij,ij->i", d, d)
    t = np.clip(np.einsum("ij,ij->i", q - a, d) / np.where(L > 0, L, 1.0), 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + t[:, None] * d - q, axis=1)))


def map_curves(model, statemap, *, method="shooting", options=None, harmonics=15, shooting=None):
    """Continue every located bifurcation of ``statemap`` across its plane.

    Parameters
    ----------
    model : System
        The map's model (the rows' second parameter is set on it for each start).
    statemap : StateMap
        With ``x_name == "omega"``.
    method : {"shooting", "hb"}
    options : LocusOptions, optional
        Its ``omega`` range defaults to the map's.
    harmonics : int
        HB harmonics (``method="hb"``; a map's ``MapOptions.harmonics``).
    shooting : ShootingOptions, optional
        The period maps' tolerances (a map's ``MapOptions.cpnf.shooting``).

    Returns
    -------
    list of dict
        One curve per distinct bifurcation (see the module docstring).
    """
    import dataclasses

    from ..loci import METHOD_KINDS, LocusOptions, bifurcation_curve

    if statemap.x_name != "omega":
        raise ValueError(f"map curves need omega as the x axis, got {statemap.x_name!r}")
    x, y = np.asarray(statemap.x, float), np.asarray(statemap.y, float)
    hx = (x[-1] - x[0]) / max(x.size - 1, 1) or 1.0
    hy = (y[-1] - y[0]) / max(y.size - 1, 1) or 1.0
    opts = options or LocusOptions()
    if opts.omega is None:
        opts = dataclasses.replace(opts, omega=(float(x[0]), float(x[-1])))
    curves = []
    for i, row in enumerate(statemap.special_points or []):
        for sp in row:
            kind = MAP_KINDS.get(sp.get("kind"))
            if kind is None or kind not in METHOD_KINDS[method]:
                continue
            if sp.get("mesh", 0) != 0:      # the grazing loci follow the first mesh only
                continue
            x0, y0, period = float(sp[statemap.x_name]), float(y[i]), int(sp.get("period", 1) or 1)
            if any(c["kind"] == kind and _distance(c, x0, y0, hx, hy) <= DUPLICATE_CELLS
                   for c in curves):       # (a period-P orbit is a period-kP orbit too)
                continue
            r = bifurcation_curve(model, (x0, y0), second=(statemap.y_name, (float(y[0]), float(y[-1]))),
                                  kind=kind, method=method, period=period, options=opts,
                                  harmonics=harmonics, shooting=shooting, throw=False)
            if len(r) < 2 or any(c["kind"] == kind and all(
                    _distance(c, a, b, hx, hy) <= DUPLICATE_CELLS for a, b in zip(r.omega, r.value))
                    for c in curves):      # a start of another period that found a known curve
                continue
            curves.append({"kind": kind, "method": method, "period": int(r.period),
                           "x_name": statemap.x_name, "y_name": statemap.y_name,
                           "x": r.omega.tolist(), "y": r.value.tolist(),
                           "special_points": r.special_point_dicts(), "success": bool(r.success),
                           "message": r.message, "start": [x0, y0]})
    return curves


def curve_disagreement(statemap, curve):
    """Where a curve and the map's cell boundaries disagree by more than one cell.

    At each row of the map the curve crosses (its Omega there, interpolated), the labels
    of the two cells either side of it should differ, or the nearest change of label
    along the row should lie within one cell of the curve.

    Returns
    -------
    list of (int, float, float)
        ``(row, curve's Omega, distance in cells to the nearest label change)`` of the
        rows where the distance exceeds one cell (``inf`` where the row has none).
    """
    x, y = np.asarray(statemap.x, float), np.asarray(statemap.y, float)
    hx = (x[-1] - x[0]) / max(x.size - 1, 1)
    cx, cy = np.asarray(curve["x"]), np.asarray(curve["y"])
    bad = []
    for i, yv in enumerate(y):
        for k in range(cy.size - 1):
            lo, hi = sorted((cy[k], cy[k + 1]))
            if not lo <= yv <= hi or lo == hi:
                continue
            w = cx[k] + (yv - cy[k]) / (cy[k + 1] - cy[k]) * (cx[k + 1] - cx[k])
            if not x[0] <= w <= x[-1]:
                continue
            labels = statemap.label[i]
            edges = [0.5 * (x[j] + x[j + 1]) for j in range(x.size - 1) if labels[j] != labels[j + 1]]
            dist = min((abs(e - w) / hx for e in edges), default=np.inf)
            if dist > 1.0:
                bad.append((i, float(w), float(dist)))
    return bad
