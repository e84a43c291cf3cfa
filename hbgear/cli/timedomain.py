"""The ``simulate`` and ``sweep`` sub-commands: one operating point, and brute-force
bifurcation diagrams over Omega."""
from __future__ import annotations

from ..defaults import PMAX, TRANSIENT, TRANSIENT_NEXT
from ..model.params import check_omega
from .common import (CliError, add_common, build_model, parse_range, print_json, save,
                     state_names, state_rows)


def cmd_simulate(args):
    from ..timedomain import IntegratorOptions, SweepOptions
    from ..timedomain.sweep import _point

    system, omega = build_model(args)
    if omega is None:
        raise CliError("simulate needs the frequency: --set omega=VALUE")
    opts = SweepOptions(transient=args.transient, pmax=args.pmax,
                        integrator=IntegratorOptions(rtol=args.rtol, atol=args.rtol * 1e-2))
    pt = _point(system, omega, _initial(system), args.transient, opts)
    result = pt.to_dict()
    result.update(preset=args.preset, state=[float(v) for v in pt.state],
                  dof_names=state_names(system))
    if args.out:
        if args.out.endswith(".csv"):
            from ..timedomain import simulate
            tr = simulate(system, omega, pt.state, periods=args.periods, samples_per_period=64)
            save(None, args.out, state_rows(system, tr.tau, tr.x))
        else:
            save(result, args.out)
    if args.json:
        print_json(result)
    else:
        print(f"{system.name} at Omega = {omega:g}: period {pt.period or 'none up to %d' % args.pmax}, "
              f"label {pt.label}, lam in [{pt.lam_min:.6g}, {pt.lam_max:.6g}]")
        if pt.metrics is not None:
            m = pt.metrics
            print(f"  NMDC {m.nmdc:.4f}  BMDC {m.bmdc:.4f}  DLC {m.dlc:.4f}")
        if len(system.meshes) > 1:
            for mesh, r in zip(system.meshes, pt.meshes):
                duty = "" if r["nmdc"] is None else \
                    f"  NMDC {r['nmdc']:.4f}  BMDC {r['bmdc']:.4f}  DLC {r['dlc']:.4f}"
                print(f"  mesh {mesh.name}: state {r['impact_state']}, lam in "
                      f"[{r['lam_min']:.6g}, {r['lam_max']:.6g}]{duty}")
    return 0


def _initial(system):
    from ..timedomain import static_state
    return static_state(system)


def _sweep_options(args):
    from ..timedomain import IntegratorOptions, SweepOptions
    return SweepOptions(transient=args.transient, transient_next=args.transient_next,
                        pmax=args.pmax,
                        integrator=IntegratorOptions(rtol=args.rtol, atol=args.rtol * 1e-2))


def cmd_sweep(args):
    from ..timedomain import sweep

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
        save({"preset": args.preset, "set": args.set, "points": rows}, args.out, rows)
    if args.plot:
        from .. import plots
        b = system.mesh.b if system.mesh is not None else None
        plots.save(plots.bifurcation_diagram(results, b=b, title=f"{args.preset}: "
                                             + " ".join(args.set or [])), args.plot)
    if args.json:
        print_json(rows)
    else:
        for row in rows:
            print(f"{row['direction']:>4} Omega {row['omega']:.4f}  P {row['period']:>2}  "
                  f"{row['label']:>6}  lam [{row['lam_min']:.4f}, {row['lam_max']:.4f}]")
    return 0


def add_simulate_parser(sub):
    """Register ``hbgear simulate``."""
    p = sub.add_parser("simulate", help="one operating point: transient, period, metrics")
    add_common(p)
    p.add_argument("--transient", type=int, default=TRANSIENT,
                   help=f"periods discarded (default {TRANSIENT})")
    p.add_argument("--periods", type=int, default=20, help="periods written by --out FILE.csv")
    p.add_argument("--pmax", type=int, default=PMAX, help=f"largest period detected (default {PMAX})")
    p.set_defaults(func=cmd_simulate)
    return p


def add_sweep_parser(sub):
    """Register ``hbgear sweep``."""
    p = sub.add_parser("sweep", help="brute-force bifurcation diagram over Omega")
    add_common(p)
    p.add_argument("--omega", required=True, metavar="LO:HI:N", help="frequencies, inclusive")
    p.add_argument("--direction", default="up", choices=["up", "down", "both"])
    p.add_argument("--transient", type=int, default=TRANSIENT,
                   help=f"periods discarded at the first point (default {TRANSIENT})")
    p.add_argument("--transient-next", type=int, default=TRANSIENT_NEXT,
                   help=f"periods discarded at later points (default {TRANSIENT_NEXT})")
    p.add_argument("--pmax", type=int, default=PMAX, help=f"largest period detected (default {PMAX})")
    p.add_argument("--plot", metavar="FILE.png", help="draw the bifurcation diagram")
    p.set_defaults(func=cmd_sweep)
    return p
