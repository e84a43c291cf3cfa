"""Plots of frequency-response curves (:class:`~hbgear.frc.FRCResult`): stable and
unstable parts, impact states, folds and bifurcations.
"""
from __future__ import annotations

import numpy as np

from ._common import BACKLASH_STYLE, IMPACT_COLORS, IMPACT_LABELS, SPECIAL_MARKERS, _axes



def frc(result, ax=None, *, quantity="lam_max", b=None, title=None, label=None, mesh=0):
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
    mesh : int
        Which mesh's ``lam`` of a train (its index in the model's meshes); the colour
        is still the train's impact state.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    w = np.asarray(result.omega)
    lo, hi = result.lam_min, result.lam_max
    if mesh:
        count = 0 if result.mesh_lam_min is None else result.mesh_lam_min.shape[1]
        if not 0 <= mesh < count:
            raise ValueError(f"mesh must be in [0, {count}) for this result, got {mesh!r}")
        lo, hi = result.mesh_lam_min[:, mesh], result.mesh_lam_max[:, mesh]
    names = {"lam_max": [hi], "lam_min": [lo], "both": [hi, lo]}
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
