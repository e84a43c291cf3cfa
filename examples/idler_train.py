"""The pinion-idler-gear train (preset ``idler``): its FRC on both meshes and its I/P map.

Two meshes in series (pinion - idler - gear), each with its own mesh stiffness
``k_j = 1 + alpha cos(Omega tau - (j - 1) phi)`` and transmission error, the free
rotation of the train removed by the model builder (``derivations/04_idler_train.ipynb``).
The script draws

- the AFT frequency response (H = 15) over ``Omega`` in [0.3, 3.0]: ``lam_max`` and
  ``lam_min`` of mesh 1 and of mesh 2 side by side (stable solid, unstable dashed,
  coloured by the train's impact state, the most severe of its two meshes);
- the ``I/P`` map of the train over ``(Omega, alpha)`` by CPNF cell mapping, with its
  NMDC (of mesh 1) next to it.

Writes ``out/idler_frc.png`` and ``out/idler_map.png`` next to this script and prints
the special points of the FRC and the labels of the map.  The default map grid is
small (``--points 9``: 9 x 9 cells, about half a minute); ``--points 41`` draws a
finer chart.

    python examples/idler_train.py [--points N] [--workers W] [--out DIR]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hbgear import frequency_response, plots, state_map
from hbgear.model import preset

OMEGA_RANGE = (0.3, 3.0)     # the FRC: both linear modes (0.91 and 2.42) and beyond
MAP_OMEGA = (0.4, 2.6)       # the map's Omega axis
MAP_ALPHA = (0.05, 0.5)      # the map's stiffness-modulation axis
HARMONICS = 15               # AFT truncation
OUT = Path(__file__).resolve().parent / "out"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=9, help="map cells per axis (default 9)")
    parser.add_argument("--workers", type=int, default=1, help="map processes (default 1)")
    parser.add_argument("--out", type=Path, default=OUT, help=f"output folder (default {OUT})")
    args = parser.parse_args(argv)
    if args.points < 2:
        parser.error(f"--points must be >= 2, got {args.points}")
    import matplotlib.pyplot as plt

    system = preset("idler")
    t0 = time.perf_counter()
    res = frequency_response(system, OMEGA_RANGE, harmonics=HARMONICS, throw=False)
    print(f"FRC: {res.omega.size} points in {time.perf_counter() - t0:.1f} s ({res.message})")
    print("  special points: " + ", ".join(f"{sp.kind} {sp.p:.4f}" for sp in res.special_points))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for j, ax in enumerate(axes):
        plots.frc(res, ax=ax, quantity="both", mesh=j,
                  title=f"idler train, mesh {j + 1} ({system.meshes[j].name}): AFT, H = {HARMONICS}")
        ax.set_ylabel(rf"$\lambda_{j + 1}$")
    path = plots.save(fig, args.out / "idler_frc.png")
    print(f"wrote {path}")
    plt.close(fig)

    omega = np.linspace(*MAP_OMEGA, args.points)
    alpha = np.linspace(*MAP_ALPHA, args.points)
    t0 = time.perf_counter()
    sm = state_map(system, ("omega", omega), ("alpha", alpha), workers=args.workers)
    print(f"I/P map: {args.points} x {args.points} cells in {time.perf_counter() - t0:.1f} s; "
          f"labels {sm.labels()}")
    fig = plots.chart(sm, fields=("label", "nmdc"),
                      title="idler train: I/P of the train (most severe mesh), NMDC of mesh 1")
    path = plots.save(fig, args.out / "idler_map.png")
    print(f"wrote {path}")
    plt.close(fig)


if __name__ == "__main__":
    main()
