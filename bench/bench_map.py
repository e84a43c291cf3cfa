"""State-map throughput: the shooting ``(Omega, alpha)`` map against brute force.

1. The ``shooting`` map of the ``miter7`` preset on ``[1.2, 1.7] x [0.05, 0.55]``
   with ``--workers`` processes (default 2, the 2-core target) at
   ``--n`` x ``--n`` cells (default 21).  Its wall time includes the pool's
   start; its CPU time is the pool's processes' (``RUSAGE_CHILDREN``, reaped when the
   map shuts its pool down) or this process's (``--workers 1``).
2. Brute-force transient integration of the same plane, measured in the same run on a
   regular ``--brute`` x ``--brute`` sub-grid of the map's cells (default 8 x 8 = 64,
   evenly spaced indices, corners included): one :func:`hbgear.timedomain.sweep` per
   cell with the default :class:`~hbgear.timedomain.SweepOptions` (a transient of 600
   periods from the static equilibrium, then period detection up to 32 and the
   metrics), run serially in this process; its 2-worker rate is taken as ``workers``
   times the serial one (ideal scaling, favourable to brute force).
3. Labels: ``--save PATH`` writes the map's labels (``.npz``, compressed: the label
   ``classes`` and each cell's ``index``, with ``omega`` and ``alpha``); ``--reference
   PATH`` compares them with a saved map of the same grid (e.g. made by an older version
   of the package): the number of cells alike and, per reference label class, which
   labels the differing cells have now.  ``bench/reference/`` keeps the labels of the
   101 x 101 and 501 x 501 maps of commit 04af8ac for that comparison.

Prints the wall time, cells per second, CPU per cell, the brute-force time per cell
and its estimate for the whole map, the speed-up, and how many sub-grid cells brute
force labels as the map does (they may differ where attractors coexist: the map
follows the branch swept up from Omega = 1.2, brute force starts from rest at each
cell).

    python bench/bench_map.py [--n 21] [--workers 2] [--brute 8] [--save PATH]
        [--reference PATH] [--no-brute] [--full]

The harmonic-balance ``n/I`` planes have their own bench, ``bench/bench_hb_map.py``
(``--plane alpha --rows 501 --no-per-row`` for a 501 x 501 plane).
"""
import argparse
import collections
import os
import resource
import sys
import time

import numpy as np


from hbgear.maps import MapOptions, state_map  # noqa: E402
from hbgear.model import preset  # noqa: E402
from hbgear.timedomain import SweepOptions, sweep  # noqa: E402

OMEGA_RANGE = (1.2, 1.7)
ALPHA_RANGE = (0.05, 0.55)
TARGETS = {101: 10.0, 501: 240.0}     # wall-time targets on 2 workers, seconds
TARGET_SPEEDUP = 25.0                 # ... and against brute force (wall, ideal x workers)


def brute_label(p):
    if not p.bounded:
        return "unbounded"
    if not p.success:
        return "failed"
    if not p.period:
        return "QP/C"
    return p.label


def map_label(lab):
    return "QP/C" if lab in ("QP", "C", "P") else lab


def label_class(lab):
    """A coarse class of a map label: ``1/1``-like labels by period, QP, C, P, other."""
    lab = str(lab)
    if lab in ("QP", "C", "P"):
        return lab
    if "/" in lab:
        return "period " + lab.split("/", 1)[1]
    return lab


def children_cpu():
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def save_labels(path, label, omega, alpha):
    """Write a map's labels compactly (``.npz``): the label classes and each cell's index."""
    classes, index = np.unique(np.asarray(label, dtype=str), return_inverse=True)
    np.savez_compressed(path, classes=classes, index=index.reshape(np.shape(label)).astype(np.uint16),
                        omega=omega, alpha=alpha)


def load_labels(path):
    """``(label, omega, alpha)`` of a file of :func:`save_labels` (or of the older form with
    a ``label`` array)."""
    ref = np.load(path, allow_pickle=False)
    label = ref["label"] if "label" in ref.files else ref["classes"][ref["index"]]
    return label.astype(str), ref["omega"], ref["alpha"]


