"""Plots of brute-force results: bifurcation diagrams and phase portraits.

The brute-force validation figures of section 4.3 of *Parametric Solution Domain Structures
for Bifurcation and Non-Meshing Dynamic Characteristics of Miter Gear Systems*: Poincaré
points :math:`\\lambda(\\tau = nT)` against :math:`\\Omega`, swept up and down, and phase
portraits :math:`(\\lambda, \\lambda')` with their Poincaré points.

This is the only module of hbgear that imports matplotlib, and it does so only
when a figure is drawn (:func:`_pyplot` and the imports inside the functions), so
``import hbgear.plots`` and the command line's start-up load none of it, and the
core runs without it.  When no backend was chosen and there is no display, the
non-interactive "Agg" backend is selected on that first import.

Artists carry a ``gid`` naming what they show (``"poincare"``, ``"lam_min"``,
``"lam_max"``, ``"backlash"``, ``"trajectory"``), so tests and users can find them.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

from .defaults import PMAX

# Colour of each impact state I (0, 1, 2: hbgear.metrics), fixed so figures compare at a glance:
# green = teeth stay in mesh, blue = single-sided impact, red = back flanks touch;
# grey = no impact state (failed integration, model without backlash).
IMPACT_COLORS = {0: "#2ca02c", 1: "#1f77b4", 2: "#d62728", -1: "#7f7f7f"}
IMPACT_LABELS = {0: "0: no impact", 1: "1: single-sided", 2: "2: double-sided",
                 -1: "no impact state"}
# Marker of each sweep direction: the arrow the sweep went.
DIRECTION_MARKERS = {"up": "^", "down": "v"}
DEFAULT_MARKER = "o"
EXTREME_STYLES = {"up": "-", "down": ":"}  # line style of lam_min / lam_max per direction
POINT_SIZE = 5.0          # marker area (pt^2) of a bifurcation-diagram point: 400 x 64 points stay legible
SECTION_SIZE = 36.0       # marker area of a Poincaré point on a phase portrait ...
SECTION_SIZE_DENSE = 12.0  # ... and when there are more than SECTION_DENSE of them (a torus, chaos)
SECTION_DENSE = PMAX       # the sweep's largest period
FIGSIZE = (7.0, 4.5)      # inches; 150 dpi gives ~1000 x 700 px
DPI = 150
BACKLASH_STYLE = dict(color="k", linestyle="--", linewidth=0.8, gid="backlash")


def _pyplot():
    """``matplotlib.pyplot``, imported on first use; on a headless Linux machine with
    no backend chosen, the non-interactive "Agg" backend is selected first."""
    if "matplotlib.pyplot" not in sys.modules:
        import matplotlib

        if (sys.platform.startswith("linux") and not os.environ.get("MPLBACKEND")
                and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))):
            matplotlib.use("Agg")  # headless: no GUI backend could start anyway
    import matplotlib.pyplot as plt
    return plt


def _axes(ax):
    """``ax``, or the axes of a new figure of size :data:`FIGSIZE`."""
    if ax is not None:
        return ax
    plt = _pyplot()
    _, ax = plt.subplots(figsize=FIGSIZE, constrained_layout=True)
    return ax


def _backlash_b(b, objects):
    """``b`` if given, else the ``b`` attribute of the first object that has one."""
    if b is None:
        b = next((getattr(o, "b") for o in objects if getattr(o, "b", None) is not None), None)
    if b is None:
        return None
    b = float(b)
    if not (np.isfinite(b) and b > 0):
        raise ValueError(f"backlash b must be finite and > 0, got {b!r}")
    return b


def _as_results(result):
    results = list(result) if isinstance(result, (list, tuple)) else [result]
    if not results:
        raise ValueError("result must be a SweepResult or a non-empty list of them, got []")
    for r in results:
        if not hasattr(r, "points") or not hasattr(r, "direction"):
            raise ValueError(f"result must be a SweepResult or a list of them, got {type(r).__name__}")
    return results


def bifurcation_diagram(result, ax=None, *, show_extremes=True, b=None, title=None):
    """Brute-force bifurcation diagram: Poincaré points of ``lam`` against ``Omega``.

    Each sweep point contributes its Poincaré points
    :math:`\\lambda(\\tau = nT)` (the ``P`` distinct ones of a periodic point,
    all recorded ones otherwise), coloured by its impact state
    (:data:`IMPACT_COLORS`: 0 green, 1 blue, 2 red, -1 grey) and marked by the
    sweep direction (:data:`DIRECTION_MARKERS`: "up" ``^``, "down" ``v``).

    Parameters
    ----------
    result : SweepResult or list of SweepResult
        One sweep, or several (e.g. up and down) drawn on the same axes.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; default a new figure.
    show_extremes : bool
        Draw ``lam_min`` and ``lam_max`` of every point as thin grey lines
        (solid for "up", dotted for "down").
    b : float, optional
        Half-backlash; draws dashed horizontal lines at :math:`\\pm b`. Taken
        from a ``b`` attribute of the results when not given.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    results = _as_results(result)
    b = _backlash_b(b, results)
    ax = _axes(ax)
    states_seen = set()
    for res in results:
        marker = DIRECTION_MARKERS.get(res.direction, DEFAULT_MARKER)
        points = sorted(res.points, key=lambda p: p.omega)
        for state in sorted({int(p.impact_state) for p in points}):
            sel = [p for p in points if int(p.impact_state) == state and np.size(p.poincare)]
            if not sel:
                continue
            x = np.concatenate([np.full(np.size(p.poincare), p.omega) for p in sel])
            y = np.concatenate([np.ravel(p.poincare) for p in sel])
            color = IMPACT_COLORS.get(state, IMPACT_COLORS[-1])
            ax.scatter(x, y, s=POINT_SIZE, marker=marker, color=color, linewidths=0,
                       zorder=3, gid="poincare", label=f"{res.direction}: {state}")
            states_seen.add(state)
        if show_extremes and points:
            omega = np.array([p.omega for p in points])
            style = EXTREME_STYLES.get(res.direction, "-")
            for name in ("lam_min", "lam_max"):
                ax.plot(omega, [getattr(p, name) for p in points], color="0.55", lw=0.6,
                        linestyle=style, zorder=2, gid=name)
    if b is not None:
        for level in (b, -b):
            ax.axhline(level, **BACKLASH_STYLE)
    ax.set_xlabel(r"excitation frequency $\Omega$")
    ax.set_ylabel(r"Poincaré section $\lambda(\tau = nT)$")
    directions = [r.direction for r in results]
    _bifurcation_legend(ax, states_seen, directions, show_extremes)
    if title is not None:
        ax.set_title(title)
    return ax


