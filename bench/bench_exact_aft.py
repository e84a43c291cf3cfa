"""The exact AFT of piecewise-linear elements against the sampled AFT.

Two problems:

1. the one-DOF spur gear (preset ``spur1dof``, ``F_a = 0.05``), H = 7, N = 128,
   Omega in (0.3, 1.5), largest step 0.02, corrector tolerance 1e-9, no stability;
2. the 7-DOF miter gear (preset ``miter7``, alpha = 0.2), H = 15, the default N (128),
   condensed onto lam, Omega in (1.2, 1.7), the default FRC options without stability.

For each, and for ``aft="sampled"`` and ``aft="exact"``: the folds reported, the largest
disagreement in ``lam_min``/``lam_max`` with shooting from the HB state
(:func:`hbgear.frc.verify.verify_by_shooting`, every ``--every``-th point), the cost of
one residual with its Jacobian (mean of ``--calls`` calls at a point of the curve) and
of the whole FRC (best of ``--repeats``, after a warm-up).

    OPENBLAS_NUM_THREADS=1 python bench/bench_exact_aft.py
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from hbgear.continuation import ContinuationOptions
from hbgear.frc import FRCOptions, frequency_response, make_problem
from hbgear.frc.verify import verify_by_shooting
from hbgear.model import preset

GEAR1_OPTIONS = FRCOptions(continuation=ContinuationOptions(ds=0.02, ds_min=1e-7, ds_max=0.02,
                                                            max_steps=4000, tol=1e-9),
                           stability=False)
PROBLEMS = {
    "spur1dof": dict(title="1-DOF gear, F_a = 0.05, H = 7, N = 128", model=("spur1dof", {"F_a": 0.05}),
                     omega=(0.3, 1.5), H=7, N=128, options=GEAR1_OPTIONS, every=12),
    "miter7": dict(title="7-DOF miter gear, alpha = 0.2, H = 15, N = 128 (condensed)",
                   model=("miter7", {"alpha": 0.2}), omega=(1.2, 1.7), H=15, N=None,
                   options=FRCOptions(stability=False), every=2),
}


def residual_cost(model, prob, aft, X, omega, calls):
    p = make_problem(model, "aft", prob["H"], 1, prob["N"], aft=aft)
    p.residual(X, omega)
    t0 = time.perf_counter()
    for _ in range(calls):
        p.residual(X, omega)
    return (time.perf_counter() - t0) / calls


def run(name, repeats, calls):
    prob = PROBLEMS[name]
    model = preset(prob["model"][0], **prob["model"][1])
    rows = []
    for aft in ("sampled", "exact"):
        def once():
            return frequency_response(model, prob["omega"], method="aft", harmonics=prob["H"],
                                      samples=prob["N"], aft=aft, options=prob["options"],
                                      throw=False)
        r = once()
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            r = once()
            times.append(time.perf_counter() - t0)
        v = verify_by_shooting(model, r, every=prob["every"])
        mid = r.omega.size // 2
        Xs = make_problem(model, "aft", prob["H"], 1, prob["N"], aft=aft)
        X = Xs.restrict(r.X[mid]) if Xs.options.condense else r.X[mid]
        cost = residual_cost(model, prob, aft, X, float(r.omega[mid]), calls)
        rows.append(dict(aft=aft, folds=sorted(round(float(s.p), 4) for s in r.folds),
                         points=int(r.omega.size), frc=min(times), residual=cost,
                         d_lam=v["max_d_lam"], checked=len(v["omega"]) - v["not_converged"],
                         of=len(v["omega"]), success=r.success))
    print(f"\n{prob['title']}")
    print("| aft | folds | points | FRC s | residual ms | max abs d lam vs shooting (points) |")
    print("|---|---|---:|---:|---:|---:|")
    for row in rows:
        folds = row["folds"]
        f = (f"{len(folds)}: {folds}" if len(folds) <= 4 else
             f"{len(folds)} in [{min(folds)}, {max(folds)}]")
        print(f"| {row['aft']} | {f} | {row['points']} | {row['frc']:.3f} | "
              f"{1e3 * row['residual']:.3f} | {row['d_lam']:.2e} ({row['checked']}/{row['of']}) |")
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--calls", type=int, default=500)
    ap.add_argument("--problems", nargs="*", default=list(PROBLEMS))
    args = ap.parse_args(argv)
    for name in args.problems:
        run(name, args.repeats, args.calls)


if __name__ == "__main__":
    main()
