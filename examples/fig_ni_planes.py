"""The four ``n/I`` design planes of *Solution Domain Boundary Structure for Dynamic
Characteristic Analysis of Miter Gear Systems* by harmonic balance.

The ``miter7`` preset over ``Omega`` in [0.2, 2.5] against each of the paper's four
design parameters:

===========  ============  ===============
plane        parameter     range
===========  ============  ===============
Omega x b    b (backlash)  [0.1, 1.5]
Omega x a    alpha         [0, 0.6]
Omega x f_e  f_e           [0, 0.5]
Omega x f_m  f_m           [0.1, 1.0]
===========  ============  ===============

Each row of a plane is one AFT frequency response (:func:`hbgear.frequency_response`,
monodromy stability, stability changes bisected, unbounded branches stopped), and
each cell's label ``n/I`` gives the number of stable solutions at that ``Omega`` and
their impact states (``2/1-0``: two stable solutions, one impacting once per period,
one not; ``unknown`` where the row's curve does not cover ``Omega``;
:mod:`hbgear.maps.rows`).
Writes next to this script::

    out/ni_<param>.png          the n/I map of each plane
    out/ni_<param>_store_NXxNY/  its store (one file per row; a rerun resumes)

and prints the labels of each plane with their share of the cells.

    python examples/fig_ni_planes.py [--omega-points N] [--points M | --full] [--workers 2]
        [--planes b,alpha,f_e,f_m] [--out DIR]

The default 231 x 15 cells per plane takes a few minutes on 2 cores;
``--full`` is 501 x 501 per plane.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hbgear import plots
from hbgear.maps import state_map
from hbgear.model import preset

OMEGA_RANGE = (0.2, 2.5)
PLANES = {"b": (0.1, 1.5), "alpha": (0.0, 0.6), "f_e": (0.0, 0.5), "f_m": (0.1, 1.0)}
DEFAULT_OMEGA_POINTS = 231
DEFAULT_POINTS = 15
FULL_POINTS = 501
OUT = Path(__file__).resolve().parent / "out"


def summary(sm):
    total = sm.label.size
    counts = sorted(((int((sm.label == lab).sum()), lab) for lab in sm.labels()), reverse=True)
    return ", ".join(f"{lab} {100.0 * c / total:.0f} %" for c, lab in counts[:8])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--omega-points", type=int, default=DEFAULT_OMEGA_POINTS,
                    help=f"cells along Omega (default {DEFAULT_OMEGA_POINTS})")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--points", type=int, default=DEFAULT_POINTS,
                   help=f"cells along the second parameter (default {DEFAULT_POINTS})")
    g.add_argument("--full", action="store_true", help=f"{FULL_POINTS} x {FULL_POINTS} per plane")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--planes", default=",".join(PLANES),
                    help="comma-separated parameters among " + ", ".join(PLANES))
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    nw = FULL_POINTS if args.full else args.omega_points
    ny = FULL_POINTS if args.full else args.points
    if nw < 2 or ny < 1:
        ap.error(f"need at least 2 Omega cells and 1 parameter value, got {nw} and {ny}")
    names = [p.strip() for p in args.planes.split(",") if p.strip()]
    bad = [p for p in names if p not in PLANES]
    if bad:
        ap.error(f"--planes: unknown {bad}; choose among {list(PLANES)}")
    omega = np.linspace(*OMEGA_RANGE, nw)
    for name in names:
        values = np.linspace(*PLANES[name], ny)
        store = args.out / f"ni_{name}_store_{nw}x{ny}"

        def progress(done, total):
            print(f"\r  {name}: rows {done}/{total}", end="", flush=True)

        t = time.perf_counter()
        sm = state_map(preset("miter7"), ("omega", omega), (name, values), method="harmonic_balance",
                       workers=args.workers, store=store, resume=True, progress=progress)
        print()
        path = plots.save(plots.label_map(sm, title=f"miter7 preset: n/I on Omega x {name}, "
                                                    f"{nw} x {ny} cells"),
                          args.out / f"ni_{name}.png")
        print(f"Omega x {name}: {nw} x {ny} cells in {time.perf_counter() - t:.1f} s; "
              f"{summary(sm)}")
        failed = int((sm.label == "failed").sum())
        if failed:
            print(f"  {failed} cells in rows whose frequency response failed")
        unknown = int((sm.n < 0).sum())
        if unknown:
            print(f"  {unknown} cells 'unknown': Omega not covered by the row's curve "
                  f"(a branch stopped early; the reason is in the store's frc_message)")
        print(f"  figure: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
