"""Plots of state maps (:class:`~hbgear.maps.StateMap`): categorical label maps
(``I/P`` or ``n/I``), metric maps, 1-D slices along a row, and design charts that put
them side by side.  Bifurcation points located between cells are drawn as markers
by kind (:data:`~hbgear.plots.SPECIAL_MARKERS`).
"""
from __future__ import annotations

import numpy as np

from ._common import IMPACT_COLORS, SPECIAL_MARKERS, _axes, _pyplot

# Labels with a fixed colour: quasi-periodic light grey, chaos black, periodic above pmax
# (or unsolved) purple, failed cells white.
MAP_FIXED_COLORS = {"QP": "#bdbdbd", "C": "#000000", "P": "#9467bd", "unbounded": "#8c0000",
                    "failed": "#ffffff"}
MAP_FIELDS = {"nmdc": "NMDC", "bmdc": "BMDC", "dlc": "DLC", "lam_min": r"$\lambda_{min}$",
              "lam_max": r"$\lambda_{max}$"}
MAP_CMAP = "viridis"
MAP_BAD_COLOR = "#e8e8e8"   # metric maps: cells with no periodic orbit (QP, C)
AXIS_NAMES = {"omega": r"excitation frequency $\Omega$",
              "alpha": r"mesh-stiffness modulation $\alpha$"}
SLICE_STYLES = {"nmdc": dict(color="#1f77b4", marker="o"), "bmdc": dict(color="#d62728", marker="s"),
                "dlc": dict(color="#2ca02c", marker="^"), "lam_min": dict(color="0.4", marker="v"),
                "lam_max": dict(color="0.2", marker="^")}
LEGEND_ROWS = 16   # a longer label legend goes into two columns: it stays within the axes' height


def _is_hb(statemap):
    """Whether a map's cells are ``n/I`` labels (method ``harmonic_balance``, alias ``hb``)."""
    return getattr(statemap, "method", "shooting") in ("harmonic_balance", "hb")


def _check_statemap(statemap):
    for key in ("label", "x", "y", "x_name", "y_name", "special_points"):
        if not hasattr(statemap, key):
            raise ValueError(f"statemap must be a StateMap, got {type(statemap).__name__}")


def _cell_edges(v):
    """Cell edges of the centres ``v`` (midpoints; half a step beyond the ends)."""
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        h = 0.05 * abs(v[0]) if v[0] != 0 else 0.5
        return np.array([v[0] - h, v[0] + h])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def _shade(color, k, n):
    """The ``k``-th of ``n`` shades of ``color``: from the colour itself to a pale tint."""
    from matplotlib.colors import to_rgb
    rgb = np.array(to_rgb(color))
    if n <= 1:
        return tuple(rgb)
    t = 0.65 * k / (n - 1)                       # 0 = the colour, 0.65 = mostly white
    if k % 2 and n > 2:
        return tuple(rgb * (1 - 0.45 * t))       # alternate darker shades: neighbours differ
    return tuple(rgb + (1 - rgb) * t)


def label_colors(statemap):
    """``{label: colour}`` for the labels present in ``statemap``.

    ``shooting`` labels ``I/P`` take the hue of their impact state
    (:data:`IMPACT_COLORS`), one shade per period; ``QP``, ``C``, ``P``, ``unbounded``
    and ``failed`` have fixed colours (:data:`MAP_FIXED_COLORS`); ``harmonic_balance`` labels
    ``n/I`` take the colours of the ``tab20`` palette in order.
    """
    _check_statemap(statemap)
    plt = _pyplot()
    labels = statemap.labels()
    colors = {lab: MAP_FIXED_COLORS[lab] for lab in labels if lab in MAP_FIXED_COLORS}
    rest = [lab for lab in labels if lab not in colors]
    if _is_hb(statemap):
        palette = plt.get_cmap("tab20").colors
        for k, lab in enumerate(rest):
            colors[lab] = palette[k % len(palette)]
        return colors
    lab_arr = np.asarray(statemap.label)
    groups = {}
    for lab in rest:
        cells = lab_arr == lab
        imp = np.asarray(statemap.impact)[cells]
        per = np.asarray(statemap.period)[cells]
        state = int(np.bincount(imp[imp >= 0]).argmax()) if np.any(imp >= 0) else -1
        period = int(np.max(per)) if per.size else 0
        groups.setdefault(state, []).append((period, lab))
    for state, items in groups.items():
        items.sort()
        base = IMPACT_COLORS.get(state, IMPACT_COLORS[-1])
        for k, (_, lab) in enumerate(items):
            colors[lab] = _shade(base, k, len(items))
    return colors


