"""The ``map`` and ``plot`` sub-commands of the ``hbgear`` command line.

::

    hbgear map --preset miter7 --plane omega:alpha --grid 1.2:1.7:101,0.05:0.55:101 \\
        --method shooting --workers 2 --out STORE [--resume | --overwrite] [--force] \\
        [--scheduler tcp://host:8786] [--json]
    hbgear plot STORE --field label|nmdc|bmdc|dlc --out FIG.png [--slice ALPHA] [--mesh J]

``--out STORE`` of ``map`` is the store directory of
:func:`hbgear.maps.state_map` (one file per finished row, so an interrupted
run resumes with ``--resume``); ``--json`` prints the cells
(:meth:`~hbgear.maps.StateMap.to_json_cells`) and nothing else on stdout.
A progress line per finished row (rows done, ETA) goes to stderr.

``hbgear.cli`` registers them with :func:`add_map_parser` and
:func:`add_plot_parser`.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import time

from ..defaults import MAP_DIRECTIONS, MAP_METHOD_ALIASES, MAP_METHODS, MAX_CELLS
from .common import CliError, add_common, build_model, parse_range, print_json

PLOT_FIELDS = ("label", "nmdc", "bmdc", "dlc")
DEFAULT_RTOL = 1e-10     # the --rtol default of hbgear.cli._common: keep the map's own options


def parse_plane(text, model):
    """``"omega:alpha"`` -> ``("omega", "alpha")``, both known parameters of ``model``."""
    from ..maps.options import parameter_names

    parts = [p.strip() for p in str(text).split(":")]
    if len(parts) != 2 or not all(parts):
        raise CliError(f"--plane must be written x:y (e.g. omega:alpha), got {text!r}")
    names = parameter_names(model)
    for p in parts:
        if p not in names:
            raise CliError(f"--plane: unknown parameter name {p!r}; known: {', '.join(names)}")
    if parts[0] == parts[1]:
        raise CliError(f"--plane needs two different parameters, got {text!r}")
    return parts[0], parts[1]


def parse_grid(text):
    """``"lo:hi:n,lo:hi:n"`` -> two arrays (inclusive ranges)."""
    parts = str(text).split(",")
    if len(parts) != 2:
        raise CliError(f"--grid must be written xlo:xhi:nx,ylo:yhi:ny, got {text!r}")
    grids = []
    for part, axis in zip(parts, ("x", "y")):
        parts3 = part.split(":")
        if len(parts3) == 3:
            try:
                n = int(parts3[2])
            except ValueError:
                n = None
            if n is not None and n < 1:
                raise CliError(f"--grid: the {axis} grid is empty ({n} points), got {part!r}")
            try:
                reversed_ = float(parts3[1]) < float(parts3[0])
            except ValueError:
                reversed_ = False            # not numbers: parse_range says so
            if reversed_:
                raise CliError(f"--grid: the {axis} range is reversed (hi < lo), got {part!r}")
        grids.append(parse_range(part.strip(), f"--grid ({axis})"))
    return grids


def _options(args):
    """MapOptions, with the cell solves' tolerance changed only by an explicit ``--rtol``."""
    from ..maps import MapOptions

    opts = MapOptions()
    if args.rtol == DEFAULT_RTOL:
        return opts
    if not (math.isfinite(args.rtol) and 0 < args.rtol < 1):
        raise CliError(f"--rtol must be in (0, 1), got {args.rtol!r}")
    sh = opts.cpnf.shooting
    integ = dataclasses.replace(sh.integrator, rtol=args.rtol, atol=args.rtol * 1e-2)
    cpnf = dataclasses.replace(opts.cpnf, shooting=dataclasses.replace(sh, integrator=integ))
    return dataclasses.replace(opts, cpnf=cpnf)


