"""Frequency-response curves of the 7-DOF miter gear, ``miter7`` preset, alpha = 0.2.

The curves the ``n/I`` design planes of
*Solution Domain Boundary Structure for Dynamic Characteristic Analysis of Miter
Gear Systems* are read from: the extremes
``lam_max`` and ``lam_min`` of the dynamic transmission error against
``Omega`` in [0.2, 2.5] (preset ``miter7``, ``k = 1 + 0.2 cos(Omega tau)``),
by the describing function (mean + first harmonic) and by AFT
harmonic balance with H = 15, overlaid on one Axes. Stable parts are solid,
unstable parts dashed, the colour is the impact state (green: no impact,
blue: single-sided); folds and bifurcations are marked. The DF curve is drawn
wide and pale beneath the AFT one.

Writes ``out/frc_hb_alpha0.2.png`` next to this script and prints, per method,
the number of points, the folds and the other special points, and the time.

    python examples/fig_frc.py [--out DIR]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from hbgear import frequency_response, plots
from hbgear.model import preset

ALPHA = 0.2                  # mesh-stiffness modulation of the figure
OMEGA_RANGE = (0.2, 2.5)     # the Omega range of the n/I planes
HARMONICS = 15               # AFT truncation
OUT = Path(__file__).resolve().parent / "out"
DF_STYLE = dict(alpha=0.35, linewidth=4.0)   # the DF curve: a pale band under the AFT one


def summary(name, result, seconds):
    folds = ", ".join(f"{sp.p:.4f}" for sp in result.folds) or "none"
    others = ", ".join(f"{sp.kind} {sp.p:.4f}" for sp in result.special_points if sp.kind != "fold")
    return (f"{name}: {result.omega.size} points in {seconds:.2f} s ({result.message})\n"
            f"  folds at Omega = {folds}\n  other special points: {others or 'none'}\n"
            f"  n/I at Omega = 1.40: {result.state_at(1.40)[0]}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT, help=f"output folder (default {OUT})")
    args = parser.parse_args(argv)
    system = preset("miter7", alpha=ALPHA)
    runs = {}
    methods = (("DF", dict(method="df")), (f"AFT H={HARMONICS}", dict(method="aft", harmonics=HARMONICS)))
    for name, kw in methods:
        t0 = time.perf_counter()
        runs[name] = (frequency_response(system, OMEGA_RANGE, throw=False, **kw),
                      time.perf_counter() - t0)
        print(summary(name, *runs[name]))
    ax = None
    for k, (name, (result, _)) in enumerate(runs.items()):
        before = len(ax.lines) if ax is not None else 0
        ax = plots.frc(result, ax=ax, quantity="both", label=name,
                       title=rf"miter7 preset, $\alpha$ = {ALPHA}: DF (wide, pale) and AFT, "
                             rf"H = {HARMONICS}")
        if k == 0:
            for line in ax.lines[before:]:
                if line.get_gid() == "frc":
                    line.set(**DF_STYLE)
    ax.legend(fontsize=7, loc="lower left", ncol=2)    # below lam = b the plane is empty
    path = plots.save(ax, args.out / f"frc_hb_alpha{ALPHA}.png")
    print(f"wrote {path}")
    import matplotlib.pyplot as plt
    plt.close(ax.figure)


if __name__ == "__main__":
    main()
