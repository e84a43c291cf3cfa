"""One bifurcation locus against one state-map row, on the 7-DOF miter gear (``cpnf``).

Prints, in one run: the time of the fold locus of the 1/1 branch across alpha in
[0.05, 0.55] (start near Omega = 1.42, alpha = 0.1), by shooting and by HB (AFT, H = 15),
and of the grazing locus (lam_min = +b) by shooting; and the time of one shooting map row
of 101 cells over Omega in [1.2, 1.7] at alpha = 0.3 (:func:`hbgear.maps.rows.compute_row`,
the default MapOptions).  Each is the best of ``--repeats`` after a warm-up (compilation).

    OPENBLAS_NUM_THREADS=1 python bench/bench_locus.py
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


if __name__ == "__main__":
    main()
