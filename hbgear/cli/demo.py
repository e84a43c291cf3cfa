"""The ``demo`` sub-command: the flagship design chart."""
from __future__ import annotations

import sys
import time

import numpy as np

from .common import CliError, print_json

FALLBACK_DEMO_POINTS = 6    # demo frequencies on the (slow) scipy fallback


DEMO_POINTS = 41            # cells per axis of the demo map: about a minute on 2 cores


DEMO_OMEGA = (1.2, 1.7)     # the plane of the miter gear cell-mapping paper


DEMO_ALPHA = (0.05, 0.55)


def cmd_demo(args):
    """The flagship chart: the ``(Omega, alpha)`` I/P map of the miter7 preset (the plane of
    the miter gear cell-mapping paper) with its NMDC and DLC companions, by CPNF cell
    mapping on ``--workers`` processes.  Without numba every period costs ~1000x more, so
    the demo falls back, and says so, to a coarse brute-force bifurcation diagram at
    alpha = 0.2."""
    from ..timedomain import get_backend

    if get_backend() == "scipy":
        return _demo_fallback(args)
    from .. import plots
    from ..maps import state_map
    from ..model import preset

    if args.points < 2 or args.workers < 1:
        raise CliError(f"--points must be >= 2 and --workers >= 1, got {args.points}, "
                       f"{args.workers}")
    t0 = time.perf_counter()
    omega = np.linspace(*DEMO_OMEGA, args.points)
    alpha = np.linspace(*DEMO_ALPHA, args.points)
    sm = state_map(preset("miter7"), ("omega", omega), ("alpha", alpha), method="shooting",
                   workers=args.workers, curves=True)
    elapsed = time.perf_counter() - t0
    fig = plots.chart(sm, ("label", "nmdc", "dlc"),
                      title="hbgear demo: miter7 preset, CPNF cell mapping swept up in Omega")
    path = plots.save(fig, args.out)
    labels = {lab: int((sm.label == lab).sum()) for lab in sm.labels()}
    summary = {"preset": "miter7", "omega": list(DEMO_OMEGA), "alpha": list(DEMO_ALPHA),
               "points": int(args.points), "cells": int(sm.label.size),
               "workers": int(args.workers), "seconds": round(elapsed, 2), "figure": path,
               "curves": [{"kind": c["kind"], "points": len(c["x"])} for c in sm.curves],
               "labels": dict(sorted(labels.items(), key=lambda kv: -kv[1])),
               "max": {f: _argmax_cell(sm, f) for f in ("nmdc", "bmdc", "dlc")}}
    if args.json:
        print_json(summary)
        return 0
    print(f"hbgear demo: miter7 preset, (Omega, alpha) in {list(DEMO_OMEGA)} x {list(DEMO_ALPHA)}, "
          f"{sm.label.size} cells on {args.workers} workers in {elapsed:.1f} s")
    print("  labels: " + ", ".join(f"{lab} {c}" for lab, c in summary["labels"].items()))
    for f, m in summary["max"].items():
        if m is not None:
            print(f"  max {f.upper()} = {m['value']:.3f} at Omega = {m['omega']:.3f}, "
                  f"alpha = {m['alpha']:.3f} ({m['label']})")
    print(f"  figure: {path}")
    return 0


def _argmax_cell(sm, field):
    v = np.asarray(getattr(sm, field), dtype=float)
    if not np.any(np.isfinite(v)):
        return None
    i, j = np.unravel_index(np.nanargmax(v), v.shape)
    return {"value": float(v[i, j]), "omega": float(sm.x[j]), "alpha": float(sm.y[i]),
            "label": str(sm.label[i, j])}


def _demo_fallback(args):
    """Without numba: a coarse brute-force bifurcation diagram (announced on stderr)."""
    from .. import plots
    from ..model import preset
    from ..timedomain import SweepOptions, sweep

    t0 = time.perf_counter()
    system = preset("miter7", alpha=0.2)
    points = min(args.points, FALLBACK_DEMO_POINTS)
    opts = SweepOptions(transient=400, transient_next=200, pmax=8, period_rtol=1e-5)
    print("note: numba is not installed, so the demo runs a coarse bifurcation diagram "
          f"({points} frequencies at alpha = 0.2, swept up) on the scipy fallback, about a "
          "minute, instead of the (Omega, alpha) map; pip install -e '.[fast]' for the map",
          file=sys.stderr)
    grid = np.linspace(*DEMO_OMEGA, points)
    results = [sweep(system, grid, direction="up", options=opts)]
    elapsed = time.perf_counter() - t0
    path = plots.save(plots.bifurcation_diagram(
        results, b=system.params.b, title="miter7 preset, alpha = 0.2: Poincaré sections"),
        args.out)
    summary = {"preset": "miter7", "alpha": 0.2, "omega": list(DEMO_OMEGA), "points": points,
               "seconds": round(elapsed, 2), "figure": path, "fallback": True,
               "runs": {r.direction: _runs(r) for r in results}}
    if args.json:
        print_json(summary)
    else:
        print(f"hbgear demo (fallback): {points} frequencies in {elapsed:.1f} s")
        for r in results:
            print(f"  {r.direction:>4}: " + ", ".join(f"{a:.3f}-{b:.3f} {lab}"
                                                      for a, b, lab in _runs(r)))
        print(f"  figure: {path}")
    return 0


def _runs(result):
    """Consecutive frequencies with the same label, in Omega order: ``[(lo, hi, label), ...]``."""
    pts = sorted(result.points, key=lambda p: p.omega)
    runs = []
    for p in pts:
        if runs and runs[-1][2] == p.label:
            runs[-1][1] = p.omega
        else:
            runs.append([p.omega, p.omega, p.label])
    return [tuple(r) for r in runs]


def add_demo_parser(sub):
    """Register ``hbgear demo``."""
    p = sub.add_parser("demo", help="the flagship chart: the (Omega, alpha) I/P, NMDC and DLC "
                                    "maps of the miter7 preset")
    p.add_argument("--points", type=int, default=DEMO_POINTS,
                   help=f"cells per axis (default {DEMO_POINTS})")
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--out", default="hbgear_demo.png", help="figure file (default hbgear_demo.png)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_demo)
    return p
