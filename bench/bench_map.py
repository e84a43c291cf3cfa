"""State-map throughput: the shooting ``(Omega, alpha)`` map against brute force.

1. The ``shooting`` map of the ``miter7`` preset on ``[1.2, 1.7] x [0.05, 0.55]``
   with ``--workers`` processes (default 2, the 2-core target) at
   ``--n`` x ``--n`` cells (default 21; ``--n 101`` has a target of
   at most 60 s).
2. Brute-force transient integration of the same cells, measured in the same
   run on a random sample of ``--sample`` cells (default 20): one
   :func:`hbgear.timedomain.sweep` per cell with the default
   :class:`~hbgear.timedomain.SweepOptions` (a transient of 600 periods from the
   static equilibrium, then period detection up to 32 and the metrics), run
   serially; its 2-worker rate is taken as ``workers`` times the serial one
   (ideal scaling, favourable to brute force).

Prints a table: wall time, cells per second, the brute-force estimate for the
whole map and the speed-up, and how many sampled cells brute force labels as
the map does (they may differ where attractors coexist: the map follows the
branch swept up from Omega = 1.2, brute force starts from rest at each cell).

    python bench/bench_map.py [--n 21] [--workers 2] [--sample 20] [--seed 0]
"""
import argparse
import sys
import time

import numpy as np


from hbgear.maps import state_map  # noqa: E402
from hbgear.model import preset  # noqa: E402
from hbgear.timedomain import SweepOptions, sweep  # noqa: E402

OMEGA_RANGE = (1.2, 1.7)
ALPHA_RANGE = (0.05, 0.55)


def brute_label(p):
    if not p.success:
        return "failed"
    if not p.period:
        return "QP/C"
    return p.label


def map_label(lab):
    return "QP/C" if lab in ("QP", "C", "P") else lab


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=21, help="cells per axis (default 21)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sample", type=int, default=20, help="cells integrated by brute force")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    if args.n < 2 or args.workers < 1 or args.sample < 1:
        ap.error("--n must be >= 2, --workers and --sample >= 1")
    omega = np.linspace(*OMEGA_RANGE, args.n)
    alpha = np.linspace(*ALPHA_RANGE, args.n)
    model = preset("miter7")
    cells = args.n * args.n

    t = time.perf_counter()
    sm = state_map(model, ("omega", omega), ("alpha", alpha), method="shooting",
                   workers=args.workers)
    t_map = time.perf_counter() - t
    row_cpu = float(np.sum(sm.seconds))

    rng = np.random.default_rng(args.seed)
    picks = rng.choice(cells, size=min(args.sample, cells), replace=False)
    opts = SweepOptions()
    t_cells, agree = [], 0
    for k in picks:
        i, j = divmod(int(k), args.n)
        system = preset("miter7", alpha=float(alpha[i]))
        t = time.perf_counter()
        res = sweep(system, [float(omega[j])], options=opts)
        t_cells.append(time.perf_counter() - t)
        agree += brute_label(res.points[0]) == map_label(str(sm.label[i, j]))
    t_cell = float(np.mean(t_cells))
    brute_map = t_cell * cells / args.workers          # ideal parallel brute force
    rate_map = cells / t_map
    rate_brute = args.workers / t_cell

    labels = {lab: int((sm.label == lab).sum()) for lab in sm.labels()}
    print(f"miter7 (Omega, alpha) map, {args.n} x {args.n} = {cells} cells, "
          f"{args.workers} workers, Omega {OMEGA_RANGE}, alpha {ALPHA_RANGE}")
    print(f"{'':<38}{'seconds':>10}{'cells/s':>10}")
    print(f"{'map (wall)':<38}{t_map:>10.2f}{rate_map:>10.2f}")
    print(f"{'map rows, summed CPU':<38}{row_cpu:>10.2f}{cells / row_cpu:>10.2f}")
    print(f"{'brute force, per cell (1 core)':<38}{t_cell:>10.3f}{1 / t_cell:>10.2f}")
    print(f"{'brute force, whole map (ideal x%d)' % args.workers:<38}{brute_map:>10.2f}"
          f"{rate_brute:>10.2f}")
    print(f"speed-up map / brute force: {brute_map / t_map:.1f}x "
          f"(brute-force cells sampled: {len(picks)}, "
          f"min/max {min(t_cells):.3f}/{max(t_cells):.3f} s)")
    print(f"sampled cells labelled alike by brute force: {agree}/{len(picks)}")
    print("labels: " + ", ".join(f"{k} {v}" for k, v in sorted(labels.items(), key=lambda kv: -kv[1])))
    if args.n == 101:
        print(f"target 101 x 101 <= 60 s: {'met' if t_map <= 60 else 'NOT met'} ({t_map:.1f} s)")
    else:
        print(f"extrapolated 101 x 101 at this rate: {101 * 101 / rate_map:.0f} s (target 60 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