def _bifurcation_legend(ax, states, directions, show_extremes):
    """Legend of proxy artists (not added to the axes): states, then directions."""
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], linestyle="none", marker="o", markersize=6,
                      color=IMPACT_COLORS[s], label=IMPACT_LABELS[s])
               for s in (0, 1, 2, -1) if s in states]
    if len(set(directions)) > 1:
        handles += [Line2D([], [], linestyle="none", color="k", markersize=6,
                           marker=DIRECTION_MARKERS.get(d, DEFAULT_MARKER), label=f"sweep {d}")
                    for d in dict.fromkeys(directions)]
    if show_extremes:
        handles.append(Line2D([], [], color="0.55", lw=0.8, label=r"$\lambda_{min}, \lambda_{max}$"))
    if handles:
        ax.legend(handles=handles, loc="best", fontsize="small", framealpha=0.85)


def phase_portrait(portrait, ax=None, *, title=None):
    """Phase portrait :math:`(\\lambda, \\lambda')` with its Poincaré points.

    The trajectory is a thin grey line, the Poincaré points
    :math:`(\\lambda, \\lambda')(\\tau = nT)` are red dots on top (large ones,
    smaller for a non-periodic orbit with more than :data:`SECTION_DENSE`), and
    dashed vertical lines mark the contact boundaries :math:`\\lambda = \\pm b`.

    Parameters
    ----------
    portrait : PhasePortrait
        From :func:`hbgear.timedomain.phase_portrait` (``lam``, ``dlam``,
        ``poincare_lam``, ``poincare_dlam``, ``period``, ``omega``, ``b``).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; default a new figure.
    title : str, optional
        Default: the frequency and the period found (``P = -`` when not periodic).

    Returns
    -------
    matplotlib.axes.Axes
    """
    lam, dlam = np.asarray(portrait.lam, float), np.asarray(portrait.dlam, float)
    if lam.shape != dlam.shape:
        raise ValueError(f"portrait.lam and portrait.dlam must have the same shape, "
                         f"got {lam.shape} and {dlam.shape}")
    ax = _axes(ax)
    ax.plot(lam, dlam, color="0.35", lw=0.5, zorder=2, gid="trajectory")
    px, py = np.ravel(portrait.poincare_lam), np.ravel(portrait.poincare_dlam)
    dense = not portrait.period and px.size > SECTION_DENSE  # periodic: P distinct points
    size = SECTION_SIZE_DENSE if dense else SECTION_SIZE
    ax.scatter(px, py, s=size, color=IMPACT_COLORS[2], edgecolors="k", linewidths=0.5,
               zorder=3, gid="poincare", label=r"Poincaré points $\tau = nT$")
    b = _backlash_b(None, [portrait])
    if b is not None:
        for level in (b, -b):
            ax.axvline(level, **BACKLASH_STYLE)
    ax.set_xlabel(r"$\lambda$")
    ax.set_ylabel(r"$\lambda'$")
    if title is None:
        period = portrait.period if portrait.period else "-"
        title = rf"$\Omega$ = {portrait.omega:g}, P = {period}"
    ax.set_title(title)
    return ax


