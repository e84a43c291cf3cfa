"""The ``report`` sub-command: the design-chart explorer, one self-contained HTML page.

::

    hbgear report STORE --out report.html [--cells "omega=1.5,alpha=0.2;..."] [--orbits N]
    hbgear report frc.json --out frc.html
    hbgear report sweep.json --out sweep.html

The page holds its script, style and data and loads nothing (open it in any
browser; share the one file).  ``hbgear.cli`` registers it with
:func:`add_report_parser`.
"""
from __future__ import annotations

import argparse

from ..defaults import REPORT_ORBITS as DEFAULT_ORBITS
from .common import CliError, print_json


def cmd_report(args):
    """Write the explorer page of a map store, an FRC file or a sweep file."""
    from ..report import write_report

    if args.orbits is not None and args.orbits < 0:
        raise CliError(f"--orbits must be >= 0, got {args.orbits}")
    try:
        res = write_report(args.source, args.out, cells=args.cells, orbits=args.orbits,
                           title=args.title)
    except ValueError as err:
        raise CliError(str(err).replace("cells:", "--cells:", 1)) from None
    if args.json:
        print_json(res.to_dict())
        return 0
    extra = f", {res.orbits} orbits ({res.orbit_seconds:.1f} s)" if res.kind == "map" else ""
    print(f"{res.kind} report: {res.path}, {res.bytes / 1e6:.2f} MB{extra}, "
          f"{res.seconds:.1f} s")
    for note in res.notes:
        print(f"  note: {note}")
    return 0


def add_report_parser(sub):
    """Register ``hbgear report``."""
    p = sub.add_parser("report", help="the design-chart explorer: one offline HTML page of a "
                                      "map store, an FRC file or a sweep file",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("source", metavar="STORE_OR_FILE",
                   help="a map store (hbgear map --out), an FRC file (hbgear frc --out "
                        "FILE.json) or a sweep file (hbgear sweep --out FILE.json)")
    p.add_argument("--out", required=True, metavar="REPORT.html", help="the page to write")
    p.add_argument("--cells", default=None, metavar="X=..,Y=..;...",
                   help="map cells whose orbits the page must hold (the nearest grid cells)")
    p.add_argument("--orbits", type=int, default=None, metavar="N",
                   help=f"orbits precomputed besides --cells (default {DEFAULT_ORBITS}): label "
                        "representatives, metric extremes, cells next to bifurcations, sub-grid")
    p.add_argument("--title", default=None, help="the page's title")
    p.add_argument("--json", action="store_true", help="print a JSON summary and nothing else")
    p.set_defaults(func=cmd_report)
    return p
