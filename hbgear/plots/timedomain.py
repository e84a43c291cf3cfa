"""Plots of brute-force results: bifurcation diagrams and phase portraits.

The brute-force validation figures of section 4.3 of *Parametric Solution Domain Structures
for Bifurcation and Non-Meshing Dynamic Characteristics of Miter Gear Systems*: Poincaré
points :math:`\\lambda(\\tau = nT)` against :math:`\\Omega`, swept up and down, and phase
portraits :math:`(\\lambda, \\lambda')` with their Poincaré points.  They draw the
:class:`~hbgear.timedomain.SweepResult` and :class:`~hbgear.timedomain.PhasePortrait`
of :mod:`hbgear.timedomain` by their attributes, without importing it.
"""
from __future__ import annotations

import numpy as np

from ..defaults import PMAX
from ._common import BACKLASH_STYLE, IMPACT_COLORS, IMPACT_LABELS, _axes, _backlash_b

# Marker of each sweep direction: the arrow the sweep went.
DIRECTION_MARKERS = {"up": "^", "down": "v"}
DEFAULT_MARKER = "o"
EXTREME_STYLES = {"up": "-", "down": ":"}  # line style of lam_min / lam_max per direction
POINT_SIZE = 5.0          # marker area (pt^2) of a bifurcation-diagram point: 400 x 64 points stay legible
SECTION_SIZE = 36.0       # marker area of a Poincaré point on a phase portrait ...
SECTION_SIZE_DENSE = 12.0  # ... and when there are more than SECTION_DENSE of them (a torus, chaos)
SECTION_DENSE = PMAX       # the sweep's largest period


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
