"""The ``orbit`` and ``continue`` sub-commands of the ``hbgear`` command line.

::

    hbgear orbit --preset miter7 --set omega=1.5 --set alpha=0.2 --period 1 --json
    hbgear continue --preset miter7 --set alpha=0.2 --omega 1.2:1.7 --period 1 --json
    hbgear continue --preset miter7 --set omega=1.5 --param alpha --range 0.1:0.3 --json

``hbgear.cli`` registers them with :func:`add_orbit_parser` and
:func:`add_continue_parser`.
"""
from __future__ import annotations

import math

from ..defaults import CPNF_METHODS, PMAX, TRANSIENT
from .common import (CliError, add_common, build_model, parse_range, print_json, save,
                     state_rows)


def _shooting_options(args):
    from ..shooting import ShootingOptions
    from ..timedomain import IntegratorOptions

    rtol = args.rtol
    return ShootingOptions(transient=args.transient, pmax=args.pmax,
                           integrator=IntegratorOptions(rtol=rtol, atol=rtol * 1e-2, propagator=False))


def cmd_orbit(args):
    """One periodic orbit by shooting: multipliers, stability, impact and duty metrics."""
    from ..shooting import periodic_orbit

    system, omega = build_model(args)
    if omega is None:
        raise CliError("orbit needs the frequency: --set omega=VALUE")
    if args.period is not None and args.period < 1:
        raise CliError(f"--period must be >= 1, got {args.period}")
    res = periodic_orbit(system, omega, args.period, options=_shooting_options(args), throw=False,
                         samples=bool(args.out and args.out.endswith(".csv")))
    out = res.to_dict()
    out["preset"] = args.preset
    if args.out:
        if args.out.endswith(".csv") and res.x is not None:
            save(None, args.out, state_rows(system, res.tau, res.x))
        else:
            save(out, args.out)
    if args.json:
        print_json(out)
    else:
        if not res.success:
            print(f"{system.name} at Omega = {omega:g}: no periodic orbit ({res.message})")
        else:
            mu = max(abs(m) for m in res.multipliers) if res.multipliers.size else math.nan
            print(f"{system.name} at Omega = {omega:g}: period {res.period}, label {res.label}, "
                  f"{'stable' if res.stable else 'unstable'} (max |mu| = {mu:.6f}), "
                  f"lam in [{res.lam_min:.6g}, {res.lam_max:.6g}]")
            if res.metrics is not None:
                print(f"  NMDC {res.nmdc:.4f}  BMDC {res.bmdc:.4f}  DLC {res.dlc:.4f}")
            if res.period_mismatch:
                print(f"  note: {res.message}")
    return 0 if res.success else 1


def cmd_continue(args):
    """CPNF continuation along a parameter, with the special points."""
    from ..shooting import CPNFOptions, continue_orbit

    system, omega = build_model(args)
    param = args.param
    text = args.range if args.range is not None else args.omega
    if text is None:
        raise CliError("continue needs the range: --omega LO:HI (or --range LO:HI with --param)")
    if args.omega is not None and param != "omega":
        raise CliError(f"--omega gives the range of omega; for --param {param} use --range LO:HI")
    lo, hi = parse_range(text, "--range" if args.range is not None else "--omega", need_count=False)
    if param == "omega":
        if omega is not None:
            raise CliError("continuation in omega takes its range from --omega, not --set omega")
    elif omega is None:
        raise CliError(f"continuation in {param} needs the frequency: --set omega=VALUE")
    start, end = (lo, hi) if args.direction == "up" else (hi, lo)
    if args.period is not None and args.period < 1:
        raise CliError(f"--period must be >= 1, got {args.period}")
    opts = CPNFOptions(method=args.method, ds=min(args.ds, args.ds_max), ds_max=args.ds_max,
                       shooting=_shooting_options(args), switch=args.switch, pmax=args.pmax)
    branch = continue_orbit(system, start, end, param=param, omega=omega, period=args.period,
                            options=opts, throw=False)
    out = branch.to_dict()
    out["preset"] = args.preset
    if args.out:
        save(out, args.out)
    if args.json:
        print_json(out)
    else:
        print(f"{system.name}: {param} from {start:g} to {end:g}, period {branch.period}: "
              f"{len(branch)} points, {branch.message}")
        for b in branch.all_branches():
            for sp in b.special_points:
                print(f"  P={b.period:<3} {sp.kind:<8} {param} = {sp.p:.7f}"
                      + (f"  mesh {sp.data['mesh']}" if "mesh" in sp.data else "")
                      + ("" if sp.data.get("located", True) else "  (not located)"))
    return 0 if branch.success else 1


def add_orbit_parser(sub):
    """Register ``hbgear orbit`` on the argparse sub-parsers ``sub``."""
    p = sub.add_parser("orbit", help="one periodic orbit by shooting: Floquet multipliers, "
                                     "stability and metrics")
    add_common(p)
    p.add_argument("--period", type=int, default=None,
                   help="period P in excitation periods (default: detected after a transient); "
                        "solved from the attractor the transient reaches, with a note when "
                        "that attractor has another period; orbits are reported with their "
                        "minimal period")
    p.add_argument("--transient", type=int, default=TRANSIENT,
                   help=f"periods integrated before detecting the period (default {TRANSIENT})")
    p.add_argument("--pmax", type=int, default=PMAX, help=f"largest period detected (default {PMAX})")
    p.set_defaults(func=cmd_orbit)
    return p


def add_continue_parser(sub):
    """Register ``hbgear continue`` on the argparse sub-parsers ``sub``."""
    p = sub.add_parser("continue", help="CPNF continuation of a periodic orbit along a parameter, "
                                        "with SN, PD, NS and grazing points")
    add_common(p)
    p.add_argument("--omega", metavar="LO:HI", help="range of omega (continuation in omega)")
    p.add_argument("--param", default="omega",
                   help="parameter continued: omega (default) or a field of the preset")
    p.add_argument("--range", metavar="LO:HI", help="range of --param")
    p.add_argument("--direction", default="up", choices=["up", "down"],
                   help="start at LO (up, default) or at HI (down)")
    p.add_argument("--period", type=int, default=None,
                   help="period P (default: detected after a transient at the start)")
    p.add_argument("--method", default="arclength", choices=list(CPNF_METHODS))
    p.add_argument("--ds", type=float, default=0.01, help="first step (default 0.01)")
    p.add_argument("--ds-max", type=float, default=0.05, help="largest step (default 0.05)")
    p.add_argument("--switch", action="store_true",
                   help="follow the period-doubled branches born at PD points (up to --pmax)")
    p.add_argument("--transient", type=int, default=TRANSIENT,
                   help=f"periods of the transient when the period is detected (default {TRANSIENT})")
    p.add_argument("--pmax", type=int, default=PMAX, help=f"largest period (default {PMAX})")
    p.set_defaults(func=cmd_continue)
    return p