class Progress:
    """``progress(done, total)`` of :func:`~hbgear.maps.state_map`: a tqdm bar when tqdm
    is importable, else one stderr line per finished row with the ETA."""

    def __init__(self, stream=None, use_tqdm=True):
        self.stream = sys.stderr if stream is None else stream
        self.t0 = None
        self.done0 = 0
        self.bar = None
        if use_tqdm:
            try:
                import tqdm
                self._tqdm = tqdm.tqdm
            except ImportError:
                self._tqdm = None
        else:
            self._tqdm = None

    def __call__(self, done, total):
        now = time.perf_counter()
        if self.t0 is None:          # the first call: the rows already in the store
            self.t0, self.done0 = now, done
            if self._tqdm is not None:
                self.bar = self._tqdm(total=total, initial=done, unit="row", desc="map",
                                      file=self.stream)
            elif done:
                print(f"map: {done}/{total} rows from the store", file=self.stream, flush=True)
            return
        if self.bar is not None:
            self.bar.update(done - self.bar.n)
            if done >= total:
                self.bar.close()
            return
        elapsed = now - self.t0
        rate = (done - self.done0) / elapsed if elapsed > 0 else math.inf
        eta = (total - done) / rate if rate > 0 else math.inf
        print(f"map: {done}/{total} rows ({100.0 * done / total:.0f} %), {elapsed:.1f} s, "
              f"ETA {eta:.1f} s", file=self.stream, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _client(address):
    """A dask.distributed Client connected to ``address`` (imported only here)."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise CliError("--scheduler needs dask.distributed, which is not installed: "
                       "pip install 'dask[distributed]'") from None
    try:
        return Client(address)
    except (OSError, TimeoutError) as err:
        raise CliError(f"--scheduler: cannot connect to {address!r}: {err}") from None


def cmd_map(args):
    """A state map on a parameter plane (:func:`hbgear.maps.state_map`)."""
    from ..maps import state_map
    from ..maps.store import MANIFEST

    system, omega = build_model(args)
    xname, yname = parse_plane(args.plane, system)
    xg, yg = parse_grid(args.grid)
    cells = xg.size * yg.size
    if cells > MAX_CELLS and not args.force:
        raise CliError(f"--grid has {cells} cells > {MAX_CELLS}: pass --force to run it")
    if args.workers < 1:
        raise CliError(f"--workers must be >= 1, got {args.workers}")
    if (args.resume or args.overwrite) and not args.out:
        raise CliError("--resume and --overwrite need --out STORE")
    if args.out:
        if os.path.isfile(args.out):
            raise CliError(f"--out must be a store directory, got the file {args.out!r}")
        if os.path.exists(os.path.join(args.out, MANIFEST)) and not (args.resume or args.overwrite):
            raise CliError(f"--out {args.out!r} exists: pass --resume (compute the missing rows) "
                           "or --overwrite")
    opts = _options(args)
    if omega is not None:
        if "omega" in (xname, yname):
            raise CliError("--set omega conflicts with --plane, which varies omega")
        opts = dataclasses.replace(opts, omega=omega)
    elif "omega" not in (xname, yname):
        raise CliError("neither --plane axis is omega: fix the frequency with --set omega=VALUE")
    progress = None if args.quiet else Progress()
    client = _client(args.scheduler) if args.scheduler else None
    t0 = time.perf_counter()
    try:
        sm = state_map(system, (xname, xg), (yname, yg), method=args.method,
                       direction=args.direction, executor=client, workers=args.workers,
                       store=args.out, resume=args.resume, overwrite=args.overwrite, options=opts,
                       force=args.force, progress=progress, curves=args.curves)
    finally:
        if progress is not None:
            progress.close()
        if client is not None:
            client.close()
    elapsed = time.perf_counter() - t0
    if sm.recomputed_rows:
        print(f"hbgear map: {sm.message}", file=sys.stderr)
    if args.json:
        print_json(sm.to_json_cells())
        return 0
    ny, nx = sm.shape
    print(f"{system.name}: {args.method} map of {xname} x {yname}, {nx} x {ny} cells "
          f"in {elapsed:.1f} s ({cells / max(elapsed, 1e-9):.1f} cells/s)")
    counts = {lab: int((sm.label == lab).sum()) for lab in sm.labels()}
    for lab, c in sorted(counts.items(), key=lambda kv: -kv[1]):
        print(f"  {lab:>8}: {c} cells")
    if args.out:
        print(f"  store: {args.out}")
    return 0


def cmd_plot(args):
    """A figure of a finished map store (:func:`hbgear.maps.load_map`)."""
    from .. import plots
    from ..maps import load_map
    from ..maps.store import MANIFEST

    if not os.path.isfile(os.path.join(args.store, MANIFEST)):
        raise CliError(f"STORE {args.store!r} is not a map store (no {MANIFEST})")
    try:
        sm = load_map(args.store)
    except ValueError as err:
        raise CliError(f"STORE: {err}") from None
    mesh = args.mesh
    if mesh is not None:
        if args.field == "label" and args.slice is None:
            raise CliError("--mesh draws a metric of one mesh: give --field nmdc|bmdc|dlc|... "
                           "or --slice (the label is the train's)")
        count = len(sm.meshes) if sm.meshes else 1
        if not 0 <= mesh < count:
            raise CliError(f"--mesh must be in 0..{count - 1} (the map's meshes), got {mesh}")
    try:
        if args.slice is not None:
            if not math.isfinite(args.slice):
                raise CliError(f"--slice must be finite, got {args.slice!r}")
            fields = ("nmdc", "bmdc", "dlc") if args.field == "label" else (args.field,)
            ax = plots.map_slice(sm, args.slice, fields=fields, title=args.title, mesh=mesh)
        elif args.field == "label":
            ax = plots.label_map(sm, title=args.title)
        else:
            ax = plots.metric_map(sm, args.field, title=args.title, mesh=mesh)
    except ValueError as err:      # a store without the per-mesh fields
        raise CliError(f"--mesh {mesh}: {err}") from None
    path = plots.save(ax, args.out)
    if args.json:
        out = {"store": args.store, "field": args.field, "figure": path,
               "shape": list(sm.shape), "labels": sm.labels()}
        if mesh is not None:
            out["mesh"] = mesh
        print_json(out)
    else:
        print(f"figure: {path}")
    return 0


def _positive_int(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def add_map_parser(sub):
    """Register ``hbgear map`` on the argparse sub-parsers ``sub``."""
    p = sub.add_parser("map", help="state map (I/P cells by CPNF, n/I by HB) on a parameter plane")
    add_common(p)
    for action in p._actions:                         # --out is the store directory here
        if action.dest == "out":
            action.metavar = "STORE"
            action.help = "store directory: every finished row is written at once"
    p.add_argument("--plane", default="omega:alpha", metavar="X:Y",
                   help="the two parameters (default omega:alpha)")
    p.add_argument("--grid", required=True, metavar="XLO:XHI:NX,YLO:YHI:NY",
                   help="inclusive grids of the two parameters")
    p.add_argument("--method", default="shooting", choices=list(MAP_METHODS) + list(MAP_METHOD_ALIASES),
                   metavar="{" + ",".join(MAP_METHODS) + "}",
                   help="shooting: I/P cells, each one CPNF step along the stable orbit; "
                        "harmonic_balance: the n/I labels of one AFT frequency response per row "
                        "(default shooting; the old names are aliases: "
                        + ", ".join(f"{a} = {m}" for a, m in MAP_METHOD_ALIASES.items()) + ")")
    p.add_argument("--direction", default="up", choices=list(MAP_DIRECTIONS),
                   help="sweep direction of the shooting rows (default up)")
    p.add_argument("--workers", type=_positive_int, default=1,
                   help="processes (default 1: in-process)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the rows on a dask.distributed scheduler (tcp://host:8786)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="compute only the rows missing from --out")
    g.add_argument("--overwrite", action="store_true", help="discard the rows of an existing --out")
    p.add_argument("--force", action="store_true", help=f"allow more than {MAX_CELLS} cells")
    p.add_argument("--curves", action="store_true",
                   help="continue every located bifurcation across the plane as a curve, stored "
                        "with the map (hbgear.maps.curves)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=cmd_map)
    return p


def add_plot_parser(sub):
    """Register ``hbgear plot`` on the argparse sub-parsers ``sub``."""
    p = sub.add_parser("plot", help="figure of a map store: label map, metric map or slice")
    p.add_argument("store", metavar="STORE", help="a store written by hbgear map --out")
    p.add_argument("--field", default="label", choices=list(PLOT_FIELDS))
    p.add_argument("--out", required=True, metavar="FIG.png", help="figure file")
    p.add_argument("--slice", type=float, default=None, metavar="Y",
                   help="draw the metrics along the row nearest Y instead of the map")
    p.add_argument("--mesh", type=int, default=None, metavar="J",
                   help="draw the metric of mesh J (0, 1, ... in model order) of a gear train "
                        "(default: the first mesh's)")
    p.add_argument("--title", default=None)
    p.add_argument("--json", action="store_true", help="print a JSON summary and nothing else")
    p.set_defaults(func=cmd_plot)
    return p