def save(fig_or_ax, path):
    """Save a figure (or the figure of an axes) to ``path``, creating its folder.

    Parameters
    ----------
    fig_or_ax : matplotlib.figure.Figure or matplotlib.axes.Axes
    path : str or os.PathLike
        Target file; PNG unless its suffix names another format matplotlib
        writes (``.pdf``, ``.svg``); no suffix means ``.png`` is appended.

    Returns
    -------
    str
        The path written (a plain string, so that it goes into JSON as it is).
    """
    fig = getattr(fig_or_ax, "figure", None) if not hasattr(fig_or_ax, "savefig") else fig_or_ax
    if fig is None or not hasattr(fig, "savefig"):
        raise ValueError(f"fig_or_ax must be a matplotlib Figure or Axes, got {type(fig_or_ax).__name__}")
    path = Path(path)
    if not path.suffix:
        path = path.with_suffix(".png")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return str(path)


SPECIAL_MARKERS = {"fold": "o", "sn": "o", "pd": "s", "ns": "D", "grazing": "x"}


def frc(result, ax=None, *, quantity="lam_max", b=None, title=None, label=None):
    """A frequency-response curve: stable parts solid, unstable parts dashed,
    coloured by impact state, with the folds and bifurcations marked.

    Parameters
    ----------
    result : FRCResult
    quantity : {"lam_max", "lam_min", "both", "amplitude"}
        ``"both"`` draws ``lam_max`` and ``lam_min``; ``"amplitude"`` the
        fundamental amplitude of ``lam`` (the last DOF of a gear).
    b : float, optional
        Draws ``+-b`` (taken from the result when not given).

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    w = np.asarray(result.omega)
    names = {"lam_max": [result.lam_max], "lam_min": [result.lam_min],
             "both": [result.lam_max, result.lam_min]}
    if quantity == "amplitude":
        series = [result.amplitude[:, -1]]
    elif quantity in names:
        series = names[quantity]
    else:
        raise ValueError(f"quantity must be lam_max, lam_min, both or amplitude, got {quantity!r}")
    stable, state, branch = np.asarray(result.stable), np.asarray(result.impact_state), np.asarray(result.branch)
    seen = set()
    for y in series:
        # contiguous runs of one branch, impact state and stability: one polyline each,
        # so that the dash pattern of an unstable run is continuous
        start = 0
        for i in range(1, w.size + 1):
            if i < w.size and branch[i] == branch[start] and state[i] == state[start] \
                    and stable[i] == stable[start]:
                continue
            stop = min(i + 1, w.size) if i < w.size and branch[i] == branch[start] else i
            st, solid = int(state[start]), bool(stable[start])
            lab = None
            if (st, solid) not in seen:
                seen.add((st, solid))
                lab = f"{IMPACT_LABELS.get(st, st)}, {'stable' if solid else 'unstable'}"
                lab = f"{label}: {lab}" if label else lab
            ax.plot(w[start:stop], y[start:stop], color=IMPACT_COLORS.get(st, "#7f7f7f"),
                    linestyle="-" if solid else "--", linewidth=1.4 if solid else 1.0,
                    label=lab, gid="frc")
            start = i
        for sp in result.special_points:
            if sp.kind not in SPECIAL_MARKERS or sp.kind == "grazing":
                continue
            i = min(int(sp.index), w.size - 1)
            j = min(i + 1, w.size - 1)
            t = 0.0 if w[j] == w[i] else np.clip((sp.p - w[i]) / (w[j] - w[i]), 0, 1)
            ax.plot([sp.p], [y[i] + t * (y[j] - y[i])], SPECIAL_MARKERS[sp.kind], color="k",
                    markersize=5, markerfacecolor="none", gid=f"special_{sp.kind}")
    b = b if b is not None else getattr(result, "b", None)
    if b is not None and quantity != "amplitude":
        for level in (b, -b):
            ax.axhline(level, **BACKLASH_STYLE)
    ax.set_xlabel("excitation frequency $\\Omega$")
    ax.set_ylabel({"lam_max": "$\\lambda_{max}$", "lam_min": "$\\lambda_{min}$",
                   "both": "$\\lambda_{min}$, $\\lambda_{max}$",
                   "amplitude": "amplitude of $\\lambda$"}[quantity])
    kinds = sorted({sp.kind for sp in result.special_points if sp.kind in SPECIAL_MARKERS
                    and sp.kind != "grazing"})
    if kinds:
        ax.plot([], [], "o", color="k", markerfacecolor="none",
                label="markers: " + ", ".join(kinds))
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title or f"FRC ({result.method.upper()}, H = {result.harmonics})")
    return ax


__all__ = ["DIRECTION_MARKERS", "IMPACT_COLORS", "IMPACT_LABELS", "bifurcation_diagram", "frc",
           "phase_portrait", "save"]


def _is_hb(statemap):
    """Whether a map's cells are ``n/I`` labels (method ``harmonic_balance``, alias ``hb``)."""
    return getattr(statemap, "method", "shooting") in ("harmonic_balance", "hb")


