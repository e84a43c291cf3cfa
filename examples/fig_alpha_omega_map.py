"""The ``(Omega, alpha)`` design chart: the ``I/P`` map and its NMDC, BMDC and DLC
companions, as in *Parametric Solution Domain Structures for Bifurcation and Non-Meshing Dynamic
Characteristics of Miter Gear Systems*.

The ``miter7`` preset on ``Omega`` in [1.2, 1.7] and ``alpha`` in [0.05, 0.55],
mapped by CPNF cell mapping (:func:`hbgear.maps.state_map`, swept up in
``Omega`` row by row) on two worker processes. Writes next to this script::

    out/alpha_omega_label.png    the I/P map with the bifurcation points
    out/alpha_omega_nmdc.png     non-meshing duration coefficient
    out/alpha_omega_bmdc.png     back-meshing duration coefficient
    out/alpha_omega_dlc.png      dynamic load coefficient
    out/alpha_omega_slices.png   the three metrics against Omega at alpha = 0.2 and 0.4
    out/alpha_omega_store_NXxNY/ the map's store (one file per row)

The store is resumed, so a rerun (or a run after an interruption) only
computes the missing rows. The summary printed (dominant labels, the largest
NMDC, BMDC and DLC and where) compares with the paper's findings: NMDC ~0.55 near
grazing in the 1/1 regions, BMDC ~0.38 in the 2/1 regions, DLC ~2.8 in the
2/N regions.

    python examples/fig_alpha_omega_map.py [--points N | --full] [--workers 2] [--out DIR]

The default 101 x 101 takes one to two minutes on 2 cores; ``--full`` is the
paper's 501 x 501 (BENCHMARKS.md gives the time on 2 cores; a cluster runs it
through ``hbgear map --scheduler``).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hbgear import plots
from hbgear.maps import state_map
from hbgear.model import preset

OMEGA_RANGE = (1.2, 1.7)
ALPHA_RANGE = (0.05, 0.55)
DEFAULT_POINTS = 101
FULL_POINTS = 501
SLICES = (0.2, 0.4)
OUT = Path(__file__).resolve().parent / "out"
CLAIMS = {"nmdc": "~0.55 near grazing in 1/1 regions", "bmdc": "~0.38 in 2/1 regions",
          "dlc": "~2.8 in 2/N regions"}


def summary(sm):
    lines = []
    total = sm.label.size
    counts = sorted(((int((sm.label == lab).sum()), lab) for lab in sm.labels()), reverse=True)
    lines.append("dominant labels: " + ", ".join(f"{lab} {100.0 * c / total:.0f} %"
                                                 for c, lab in counts[:8]))
    for field in ("nmdc", "bmdc", "dlc"):
        v = np.asarray(getattr(sm, field), dtype=float)
        if not np.any(np.isfinite(v)):
            lines.append(f"max {field.upper()}: no periodic cell")
            continue
        if np.nanmax(v) == 0:
            lines.append(f"max {field.upper()} = 0 in every periodic cell; paper: {CLAIMS[field]}")
            continue
        i, j = np.unravel_index(np.nanargmax(v), v.shape)
        lines.append(f"max {field.upper()} = {v[i, j]:.3f} at Omega = {sm.x[j]:.4f}, "
                     f"alpha = {sm.y[i]:.4f} (label {sm.label[i, j]}); paper: {CLAIMS[field]}")
    # the largest value inside the regions the paper names (I/P from the cells' arrays)
    regions = {"nmdc": ("1/1", (sm.impact == 1) & (sm.period == 1)),
               "bmdc": ("2/1", (sm.impact == 2) & (sm.period == 1)),
               "dlc": ("2/N", sm.impact == 2)}
    for field, (name, mask) in regions.items():
        v = np.where(mask, np.asarray(getattr(sm, field), dtype=float), np.nan)
        if np.any(np.isfinite(v)):
            lines.append(f"  max {field.upper()} in the {name} cells: {np.nanmax(v):.3f} "
                         f"({int(mask.sum())} cells)")
        else:
            lines.append(f"  no {name} cells for {field.upper()}")
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--points", type=int, default=DEFAULT_POINTS, help=f"cells per axis (default {DEFAULT_POINTS})")
    g.add_argument("--full", action="store_true", help=f"the paper's {FULL_POINTS} x {FULL_POINTS}")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    n = FULL_POINTS if args.full else args.points
    if n < 2:
        ap.error(f"--points must be >= 2, got {n}")
    omega = np.linspace(*OMEGA_RANGE, n)
    alpha = np.linspace(*ALPHA_RANGE, n)
    store = args.out / f"alpha_omega_store_{n}x{n}"

    def progress(done, total):
        print(f"\r  rows {done}/{total}", end="", flush=True)

    t = time.perf_counter()
    sm = state_map(preset("miter7"), ("omega", omega), ("alpha", alpha), method="shooting",
                   workers=args.workers, store=store, resume=True, progress=progress)
    print()
    elapsed = time.perf_counter() - t
    print(f"miter7 (Omega, alpha) map, {n} x {n} cells in {elapsed:.1f} s "
          f"({args.workers} workers; store {store})")
    title = f"miter7 preset: I/P map, {n} x {n} cells"
    paths = [plots.save(plots.label_map(sm, title=title), args.out / "alpha_omega_label.png")]
    for field in ("nmdc", "bmdc", "dlc"):
        paths.append(plots.save(plots.metric_map(sm, field), args.out / f"alpha_omega_{field}.png"))
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(SLICES), 1, figsize=(7.0, 3.2 * len(SLICES)),
                             constrained_layout=True, sharex=True)
    for ax, a in zip(np.atleast_1d(axes), SLICES):
        plots.map_slice(sm, a, ax=ax)
    paths.append(plots.save(fig, args.out / "alpha_omega_slices.png"))
    plt.close("all")
    for line in summary(sm):
        print(line)
    for p in paths:
        print(f"  figure: {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
