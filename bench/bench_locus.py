"""One bifurcation locus against one state-map row, on the 7-DOF miter gear (``cpnf``).

Prints, in one run: the time of the fold locus of the 1/1 branch across alpha in
[0.05, 0.55] (start near Omega = 1.42, alpha = 0.1), by shooting and by HB (AFT, H = 15),
and of the grazing locus (lam_min = +b) by shooting; and the time of one shooting map row
of 101 cells over Omega in [1.2, 1.7] at alpha = 0.3 (:func:`hbgear.maps.rows.compute_row`,
the default MapOptions).  Each is the best of ``--repeats`` after a warm-up (compilation).

With ``--map N``: also an N x N shooting map of Omega in [1.2, 1.7], alpha in [0.05, 0.55]
with ``MapOptions(locate=True)`` and ``curves=True`` on ``--workers`` processes, and, for
every curve, the rows where it and the cell boundaries disagree by more than one cell
(:func:`hbgear.maps.curves.curve_disagreement`).

    OPENBLAS_NUM_THREADS=1 python bench/bench_locus.py
    OPENBLAS_NUM_THREADS=1 python bench/bench_locus.py --repeats 1 --map 101 --workers 2
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from hbgear.loci import bifurcation_curve
from hbgear.maps import MapOptions, RowTask, compute_row
from hbgear.model import preset


def best(fn, repeats):
    fn()
    out = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        res = fn()
        out = min(out, time.perf_counter() - t)
    return out, res


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--map", type=int, default=0, help="also an N x N map with curves")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    m = preset("cpnf")
    second = ("alpha", (0.05, 0.55))
    rows = []
    for label, kw in (("fold, shooting", dict(kind="fold")),
                      ("fold, hb H=15", dict(kind="fold", method="hb", harmonics=15)),
                      ("grazing lam_min=+b, shooting", dict(kind="grazing", extreme="lam_min",
                                                            boundary="+b"))):
        t, r = best(lambda kw=kw: bifurcation_curve(m, (1.42, 0.1), second=second, **kw),
                    args.repeats)
        rows.append((label, t, len(r), r.nfev))
    omega = tuple(np.linspace(1.2, 1.7, 101).tolist())
    task = RowTask(m.builder, m.params, "omega", omega, "alpha", 0.3, "shooting", "up",
                   MapOptions(), 0)
    t_row, _ = best(lambda: compute_row(task), args.repeats)
    print("what                                  seconds   points  evaluations")
    for label, t, n, nfev in rows:
        print(f"locus {label:32s} {t:8.3f} {n:8d} {nfev:11d}")
    print(f"map row, 101 cells (shooting)          {t_row:8.3f}")
    if args.map:
        bench_map(m, args.map, args.workers)


def bench_map(m, n, workers):
    from hbgear.maps import state_map
    from hbgear.maps.curves import curve_disagreement

    omega, alpha = np.linspace(1.2, 1.7, n), np.linspace(0.05, 0.55, n)
    t = time.perf_counter()
    sm = state_map(m, ("omega", omega), ("alpha", alpha), workers=workers,
                   options=MapOptions(locate=True))
    t_map = time.perf_counter() - t
    from hbgear.maps.curves import map_curves
    t = time.perf_counter()
    curves = map_curves(m, sm)
    t_curves = time.perf_counter() - t
    print(f"\n{n} x {n} map with located points: {t_map:.1f} s on {workers} workers; "
          f"{len(curves)} curves in {t_curves:.1f} s (1 process)")
    print("curve                      points  rows crossed  rows off by > 1 cell")
    for c in curves:
        bad = curve_disagreement(sm, c)
        ys = np.asarray(c["y"])
        crossed = int(np.sum((alpha >= ys.min()) & (alpha <= ys.max())))
        print(f"{c['kind']:8s} P={c['period']:<3d} from ({c['start'][0]:.4f}, {c['start'][1]:.3f})"
              f" {len(c['x']):6d} {crossed:10d} {len(bad):10d}")
        for i, w, d in bad[:4]:
            print(f"      alpha = {alpha[i]:.3f}: curve at Omega {w:.4f}, nearest label change "
                  f"{d:.1f} cells away")


if __name__ == "__main__":
    main()
