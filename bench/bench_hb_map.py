"""Throughput of the harmonic-balance ``n/I`` planes (target: 501 x 501 in at most 30 s,
2 workers).

1. ``state_map(preset("miter7"), ("omega", grid), (param, values),
   method="harmonic_balance")`` of one
   of the four ``n/I`` planes (``--plane``, default ``alpha``) with ``--omega``
   Omega cells over [0.2, 2.5] (default 501) and ``--rows`` values of the second
   parameter spread over its range (default 24), with ``--workers`` processes
   (default 2).  The wall time includes starting the pool.  Rows/s and the
   extrapolated time of the 501-row plane (``501 / rows`` times the wall time) are
   reported, with the labels' shares and the rows whose FRC did not succeed.
2. Per-row timing in this process (one core): the median and the slowest row.
3. Unless ``--no-check``: a comparison on ``--sample`` random cells (default 20): at
   each, the number of stable solutions of a fine FRC (H = 15, steps 8x finer, a local
   continuation over Omega +- 0.05 with monodromy stability) against the map's ``n``.
   It is a consistency check of the map's rows (the same harmonic balance, finer), not
   an independent one: a local FRC can miss a branch that the map's full-range rows
   find (alpha = 0.42, Omega = 0.5); the independent check is the time-domain census of
   ``tests/test_crosscheck_ni.py``.  Its time is reported too.
4. With ``--save FILE`` the map's ``label``, ``n`` and ``impact`` arrays go to ``FILE``
   (``.npz``), and with ``--compare FILE`` the cells whose label, ``n`` or impact state
   differ from a saved run's are listed: the check that a change of the code leaves the
   labels alone (run once on each tree, the same arguments).

    python bench/bench_hb_map.py [--plane alpha] [--omega 501] [--rows 24] [--workers 2]
        [--sample 20] [--seed 0] [--no-check] [--save FILE] [--compare FILE]
"""
import argparse
import os
import time

import numpy as np


from hbgear import FRCOptions, frequency_response  # noqa: E402
from hbgear.continuation import ContinuationOptions  # noqa: E402
from hbgear.maps import state_map  # noqa: E402
from hbgear.maps.rows import RowTask, hb_row  # noqa: E402
from hbgear.maps.options import MapOptions  # noqa: E402
from hbgear.model import preset  # noqa: E402

OMEGA_RANGE = (0.2, 2.5)
PLANES = {"b": (0.1, 1.5), "alpha": (0.0, 0.6), "f_e": (0.0, 0.5), "f_m": (0.1, 1.0)}
FULL = 501
FINE = FRCOptions(stability="monodromy", continuation=ContinuationOptions(
    ds=0.002, ds_min=1e-8, ds_max=0.01, max_steps=20000, tol=1e-10))
FINE_HARMONICS = 15
FINE_HALF_WIDTH = 0.05


def shares(labels):
    vals, counts = np.unique(labels, return_counts=True)
    order = np.argsort(-counts)
    return ", ".join(f"{vals[i]} {100.0 * counts[i] / labels.size:.1f} %" for i in order[:8])