def compare(label, ref_path, omega, alpha):
    """Print the agreement of ``label`` with the labels saved at ``ref_path``."""
    ref_label, ref_omega, ref_alpha = load_labels(ref_path)
    if ref_label.shape != label.shape or not (np.allclose(ref_omega, omega)
                                              and np.allclose(ref_alpha, alpha)):
        print(f"reference {ref_path}: another grid ({ref_label.shape}), not compared")
        return
    old, new = ref_label, label.astype(str)
    diff = old != new
    print(f"labels against {ref_path}: {int((~diff).sum())} / {old.size} alike, "
          f"{int(diff.sum())} differ")
    per = collections.defaultdict(collections.Counter)
    for i, j in zip(*np.nonzero(diff)):
        per[old[i, j]][new[i, j]] += 1
    for cls in sorted(per, key=lambda c: -sum(per[c].values())):
        total = int((old == cls).sum())
        moves = ", ".join(f"-> {k} {v}" for k, v in per[cls].most_common())
        print(f"  {cls} ({total} cells): {moves}")
    if diff.sum() and diff.sum() <= 60:
        print("  cells (alpha, Omega, reference -> now): " + "; ".join(
            f"({alpha[i]:.3f}, {omega[j]:.3f}, {old[i, j]} -> {new[i, j]})"
            for i, j in zip(*np.nonzero(diff))))
    for cls in ("QP", "C", "P"):
        was = old == cls
        if was.any():
            print(f"  reference {cls} cells labelled {cls} now: {int((new[was] == cls).sum())}"
                  f" / {int(was.sum())}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=21, help="cells per axis (default 21)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--brute", type=int, default=8,
                    help="brute force on a regular BRUTE x BRUTE sub-grid (default 8)")
    ap.add_argument("--no-brute", action="store_true", help="skip the brute-force baseline")
    ap.add_argument("--save", help="write the map's labels to this .npz")
    ap.add_argument("--reference", help="compare the labels with this .npz (from --save)")
    ap.add_argument("--full", action="store_true",
                    help="MapOptions(observed=False): seeds and Lyapunov runs on the full model "
                         "(default: on the observed system)")
    args = ap.parse_args(argv)
    if args.n < 2 or args.workers < 1 or args.brute < 2 or args.brute > args.n:
        ap.error("--n must be >= 2, --workers >= 1, 2 <= --brute <= --n")
    omega = np.linspace(*OMEGA_RANGE, args.n)
    alpha = np.linspace(*ALPHA_RANGE, args.n)
    model = preset("miter7")
    cells = args.n * args.n
    print(f"miter7 (Omega, alpha) map, {args.n} x {args.n} = {cells} cells, "
          f"{args.workers} workers, Omega {OMEGA_RANGE}, alpha {ALPHA_RANGE}, "
          f"seeds on the {'full model' if args.full else 'observed system'}, "
          f"{time.strftime('%Y-%m-%d %H:%M:%S')}, load average {os.getloadavg()[0]:.2f}")

    c0, p0 = children_cpu(), time.process_time()
    t = time.perf_counter()
    sm = state_map(model, ("omega", omega), ("alpha", alpha), method="shooting",
                   workers=args.workers, options=MapOptions(observed=not args.full))
    t_map = time.perf_counter() - t
    cpu_map = (children_cpu() - c0) if args.workers > 1 else (time.process_time() - p0)
    row_wall = float(np.sum(sm.seconds))
    rate_map = cells / t_map
    print(f"{'':<44}{'seconds':>10}{'cells/s':>10}{'ms/cell':>10}")
    print(f"{'map (wall)':<44}{t_map:>10.2f}{rate_map:>10.1f}{1e3 * t_map / cells:>10.3f}")
    print(f"{'map, CPU of the workers':<44}{cpu_map:>10.2f}{cells / cpu_map:>10.1f}"
          f"{1e3 * cpu_map / cells:>10.3f}")
    print(f"{'map rows, summed wall time in the workers':<44}{row_wall:>10.2f}"
          f"{cells / row_wall:>10.1f}{1e3 * row_wall / cells:>10.3f}")
    sec = np.asarray(sm.seconds)
    print(f"rows: min/median/max {sec.min():.3f}/{np.median(sec):.3f}/{sec.max():.3f} s")
    if args.save:
        save_labels(args.save, sm.label, omega, alpha)
        print(f"labels saved to {args.save}")

    if not args.no_brute:
        idx = np.unique(np.round(np.linspace(0, args.n - 1, args.brute)).astype(int))
        opts = SweepOptions()
        t_cells, c_cells, agree = [], [], 0
        for i in idx:
            system = preset("miter7", alpha=float(alpha[i]))
            for j in idx:
                t, c = time.perf_counter(), time.process_time()
                res = sweep(system, [float(omega[j])], options=opts)
                t_cells.append(time.perf_counter() - t)
                c_cells.append(time.process_time() - c)
                agree += brute_label(res.points[0]) == map_label(str(sm.label[i, j]))
        t_cell, c_cell = float(np.mean(t_cells)), float(np.mean(c_cells))
        brute_map = t_cell * cells / args.workers          # ideal parallel brute force
        print(f"{'brute force, per cell (1 core, wall)':<44}{t_cell:>10.4f}"
              f"{1 / t_cell:>10.1f}{1e3 * t_cell:>10.3f}")
        print(f"{'brute force, per cell (1 core, CPU)':<44}{c_cell:>10.4f}"
              f"{1 / c_cell:>10.1f}{1e3 * c_cell:>10.3f}")
        print(f"{'brute force, whole map (ideal x%d)' % args.workers:<44}{brute_map:>10.2f}"
              f"{args.workers / t_cell:>10.1f}")
        print(f"speed-up map / brute force (wall): {brute_map / t_map:.1f}x; "
              f"CPU per cell brute / map: {c_cell * cells / cpu_map:.1f}x "
              f"(regular {idx.size} x {idx.size} sub-grid, {len(t_cells)} cells, "
              f"min/max {min(t_cells):.3f}/{max(t_cells):.3f} s)")
        print(f"sub-grid cells labelled alike by brute force: {agree}/{len(t_cells)}")
        print(f"target speed-up >= {TARGET_SPEEDUP:.0f}x brute force: "
              f"{'met' if brute_map / t_map >= TARGET_SPEEDUP else 'NOT met'} "
              f"({brute_map / t_map:.1f}x)")
    labels = {lab: int((sm.label == lab).sum()) for lab in sm.labels()}
    print("labels: " + ", ".join(f"{k} {v}" for k, v in sorted(labels.items(),
                                                                key=lambda kv: -kv[1])))
    if args.reference:
        compare(sm.label, args.reference, omega, alpha)
    if args.n in TARGETS:
        lim = TARGETS[args.n]
        print(f"target {args.n} x {args.n} <= {lim:.0f} s: "
              f"{'met' if t_map <= lim else 'NOT met'} ({t_map:.1f} s)")
    else:
        print(f"extrapolated 101 x 101 at this rate: {101 * 101 / rate_map:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
