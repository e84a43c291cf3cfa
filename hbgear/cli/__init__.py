"""The ``hbgear`` command line.

Sub-commands::

    hbgear demo                                   # the flagship chart on the miter7 preset
    hbgear simulate --preset miter7 --set omega=1.5 --periods 100 --json
    hbgear sweep --preset miter7 --set alpha=0.2 --omega 1.2:1.7:26 --json
    hbgear sweep --preset bevel_dimensional --set zeta_m=0.08 --omega 0.1:2.5:241 --json
    hbgear frc --preset miter7 --set alpha=0.1 --omega 1.2:1.7 --method aft --harmonics 15 --json
    hbgear orbit --preset miter7 --set omega=1.5 --set alpha=0.2 --period 1 --json
    hbgear continue --preset miter7 --set alpha=0.2 --omega 1.2:1.7 --period 1 --json
    hbgear locus --preset cpnf --kind fold --start omega=1.42,alpha=0.1 --param alpha:0.05:0.55
    hbgear map --preset miter7 --plane omega:alpha --grid 1.2:1.7:21,0.05:0.55:21 \\
        --workers 2 --out STORE
    hbgear plot STORE --field label --out map.png
    hbgear report STORE --out report.html          # the explorer page (also FRC, sweep files)
    hbgear orbit --preset idler --set omega=1.0 --json   # a train of two meshes
    hbgear sweep --model train.py --set alpha=0.3 --omega 0.5:2.5:41 --json

Parameters come from ``--preset NAME`` (or ``--model FILE.py``, a file whose
``model(**params)`` returns a System built with :func:`hbgear.model.build`) and
repeatable ``--set key=value`` (the field names of the model's parameter dataclass,
plus ``omega``).
The old preset names ``cpnf``, ``hb`` (both ``miter7``) and ``seed003``
(``bevel_dimensional``) are accepted as aliases.
``--json`` prints one machine-readable result on stdout and nothing else;
``--out FILE`` saves it (JSON, or CSV for a ``.csv`` name).
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from .. import __version__

# the sub-commands in the order of the help: the module (hbgear.cli.<module>) and the
# function that registers each; a command line imports only its own command's module
COMMANDS = {"demo": ("demo", "add_demo_parser"), "simulate": ("timedomain", "add_simulate_parser"),
            "frc": ("frc", "add_frc_parser"), "orbit": ("shooting", "add_orbit_parser"),
            "continue": ("shooting", "add_continue_parser"),
            "locus": ("locus", "add_locus_parser"), "map": ("maps", "add_map_parser"),
            "plot": ("maps", "add_plot_parser"), "sweep": ("timedomain", "add_sweep_parser"),
            "report": ("report", "add_report_parser")}


class _Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose help formatter reads the terminal's width itself:
    argparse's own imports :mod:`shutil` (with its compression modules) for it, on every
    ``add_argument`` of a cold start.  The width is ``shutil.get_terminal_size``'s: the
    ``COLUMNS`` variable, else the terminal's, else 80."""

    def _get_formatter(self):
        try:
            width = int(os.environ["COLUMNS"])
        except (KeyError, ValueError):
            try:
                width = os.get_terminal_size(sys.__stdout__.fileno()).columns
            except (AttributeError, ValueError, OSError):
                width = 80
        return self.formatter_class(prog=self.prog, width=max(width, 1) - 2)


def make_parser(only=None):
    """The ``hbgear`` parser; with ``only`` (a sub-command's name) just that sub-command,
    the parser a command line naming it needs (building the others costs a few
    milliseconds of a cold start)."""
    parser = _Parser(prog="hbgear", description=__doc__.split("\n")[0])
    parser.add_argument("--version", action="version", version=f"hbgear {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, (module, add) in COMMANDS.items():
        if only is None or name == only:
            getattr(importlib.import_module(f"{__name__}.{module}"), add)(sub)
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
    argv = sys.argv[1:] if argv is None else list(argv)
    return run(make_parser(argv[0] if argv and argv[0] in COMMANDS else None), argv)


if __name__ == "__main__":
    sys.exit(main())