def _label_sort_key(lab):
    """Periodic labels by (P, I) first, then P, QP, C, unbounded, failed."""
    fixed = {"P": 1, "QP": 2, "C": 3, "unbounded": 4, "failed": 5}
    if lab in fixed:
        return (fixed[lab], 0, 0, lab)
    head, _, tail = lab.partition("/")
    try:
        p = int("".join(ch for ch in tail if ch.isdigit()) or 0)
    except ValueError:
        p = 0
    return (0, p, head, lab)


def _axis_name(name):
    return AXIS_NAMES.get(name, name)


def _special_overlay(ax, statemap, handles=None):
    """Bifurcation points of every row as black markers by kind (gid ``special_<kind>``)."""
    from matplotlib.lines import Line2D
    pts = {}
    for i, row in enumerate(statemap.special_points or []):
        for sp in row:
            kind = str(sp.get("kind"))
            pos = sp.get(statemap.x_name)
            if pos is None or kind not in SPECIAL_MARKERS:
                continue
            pts.setdefault(kind, []).append((float(pos), float(statemap.y[i])))
    names = {"sn": "SN (fold)", "fold": "fold", "pd": "PD", "ns": "NS", "grazing": "grazing"}
    for kind in sorted(pts):
        xy = np.array(pts[kind])
        marker = SPECIAL_MARKERS[kind]
        filled = marker == "x"
        ax.plot(xy[:, 0], xy[:, 1], linestyle="none", marker=marker, markersize=5,
                color="k", markerfacecolor="k" if filled else "none", markeredgewidth=1.0,
                zorder=4, gid=f"special_{kind}")
        if handles is not None:
            handles.append(Line2D([], [], linestyle="none", marker=marker, markersize=5, color="k",
                                  markerfacecolor="k" if filled else "none", label=names[kind]))
    return sorted(pts)


CURVE_STYLES = {"fold": dict(color="k", linestyle="-"), "pd": dict(color="#d62728", linestyle="-"),
                "ns": dict(color="#1f77b4", linestyle="-."),
                "grazing": dict(color="#ff7f0e", linestyle="--")}


def plot_curves(curves, ax=None, *, handles=None, linewidth=1.4):
    """Draw bifurcation curves: :class:`~hbgear.loci.LocusResult` objects or the dicts of
    ``StateMap.curves`` (gid ``curve_<kind>``), styled by kind (:data:`CURVE_STYLES`).

    Returns
    -------
    matplotlib.axes.Axes
    """
    from matplotlib.lines import Line2D
    ax = _axes(ax)
    seen = set()
    for c in curves:
        if isinstance(c, dict):
            kind, x, y = c["kind"], c["x"], c["y"]
        else:
            kind, x, y = c.kind, c.omega, c.value
        style = CURVE_STYLES.get(kind, dict(color="k", linestyle=":"))
        ax.plot(x, y, linewidth=linewidth, zorder=5, gid=f"curve_{kind}", **style)
        if handles is not None and kind not in seen:
            handles.append(Line2D([], [], linewidth=linewidth, label=f"{kind} curve", **style))
        seen.add(kind)
    return ax