# --- state maps: categorical label maps, metric maps, 1-D slices -------------

# Labels with a fixed colour: quasi-periodic light grey, chaos black, periodic above pmax
# (or unsolved) purple, failed cells white.
MAP_FIXED_COLORS = {"QP": "#bdbdbd", "C": "#000000", "P": "#9467bd", "failed": "#ffffff"}
MAP_FIELDS = {"nmdc": "NMDC", "bmdc": "BMDC", "dlc": "DLC", "lam_min": r"$\lambda_{min}$",
              "lam_max": r"$\lambda_{max}$"}
MAP_CMAP = "viridis"
MAP_BAD_COLOR = "#e8e8e8"   # metric maps: cells with no periodic orbit (QP, C)
AXIS_NAMES = {"omega": r"excitation frequency $\Omega$",
              "alpha": r"mesh-stiffness modulation $\alpha$"}
SLICE_STYLES = {"nmdc": dict(color="#1f77b4", marker="o"), "bmdc": dict(color="#d62728", marker="s"),
                "dlc": dict(color="#2ca02c", marker="^"), "lam_min": dict(color="0.4", marker="v"),
                "lam_max": dict(color="0.2", marker="^")}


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
    (:data:`IMPACT_COLORS`), one shade per period; ``QP``, ``C``, ``P`` and
    ``failed`` have fixed colours (:data:`MAP_FIXED_COLORS`); ``harmonic_balance`` labels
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
    """Periodic labels by (P, I) first, then P, QP, C, failed."""
    fixed = {"P": 1, "QP": 2, "C": 3, "failed": 4}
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


def label_map(statemap, ax=None, *, title=None, boundaries=True):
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
    ax.set_ylim(_cell_edges(statemap.y)[[0, -1]])
    ax.set_xlabel(_axis_name(statemap.x_name))
    ax.set_ylabel(_axis_name(statemap.y_name))
    leg = ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small",
                    title="n/I" if _is_hb(statemap) else "I/P",
                    framealpha=0.9)
    leg.set_gid("label_legend")
    if title is None:
        ny, nx = statemap.label.shape
        title = f"{'n/I' if _is_hb(statemap) else 'I/P'} map " \
                f"({nx} x {ny} cells)"
    ax.set_title(title)
    return ax


def metric_map(statemap, field="nmdc", ax=None, *, title=None, boundaries=True, cmap=MAP_CMAP):
    """Map of one metric of the cells (``nmdc``, ``bmdc``, ``dlc``, ``lam_min``, ``lam_max``)
    with a colour bar; cells without a periodic orbit (NaN: QP, C) are light grey.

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
    values = np.ma.masked_invalid(np.asarray(getattr(statemap, field), dtype=float))
    cm = plt.get_cmap(cmap).with_extremes(bad=MAP_BAD_COLOR)
    mesh = ax.pcolormesh(_cell_edges(statemap.x), _cell_edges(statemap.y), values, cmap=cm,
                         shading="flat", gid=f"metric_{field}", edgecolors="none")
    cbar = ax.figure.colorbar(mesh, ax=ax)
    cbar.set_label(MAP_FIELDS[field])
    cbar.ax.set_gid(f"colorbar_{field}")
    if boundaries:
        handles = []
        if _special_overlay(ax, statemap, handles):
            ax.legend(handles=handles, loc="upper right", fontsize="x-small", framealpha=0.8)
    ax.set_xlim(_cell_edges(statemap.x)[[0, -1]])
    ax.set_ylim(_cell_edges(statemap.y)[[0, -1]])
    ax.set_xlabel(_axis_name(statemap.x_name))
    ax.set_ylabel(_axis_name(statemap.y_name))
    ax.set_title(title if title is not None else
                 f"{MAP_FIELDS[field]} (grey: no periodic orbit)")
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
              boundaries=True):
    """The metrics against the first parameter (``Omega``) along the row nearest ``y_value``.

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
        ax.plot(x, np.asarray(getattr(statemap, f), dtype=float)[i], markersize=3, lw=1.2,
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


__all__ += ["MAP_FIXED_COLORS", "label_colors", "label_map", "map_slice", "metric_map"]
