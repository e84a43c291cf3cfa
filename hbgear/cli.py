"""The ``hbgear`` command line.

Sub-commands::

    hbgear demo                                   # the flagship chart on the cpnf preset
    hbgear simulate --preset cpnf --set omega=1.5 --periods 100 --json
    hbgear sweep --preset cpnf --set alpha=0.2 --omega 1.2:1.7:26 --json
    hbgear sweep --preset seed003 --set zeta_m=0.08 --omega 0.1:2.5:241 --json   # dimensional fields
    hbgear frc --preset cpnf --set alpha=0.1 --omega 1.2:1.7 --method aft --harmonics 15 --json
    hbgear orbit --preset cpnf --set omega=1.5 --set alpha=0.2 --period 1 --json
    hbgear continue --preset cpnf --set alpha=0.2 --omega 1.2:1.7 --period 1 --json
    hbgear map --preset cpnf --plane omega:alpha --grid 1.2:1.7:21,0.05:0.55:21 --workers 2 --out STORE
    hbgear plot STORE --field label --out map.png

Parameters come from ``--preset NAME`` and repeatable ``--set key=value``
(the field names of the preset's parameter dataclass, plus ``omega``).
``--json`` prints one machine-readable result on stdout and nothing else;
``--out FILE`` saves it (JSON, or CSV for a ``.csv`` name).
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
import time

import numpy as np

from . import __version__
from .model import PRESETS, preset_params
from .model.params import check_omega


FALLBACK_DEMO_POINTS = 6    # demo frequencies on the (slow) scipy fallback
DEMO_POINTS = 41            # cells per axis of the demo map: about a minute on 2 cores
DEMO_OMEGA = (1.2, 1.7)     # seed 000's plane
DEMO_ALPHA = (0.05, 0.55)


class CliError(ValueError):
    """A bad command-line value; reported as ``hbgear: error: ...`` with exit code 2."""


def parse_value(text):
    """``--set`` values: JSON literals (numbers, lists, true/false) or plain strings."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def parse_sets(items):
    """``["alpha=0.2", "b=1"]`` -> ``{"alpha": 0.2, "b": 1.0}``."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise CliError(f"--set expects key=value, got {item!r}")
        key, value = item.split("=", 1)
        key = key.strip()
        if not key:
            raise CliError(f"--set expects key=value, got {item!r}")
        value = parse_value(value.strip())
        if isinstance(value, list):
            value = tuple(tuple(v) if isinstance(v, list) else v for v in value)
        elif isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        out[key] = value
    return out


def parse_range(text, name="--omega", need_count=True):
    """``lo:hi:n`` (inclusive, n points) -> array; ``lo:hi`` when ``need_count`` is False."""
    parts = text.split(":")
    try:
        if need_count:
            if len(parts) != 3:
                raise ValueError
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        else:
            if len(parts) != 2:
                raise ValueError
            lo, hi, n = float(parts[0]), float(parts[1]), 2
    except ValueError:
        form = "lo:hi:n" if need_count else "lo:hi"
        raise CliError(f"{name} must be written {form}, got {text!r}") from None
    if not np.isfinite(lo) or not np.isfinite(hi):
        raise CliError(f"{name} bounds must be finite, got {text!r}")
    if n < 1 or (n > 1 and not hi > lo):
        raise CliError(f"{name} must have lo < hi and n >= 1, got {text!r}")
    if n == 1 and hi != lo:
        raise CliError(f"{name} with n = 1 needs lo == hi, got {text!r}")
    if need_count:
        return np.linspace(lo, hi, n)
    return lo, hi


def build_model(args):
    """The System and the frequency ``omega`` (or None) from ``--preset``/``--set``."""
    sets = parse_sets(args.set)
    omega = sets.pop("omega", None)
    if omega is not None:
        omega = check_omega(omega)
    builder, _ = PRESETS[args.preset]
    params = preset_params(args.preset).replace(**sets)
    return builder(params), omega


def _print_json(obj):
    sys.stdout.write(json.dumps(obj, indent=None if isinstance(obj, list) else 1) + "\n")


def _save(obj, path, rows=None):
    if path.endswith(".csv") and rows:
        with open(path, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            for row in rows:
                writer.writerow({k: (json.dumps(v) if isinstance(v, list) else v) for k, v in row.items()})
    else:
        with open(path, "w") as fh:
            json.dump(obj, fh, indent=1)


def cmd_simulate(args):
    from .timedomain import IntegratorOptions, SweepOptions
    from .timedomain.sweep import _point

    system, omega = build_model(args)
    if omega is None:
        raise CliError("simulate needs the frequency: --set omega=VALUE")
    opts = SweepOptions(transient=args.transient, pmax=args.pmax,
                        integrator=IntegratorOptions(rtol=args.rtol, atol=args.rtol * 1e-2))
    pt = _point(system, omega, _initial(system), args.transient, opts)
    result = pt.to_dict()
    result.update(preset=args.preset, state=[float(v) for v in pt.state],
                  dof_names=list(system.dof_names) + [d + "'" for d in system.dof_names])
    if args.out:
        if args.out.endswith(".csv"):
            from .timedomain import simulate
            tr = simulate(system, omega, pt.state, periods=args.periods, samples_per_period=64)
            rows = [dict(tau=float(t), **{name: float(v) for name, v in
                                          zip(result["dof_names"], x)}) for t, x in zip(tr.tau, tr.x)]
            _save(None, args.out, rows)
        else:
            _save(result, args.out)
    if args.json:
        _print_json(result)
    else:
        print(f"{system.name} at Omega = {omega:g}: period {pt.period or 'none up to %d' % args.pmax}, "
              f"label {pt.label}, lam in [{pt.lam_min:.6g}, {pt.lam_max:.6g}]")
        if pt.metrics is not None:
            m = pt.metrics
            print(f"  NMDC {m.nmdc:.4f}  BMDC {m.bmdc:.4f}  DLC {m.dlc:.4f}")
    return 0


def _initial(system):
    from .timedomain import static_state
    return static_state(system)


def _sweep_options(args):
    from .timedomain import IntegratorOptions, SweepOptions
    return SweepOptions(transient=args.transient, transient_next=args.transient_next,
                        pmax=args.pmax,
                        integrator=IntegratorOptions(rtol=args.rtol, atol=args.rtol * 1e-2))


def cmd_sweep(args):
    from .timedomain import sweep

    system, omega = build_model(args)
    if omega is not None:
        raise CliError("sweep takes its frequencies from --omega lo:hi:n, not --set omega")
    grid = parse_range(args.omega)
    for w in grid:
        check_omega(w)
    results = [sweep(system, grid, direction=d, options=_sweep_options(args))
               for d in (["up", "down"] if args.direction == "both" else [args.direction])]
    rows = []
    for res in results:
        for p in res.points:
            row = p.to_dict()
            row["direction"] = res.direction
            rows.append(row)
    if args.out:
        _save({"preset": args.preset, "set": args.set, "points": rows}, args.out, rows)
    if args.plot:
        from . import plots
        b = system.mesh.b if system.mesh is not None else None
        plots.save(plots.bifurcation_diagram(results, b=b, title=f"{args.preset}: "
                                             + " ".join(args.set or [])), args.plot)
    if args.json:
        _print_json(rows)
    else:
        for row in rows:
            print(f"{row['direction']:>4} Omega {row['omega']:.4f}  P {row['period']:>2}  "
                  f"{row['label']:>6}  lam [{row['lam_min']:.4f}, {row['lam_max']:.4f}]")
    return 0


def cmd_frc(args):
    from .frc import frequency_response

    system, omega = build_model(args)
    if omega is not None:
        raise CliError("frc takes its range from --omega lo:hi, not --set omega")
    lo, hi = parse_range(args.omega, need_count=False)
    res = frequency_response(system, (lo, hi), method=args.method, harmonics=args.harmonics,
                             subharmonic=args.subharmonic, samples=args.samples, throw=False)
    if args.out:
        res.to_csv(args.out) if args.out.endswith(".csv") else res.save(args.out)
    if args.plot:
        from . import plots
        plots.save(plots.frc(res, quantity="both", title=f"{args.preset} " + " ".join(args.set or [])
                             + f" ({args.method.upper()}, H = {res.harmonics})"), args.plot)
    if args.json:
        _print_json(res.to_json_summary())
    else:
        print(f"{system.name}: {res.omega.size} points over Omega in [{lo:g}, {hi:g}] "
              f"({args.method}, H = {res.harmonics}); {res.message}")
        for sp in res.special_points:
            print(f"  {sp.kind:>8} at Omega = {sp.p:.6f}")
    return 0 if res.success else 1


def cmd_demo(args):
    """The flagship chart: the ``(Omega, alpha)`` I/P map of the cpnf preset (seed 000's
    plane) with its NMDC and DLC companions, by CPNF cell mapping on ``--workers``
    processes.  Without numba every period costs ~1000x more, so the demo falls back,
    and says so, to a coarse brute-force bifurcation diagram at alpha = 0.2."""
    from .timedomain import get_backend

    if get_backend() == "scipy":
        return _demo_fallback(args)
    from . import plots
    from .maps import state_map
    from .model import preset

    if args.points < 2 or args.workers < 1:
        raise CliError(f"--points must be >= 2 and --workers >= 1, got {args.points}, "
                       f"{args.workers}")
    t0 = time.perf_counter()
    omega = np.linspace(*DEMO_OMEGA, args.points)
    alpha = np.linspace(*DEMO_ALPHA, args.points)
    sm = state_map(preset("cpnf"), ("omega", omega), ("alpha", alpha), method="cpnf",
                   workers=args.workers)
    elapsed = time.perf_counter() - t0
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(19, 5.2), constrained_layout=True)
    plots.label_map(sm, axes[0], title=f"I/P map ({args.points} x {args.points} cells)")
    plots.metric_map(sm, "nmdc", axes[1], boundaries=False)
    plots.metric_map(sm, "dlc", axes[2], boundaries=False)
    fig.suptitle("hbgear demo: cpnf preset (seed 000), CPNF cell mapping swept up in Omega")
    path = plots.save(fig, args.out)
    labels = {lab: int((sm.label == lab).sum()) for lab in sm.labels()}
    summary = {"preset": "cpnf", "omega": list(DEMO_OMEGA), "alpha": list(DEMO_ALPHA),
               "points": int(args.points), "cells": int(sm.label.size),
               "workers": int(args.workers), "seconds": round(elapsed, 2), "figure": path,
               "labels": dict(sorted(labels.items(), key=lambda kv: -kv[1])),
               "max": {f: _argmax_cell(sm, f) for f in ("nmdc", "bmdc", "dlc")}}
    if args.json:
        _print_json(summary)
        return 0
    print(f"hbgear demo: cpnf preset, (Omega, alpha) in {list(DEMO_OMEGA)} x {list(DEMO_ALPHA)}, "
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
    from . import plots
    from .model import preset
    from .timedomain import SweepOptions, sweep

    t0 = time.perf_counter()
    system = preset("cpnf", alpha=0.2)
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
        results, b=system.params.b, title="cpnf preset, alpha = 0.2: Poincaré sections"),
        args.out)
    summary = {"preset": "cpnf", "alpha": 0.2, "omega": list(DEMO_OMEGA), "points": points,
               "seconds": round(elapsed, 2), "figure": path, "fallback": True,
               "runs": {r.direction: _runs(r) for r in results}}
    if args.json:
        _print_json(summary)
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


def _common(parser):
    parser.add_argument("--preset", default="cpnf", choices=sorted(PRESETS),
                        help="parameter preset (default: cpnf)")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="override a parameter (repeatable); keys are the preset's field names and omega")
    parser.add_argument("--json", action="store_true", help="print a JSON result on stdout and nothing else")
    parser.add_argument("--out", metavar="FILE", help="save the result (JSON, or CSV for .csv)")
    parser.add_argument("--rtol", type=float, default=1e-10, help="integrator relative tolerance")


def make_parser():
    parser = argparse.ArgumentParser(prog="hbgear", description=__doc__.split("\n")[0])
    parser.add_argument("--version", action="version", version=f"hbgear {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("demo", help="the flagship chart: the (Omega, alpha) I/P, NMDC and DLC "
                                    "maps of the cpnf preset")
    p.add_argument("--points", type=int, default=DEMO_POINTS,
                   help=f"cells per axis (default {DEMO_POINTS})")
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--out", default="hbgear_demo.png", help="figure file (default hbgear_demo.png)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("simulate", help="one operating point: transient, period, metrics")
    _common(p)
    p.add_argument("--transient", type=int, default=600, help="periods discarded (default 600)")
    p.add_argument("--periods", type=int, default=20, help="periods written by --out FILE.csv")
    p.add_argument("--pmax", type=int, default=32, help="largest period detected (default 32)")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("frc", help="frequency-response curve by harmonic balance and continuation")
    _common(p)
    p.add_argument("--omega", required=True, metavar="LO:HI", help="the frequency range")
    p.add_argument("--method", default="aft", choices=["df", "aft"])
    p.add_argument("--harmonics", type=int, default=15, help="harmonics H for aft (default 15)")
    p.add_argument("--subharmonic", type=int, default=1, help="nu: harmonics of Omega/nu (default 1)")
    p.add_argument("--samples", type=int, default=None, help="AFT time samples N >= 4H+1")
    p.add_argument("--plot", metavar="FILE.png", help="draw the curve")
    p.set_defaults(func=cmd_frc)

    from .maps.cli import add_map_parser, add_plot_parser
    from .shooting.cli import add_continue_parser, add_orbit_parser
    add_orbit_parser(sub)
    add_continue_parser(sub)
    add_map_parser(sub)
    add_plot_parser(sub)

    p = sub.add_parser("sweep", help="brute-force bifurcation diagram over Omega")
    _common(p)
    p.add_argument("--omega", required=True, metavar="LO:HI:N", help="frequencies, inclusive")
    p.add_argument("--direction", default="up", choices=["up", "down", "both"])
    p.add_argument("--transient", type=int, default=600, help="periods discarded at the first point")
    p.add_argument("--transient-next", type=int, default=300, help="periods discarded at later points")
    p.add_argument("--pmax", type=int, default=32, help="largest period detected (default 32)")
    p.add_argument("--plot", metavar="FILE.png", help="draw the bifurcation diagram")
    p.set_defaults(func=cmd_sweep)
    return parser


def run(parser, argv=None):
    """Parse ``argv`` and run the chosen sub-command; a ValueError (a CliError or a
    model's validation error) becomes ``hbgear: error: ...`` with exit code 2."""
    args = parser.parse_args(argv)
    if getattr(args, "points", 2) < 2:
        parser.error(f"--points must be >= 2, got {args.points}")
    try:
        return args.func(args)
    except ValueError as err:
        parser.error(str(err))
    return 2


def main(argv=None):
    return run(make_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