def compare(ref, sm, omega, values, plane):
    """Print the cells whose label, ``n`` or impact state differ from the saved run ``ref``."""
    if ref["label"].shape != sm.label.shape or not np.allclose(ref["values"], values):
        print(f"--compare: the saved run has another grid ({ref['label'].shape})")
        return
    diff = np.argwhere((ref["label"] != np.asarray(sm.label, dtype=str)) | (ref["n"] != sm.n)
                       | (ref["impact"] != sm.impact))
    print(f"against the saved run: {len(diff)} of {sm.label.size} cells differ")
    for i, j in diff:
        print(f"  {plane} = {values[i]:.4g}, Omega = {omega[j]:.4f}: "
              f"{ref['label'][i, j]} -> {sm.label[i, j]}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--plane", default="alpha", choices=sorted(PLANES))
    ap.add_argument("--omega", type=int, default=FULL, help=f"Omega cells (default {FULL})")
    ap.add_argument("--rows", type=int, default=24, help="values of the second parameter")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sample", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-check", action="store_true", help="skip the fine-FRC comparison")
    ap.add_argument("--no-per-row", action="store_true",
                    help="skip the per-row timing in one process (for --rows 501)")
    ap.add_argument("--save", metavar="FILE", help="save label, n and impact (.npz)")
    ap.add_argument("--compare", metavar="FILE", help="list the cells that differ from a saved run")
    args = ap.parse_args(argv)
    if args.omega < 2 or args.rows < 1 or args.workers < 1 or args.sample < 1:
        ap.error("need --omega >= 2 and --rows, --workers, --sample >= 1")
    model = preset("miter7")
    omega = np.linspace(*OMEGA_RANGE, args.omega)
    values = np.linspace(*PLANES[args.plane], args.rows)
    print(f"miter7 preset, Omega x {args.plane}: {args.omega} x {args.rows} cells, "
          f"{args.workers} workers, {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}")

    t = time.perf_counter()
    sm = state_map(model, ("omega", omega), (args.plane, values), method="harmonic_balance",
                   workers=args.workers)
    wall = time.perf_counter() - t
    rate = args.rows / wall
    print(f"\nstate_map wall time {wall:.2f} s: {rate:.2f} rows/s, "
          f"{sm.label.size / wall:.0f} cells/s")
    print(f"extrapolated {FULL} x {FULL} ({FULL} rows of {args.omega} cells): "
          f"{FULL / rate:.1f} s (target 30 s)")
    print(f"labels: {shares(sm.label)}")
    unknown = int(np.sum(sm.n < 0))
    if unknown:
        print(f"cells labelled unknown (Omega not covered by the curve): {unknown}")
    if args.save:
        np.savez(args.save, label=np.asarray(sm.label, dtype=str), n=sm.n, impact=sm.impact,
                 omega=omega, values=values)
    if args.compare:
        compare(np.load(args.compare), sm, omega, values, args.plane)

    opts = MapOptions()
    per_row, notes = [], []
    for i, v in enumerate([] if args.no_per_row else values):
        task = RowTask(model.builder, model.params, "omega", tuple(omega), args.plane, float(v),
                       "harmonic_balance", "up", opts, i)
        t = time.perf_counter()
        row = hb_row(task)
        per_row.append(time.perf_counter() - t)
        if not bool(row["frc_success"]):
            notes.append(f"{args.plane} = {v:.4g}")
    per_row = np.array(per_row)
    if per_row.size:
        print(f"\none core, per row: median {np.median(per_row):.3f} s, mean {per_row.mean():.3f} s, "
              f"slowest {per_row.max():.3f} s at {args.plane} = {values[int(np.argmax(per_row))]:.4g}; "
              f"2-worker ideal for {FULL} rows: {FULL * per_row.mean() / 2:.1f} s")
    if notes:
        print(f"rows whose FRC did not succeed (message in the store; cells outside "
              f"FRCResult.unresolved keep their labels): {', '.join(notes)}")

    if args.no_check:
        return 0
    rng = np.random.default_rng(args.seed)
    cells = rng.choice(sm.label.size, size=min(args.sample, sm.label.size), replace=False)
    t = time.perf_counter()
    bad, uncovered = [], []
    for c in cells:
        i, j = divmod(int(c), omega.size)
        w = float(omega[j])
        lo, hi = max(w - FINE_HALF_WIDTH, 0.01), w + FINE_HALF_WIDTH
        ref = frequency_response(preset("miter7", **{args.plane: float(values[i])}), (lo, hi),
                                 method="aft", harmonics=FINE_HARMONICS, options=FINE, throw=False)
        label, states = ref.state_at(w)
        if states is None:      # the fine local FRC does not cover Omega (an asymptote nearby)
            uncovered.append(f"{args.plane}={values[i]:.4g} Omega={w:.4f}: map {sm.label[i, j]}")
            continue
        if len(states) != sm.n[i, j]:
            bad.append(f"{args.plane}={values[i]:.4g} Omega={w:.4f}: map {sm.label[i, j]}, fine {label}")
    check = time.perf_counter() - t
    print(f"\nfine-FRC check (H = {FINE_HARMONICS}, 8x finer steps) at {cells.size} random cells: "
          f"{cells.size - len(bad) - len(uncovered)} agree on n, {len(bad)} differ, "
          f"{len(uncovered)} not covered by the fine FRC, {check:.1f} s ({check / cells.size:.2f} s per cell; "
          f"for the whole map {check / cells.size * sm.label.size / args.workers:.0f} s on "
          f"{args.workers} workers, {check / cells.size * sm.label.size / wall:.0f}x the map)")
    for line in bad:
        print("  differs:", line)
    for line in uncovered:
        print("  not covered by the fine FRC (no reference):", line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
