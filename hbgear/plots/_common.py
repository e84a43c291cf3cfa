"""What the figures of :mod:`hbgear.plots` share: the lazy import of matplotlib, the
impact-state colours, the figure size, the backlash lines and :func:`save`.

Nothing here imports matplotlib at module level: :func:`_pyplot` imports
``matplotlib.pyplot`` on the first figure drawn, and when no backend was chosen and
there is no display, selects the non-interactive "Agg" backend first.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

# Colour of each impact state I (0, 1, 2: hbgear.metrics), fixed so figures compare at a glance:
# green = teeth stay in mesh, blue = single-sided impact, red = back flanks touch;
# grey = no impact state (failed integration, model without backlash).
IMPACT_COLORS = {0: "#2ca02c", 1: "#1f77b4", 2: "#d62728", -1: "#7f7f7f"}
IMPACT_LABELS = {0: "0: no impact", 1: "1: single-sided", 2: "2: double-sided",
                 -1: "no impact state"}
FIGSIZE = (7.0, 4.5)      # inches; 150 dpi gives ~1000 x 700 px
DPI = 150
BACKLASH_STYLE = dict(color="k", linestyle="--", linewidth=0.8, gid="backlash")
# Marker of each kind of special point on an FRC or a map (SN/fold, PD, NS, grazing).
SPECIAL_MARKERS = {"fold": "o", "sn": "o", "pd": "s", "ns": "D", "grazing": "x"}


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