def label_map(statemap, ax=None, *, title=None, boundaries=True, curves=True):
    """Categorical map of the cells' labels (``I/P`` for ``shooting``, ``n/I`` for
    ``harmonic_balance``).

    One colour per label present (:func:`label_colors`), a legend of the
    labels present (and of the bifurcation kinds drawn), and with
    ``boundaries`` the bifurcation points located between cells
    (``statemap.special_points``) as markers by kind
    (:data:`SPECIAL_MARKERS`: SN/fold ``o``, PD ``s``, NS ``D``, grazing ``x``).

    Parameters
    ----------
    statemap : StateMap
    ax : matplotlib.axes.Axes, optional
    title : str, optional
    boundaries : bool
    curves : bool
        Draw the map's bifurcation curves (``statemap.curves``, :func:`plot_curves`).

    Returns
    -------
    matplotlib.axes.Axes
        The mesh has gid ``"label_map"``, the legend gid ``"label_legend"``.
    """
    _check_statemap(statemap)
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch
    ax = _axes(ax)
    colors = label_colors(statemap)
    labels = sorted(colors, key=_label_sort_key)
    code = {lab: k for k, lab in enumerate(labels)}
    lab_arr = np.asarray(statemap.label)
    codes = np.vectorize(lambda s: code[str(s)], otypes=[int])(lab_arr) if lab_arr.size else lab_arr
    cmap = ListedColormap([colors[lab] for lab in labels])
    norm = BoundaryNorm(np.arange(len(labels) + 1) - 0.5, len(labels))
    ax.pcolormesh(_cell_edges(statemap.x), _cell_edges(statemap.y), codes, cmap=cmap, norm=norm,
                  shading="flat", gid="label_map", edgecolors="none")
    handles = [Patch(facecolor=colors[lab], edgecolor="0.3", linewidth=0.5, label=lab)
               for lab in labels]
    if boundaries:
        _special_overlay(ax, statemap, handles)
    ax.set_xlim(_cell_edges(statemap.x)[[0, -1]])
    if curves and getattr(statemap, "curves", None):
        plot_curves(statemap.curves, ax, handles=handles)
    ax.set_ylim(_cell_edges(statemap.y)[[0, -1]])
    ax.set_xlabel(_axis_name(statemap.x_name))
    ax.set_ylabel(_axis_name(statemap.y_name))
    leg = ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small",
                    title="n/I" if _is_hb(statemap) else "I/P", framealpha=0.9,
                    ncol=1 if len(handles) <= LEGEND_ROWS else 2)
    leg.set_gid("label_legend")
    if title is None:
        ny, nx = statemap.label.shape
        title = f"{'n/I' if _is_hb(statemap) else 'I/P'} map " \
                f"({nx} x {ny} cells)"
    ax.set_title(title)
    return ax


def _metric(statemap, field, mesh):
    """The ``(ny, nx)`` values of ``field``: the map's own (the first mesh's), or mesh
    ``mesh``'s of a gear train (:meth:`~hbgear.maps.StateMap.mesh_field`)."""
    if mesh is None:
        return np.asarray(getattr(statemap, field), dtype=float)
    return np.asarray(statemap.mesh_field(field, mesh), dtype=float)


def metric_map(statemap, field="nmdc", ax=None, *, title=None, boundaries=True, cmap=MAP_CMAP,
               curves=True, mesh=None):
    """Map of one metric of the cells (``nmdc``, ``bmdc``, ``dlc``, ``lam_min``, ``lam_max``)
    with a colour bar; cells without a periodic orbit (NaN: QP, C) are light grey.
    With ``boundaries`` the bifurcation points located between cells are drawn as
    markers, with ``curves`` the map's bifurcation curves (``statemap.curves``).
    ``mesh``: the index of the mesh of a gear train whose metric is drawn (None: the
    map's own arrays, the first mesh's).

    Returns
    -------
    matplotlib.axes.Axes
        The mesh has gid ``"metric_<field>"``, the colour bar's axes ``"colorbar_<field>"``.
    """
    _check_statemap(statemap)
    if field not in MAP_FIELDS:
        raise ValueError(f"field must be one of {list(MAP_FIELDS)}, got {field!r}")
    plt = _pyplot()
    ax = _axes(ax)
    values = np.ma.masked_invalid(_metric(statemap, field, mesh))
    of = "" if mesh is None else f" of mesh {mesh}"
    cm = plt.get_cmap(cmap).with_extremes(bad=MAP_BAD_COLOR)
    mesh = ax.pcolormesh(_cell_edges(statemap.x), _cell_edges(statemap.y), values, cmap=cm,
                         shading="flat", gid=f"metric_{field}", edgecolors="none")
    cbar = ax.figure.colorbar(mesh, ax=ax)
    cbar.set_label(MAP_FIELDS[field])
    cbar.ax.set_gid(f"colorbar_{field}")
    handles = []
    found = boundaries and _special_overlay(ax, statemap, handles)
    if curves and getattr(statemap, "curves", None):
        plot_curves(statemap.curves, ax, handles=handles if boundaries else None)
    if found:
        ax.legend(handles=handles, loc="upper right", fontsize="x-small", framealpha=0.8)
    ax.set_xlim(_cell_edges(statemap.x)[[0, -1]])
    ax.set_ylim(_cell_edges(statemap.y)[[0, -1]])
    ax.set_xlabel(_axis_name(statemap.x_name))
    ax.set_ylabel(_axis_name(statemap.y_name))
    ax.set_title(title if title is not None else
                 f"{MAP_FIELDS[field]}{of} (grey: no periodic orbit)")
    return ax


