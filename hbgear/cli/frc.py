"""The ``frc`` sub-command: a frequency-response curve by harmonic balance and
continuation."""
from __future__ import annotations

from ..defaults import FRC_AFT, FRC_AFT_CHOICES, FRC_HARMONICS, FRC_METHODS, FRC_SUBHARMONIC
from .common import CliError, add_common, build_model, parse_range, print_json


def cmd_frc(args):
    from ..frc import frequency_response

    system, omega = build_model(args)
    if omega is not None:
        raise CliError("frc takes its range from --omega lo:hi, not --set omega")
    lo, hi = parse_range(args.omega, need_count=False)
    res = frequency_response(system, (lo, hi), method=args.method, harmonics=args.harmonics,
                             subharmonic=args.subharmonic, samples=args.samples, aft=args.aft,
                             throw=False)
    if args.out:
        res.to_csv(args.out) if args.out.endswith(".csv") else res.save(args.out)
    if args.plot:
        from .. import plots
        plots.save(plots.frc(res, quantity="both", title=f"{args.preset} " + " ".join(args.set or [])
                             + f" ({args.method.upper()}, H = {res.harmonics})"), args.plot)
    if args.json:
        print_json(res.to_json_summary())
    else:
        print(f"{system.name}: {res.omega.size} points over Omega in [{lo:g}, {hi:g}] "
              f"({args.method}, H = {res.harmonics}); {res.message}")
        for sp in res.special_points:
            print(f"  {sp.kind:>8} at Omega = {sp.p:.6f}")
    return 0 if res.success else 1


def add_frc_parser(sub):
    """Register ``hbgear frc``."""
    p = sub.add_parser("frc", help="frequency-response curve by harmonic balance and continuation")
    add_common(p)
    p.add_argument("--omega", required=True, metavar="LO:HI", help="the frequency range")
    p.add_argument("--method", default="aft", choices=list(FRC_METHODS))
    p.add_argument("--harmonics", type=int, default=FRC_HARMONICS,
                   help=f"harmonics H for aft (default {FRC_HARMONICS})")
    p.add_argument("--subharmonic", type=int, default=FRC_SUBHARMONIC,
                   help=f"nu: harmonics of Omega/nu (default {FRC_SUBHARMONIC})")
    p.add_argument("--samples", type=int, default=None, help="AFT time samples N >= 4H+1")
    p.add_argument("--aft", default=FRC_AFT, choices=list(FRC_AFT_CHOICES),
                   help="the AFT's nonlinear force: exact between the located contact "
                        "crossings, or sampled; auto (default) is exact where every element "
                        "is piecewise linear")
    p.add_argument("--plot", metavar="FILE.png", help="draw the curve")
    p.set_defaults(func=cmd_frc)
    return p
