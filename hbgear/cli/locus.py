"""The ``locus`` sub-command of the ``hbgear`` command line: one bifurcation curve in the
plane ``(omega, param)`` (:func:`hbgear.loci.bifurcation_curve`).

::

    hbgear locus --preset cpnf --kind fold --start omega=1.42,alpha=0.1 \\
        --param alpha:0.05:0.55 --method shooting --json

``--json`` prints ``{"kind", "method", "points": [{"omega", PARAM, ...}],
"special_points", "success", "message", ...}``.  ``hbgear.cli`` registers it with
:func:`add_locus_parser`.
"""
from __future__ import annotations

from .common import CliError, add_common, build_model, print_json, save


def parse_param(text):
    """``name:lo:hi`` -> ``(name, (lo, hi))``."""
    parts = text.split(":")
    try:
        name, lo, hi = parts[0].strip(), float(parts[1]), float(parts[2])
        if len(parts) != 3 or not name:
            raise ValueError
    except (ValueError, IndexError):
        raise CliError(f"--param must be written name:lo:hi, got {text!r}") from None
    if not lo < hi:
        raise CliError(f"--param needs lo < hi, got {text!r}")
    return name, (lo, hi)


def parse_start(text, name):
    """``omega=W,NAME=V`` -> ``(W, V)``."""
    values = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError
            values[key.strip()] = float(value)
        except ValueError:
            raise CliError(f"--start must be written omega=W,{name}=V, got {text!r}") from None
    if set(values) != {"omega", name}:
        raise CliError(f"--start must give omega and {name}, got {text!r}")
    return values["omega"], values[name]


def cmd_locus(args):
    """Continue a fold, PD, NS or grazing point in two parameters."""
    from ..loci import LocusOptions, bifurcation_curve

    system, omega = build_model(args)
    if omega is not None:
        raise CliError("locus takes its frequency from --start, not --set omega")
    name, rng = parse_param(args.param)
    start = parse_start(args.start, name)
    opts = LocusOptions(omega=tuple(args.omega) if args.omega else None)
    res = bifurcation_curve(system, start, second=(name, rng), kind=args.kind,
                            method=args.method, period=args.period, harmonics=args.harmonics,
                            extreme=args.extreme, boundary=args.boundary, options=opts,
                            throw=False)
    out = res.to_dict()
    out["preset"] = args.preset
    if args.out:
        save(out, args.out)
    if args.json:
        print_json(out)
    else:
        state = "complete" if res.success else "incomplete"
        print(f"{res.kind} curve of {system.name} in (omega, {name}) by {res.method}: {len(res)} "
              f"points, {state} ({res.message})")
        for sp in out["special_points"]:
            print(f"  {sp['kind']:8s} omega = {sp['omega']:.6g}, {name} = {sp[name]:.6g}"
                  + (f" ({sp['reason']})" if "reason" in sp else ""))
    return 0 if res.success else 1


def add_locus_parser(sub):
    """Register ``hbgear locus`` on the argparse sub-parsers ``sub``."""
    from ..defaults import LOCUS_BOUNDARIES as BOUNDARIES
    from ..defaults import LOCUS_EXTREMES as EXTREMES
    from ..defaults import LOCUS_KINDS as KINDS
    from ..defaults import LOCUS_METHODS as METHODS

    p = sub.add_parser("locus", help="two-parameter continuation of a fold, PD, NS or grazing point")
    add_common(p)
    p.add_argument("--kind", default="fold", choices=list(KINDS))
    p.add_argument("--method", default="shooting", choices=list(METHODS))
    p.add_argument("--start", required=True, metavar="omega=W,NAME=V",
                   help="a point near the bifurcation (the nearest one on the branch is taken)")
    p.add_argument("--param", required=True, metavar="NAME:LO:HI",
                   help="the second parameter and its range")
    p.add_argument("--omega", type=float, nargs=2, metavar=("LO", "HI"),
                   help="the plane's omega range (default: half to twice the start's)")
    p.add_argument("--period", type=int, default=1, help="period P of the orbits (shooting)")
    p.add_argument("--harmonics", type=int, default=15, help="harmonics H (hb, default 15)")
    p.add_argument("--extreme", choices=list(EXTREMES), help="grazing: the extreme of lam")
    p.add_argument("--boundary", choices=list(BOUNDARIES), help="grazing: the boundary")
    p.set_defaults(func=cmd_locus)
    return p
