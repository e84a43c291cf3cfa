"""Phase portraits and Poincaré maps of the 7-DOF miter gear (``miter7``) at chosen points.

Reproduces the phase portraits and Poincaré maps of the brute-force validation
(section 4.3) of *Parametric Solution Domain Structures for Bifurcation and Non-Meshing Dynamic
Characteristics of Miter Gear Systems*, which go with the bifurcation diagrams of
``fig_bifurcation_alpha.py``: the trajectory ``(lam, lam')`` after a transient,
with the Poincaré points ``tau = nT`` on top, at

- alpha = 0.2: Omega = 1.25 (not periodic), 1.5 and 1.65 (period 1);
- alpha = 0.4: Omega = 1.3 and 1.47 (not periodic), 1.6 (period 1).

Each point starts from the static equilibrium, so where attractors coexist it
may land on a different one than a sweep does. Writes
``out/phase_portraits.png`` (all panels) next to this script.

Run ``python examples/fig_phase_portraits.py [--periods N] [--transient N] [--out DIR]``.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

from hbgear import plots
from hbgear.model import preset
from hbgear.timedomain import phase_portrait

POINTS = ((0.2, 1.25), (0.2, 1.5), (0.2, 1.65), (0.4, 1.3), (0.4, 1.47), (0.4, 1.6))  # (alpha, Omega)
PERIODS = 200        # Poincaré points drawn: enough to show a torus or a strange attractor
TRANSIENT = 600      # periods discarded first (the sweep's default, hbgear.timedomain.sweep)
OUT = Path(__file__).resolve().parent / "out"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, default=PERIODS,
                        help=f"periods recorded after the transient (default {PERIODS})")
    parser.add_argument("--transient", type=int, default=TRANSIENT,
                        help=f"periods discarded first (default {TRANSIENT})")
    parser.add_argument("--out", type=Path, default=OUT, help=f"output folder (default {OUT})")
    args = parser.parse_args(argv)
    ncols = 3
    nrows = (len(POINTS) + ncols - 1) // ncols
    fig, axes = plt.subplots(nrows, ncols, figsize=(13, 4.2 * nrows), constrained_layout=True)
    for ax, (alpha, omega) in zip(axes.flat, POINTS):
        pp = phase_portrait(preset("miter7", alpha=alpha), omega, transient=args.transient,
                            periods=args.periods)
        period = pp.period if pp.period else "-"
        plots.phase_portrait(pp, ax, title=rf"$\alpha$ = {alpha}, $\Omega$ = {omega}: P = {period}")
        print(f"alpha = {alpha}, Omega = {omega}: P = {period}, "
              f"lam in [{pp.lam.min():.3f}, {pp.lam.max():.3f}]")
    for ax in list(axes.flat)[len(POINTS):]:
        ax.set_visible(False)
    path = plots.save(fig, args.out / "phase_portraits.png")
    print(f"wrote {path}")
    plt.close(fig)


if __name__ == "__main__":
    main()