def chart(statemap, fields=("label", "nmdc", "dlc"), *, title=None, figsize=None):
    """A design chart: the label map and metric maps of ``statemap`` side by side.

    Parameters
    ----------
    statemap : StateMap
    fields : sequence of str
        ``"label"`` (drawn by :func:`label_map`, with the bifurcation points) or a
        metric of :data:`MAP_FIELDS` (drawn by :func:`metric_map`), one panel each.
    title : str, optional
        The figure's title.
    figsize : (float, float), optional
        Default: 6.3 by 5.2 inches per panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    _check_statemap(statemap)
    fields = tuple(fields)
    if not fields or any(f != "label" and f not in MAP_FIELDS for f in fields):
        raise ValueError(f"fields must name 'label' or fields of {list(MAP_FIELDS)}, got {fields!r}")
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(fields), figsize=figsize or (6.3 * len(fields), 5.2),
                             constrained_layout=True, squeeze=False)
    ny, nx = np.shape(statemap.label)
    for ax, f in zip(axes[0], fields):
        if f == "label":
            label_map(statemap, ax, title=f"I/P map ({nx} x {ny} cells)")
        else:
            metric_map(statemap, f, ax, boundaries=False)
    if title:
        fig.suptitle(title)
    return fig


def map_slice(statemap, y_value, ax=None, *, fields=("nmdc", "bmdc", "dlc"), title=None,
              boundaries=True, mesh=None):
    """The metrics against the first parameter (``Omega``) along the row nearest ``y_value``
    (of mesh ``mesh`` of a gear train; None: the map's own arrays, the first mesh's).

    Lines have gid ``"slice_<field>"``; with ``boundaries`` the row's bifurcation
    points are dotted vertical lines (gid ``"special_<kind>"``).

    Returns
    -------
    matplotlib.axes.Axes
    """
    _check_statemap(statemap)
    fields = (fields,) if isinstance(fields, str) else tuple(fields)
    if not fields:
        raise ValueError("fields must name at least one metric, got ()")
    for f in fields:
        if f not in MAP_FIELDS:
            raise ValueError(f"fields must be among {list(MAP_FIELDS)}, got {f!r}")
    y_value = float(y_value)
    if not np.isfinite(y_value):
        raise ValueError(f"y_value must be finite, got {y_value!r}")
    y = np.asarray(statemap.y, dtype=float)
    i = int(np.argmin(np.abs(y - y_value)))
    ax = _axes(ax)
    x = np.asarray(statemap.x, dtype=float)
    for f in fields:
        ax.plot(x, _metric(statemap, f, mesh)[i], markersize=3, lw=1.2,
                label=MAP_FIELDS[f], gid=f"slice_{f}", **SLICE_STYLES.get(f, {}))
    if boundaries and statemap.special_points:
        seen = set()
        for sp in statemap.special_points[i]:
            kind, pos = str(sp.get("kind")), sp.get(statemap.x_name)
            if pos is None:
                continue
            ax.axvline(float(pos), color="0.5", lw=0.7, linestyle=":", gid=f"special_{kind}",
                       label=None if kind in seen else f"{kind} point")
            seen.add(kind)
    ax.set_xlabel(_axis_name(statemap.x_name))
    ax.set_ylabel("metric")
    ax.legend(fontsize="small", loc="best")
    ax.set_title(title if title is not None else f"{statemap.y_name} = {y[i]:g} (row {i})")
    return ax
