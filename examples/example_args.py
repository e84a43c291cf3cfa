"""The command line the sweep examples share: ``--points N``, ``--full`` and ``--out DIR``
(imported by ``fig_bifurcation_alpha.py``, ``fig_seed003_bifurcation.py`` and
``fig_seed003_damping.py``; not an example itself)."""
import argparse
from pathlib import Path


def sweep_parser(doc, default_points, full_points, out, full_label):
    """A parser with ``--points`` (frequencies per sweep), ``--full`` (``full_points``,
    ``full_label`` says what they are) and ``--out``; the first line of ``doc`` describes it.
    The caller may add its own arguments before parsing."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--points", type=int, default=default_points,
                        help=f"frequencies per sweep (default {default_points})")
    parser.add_argument("--full", action="store_true",
                        help=f"{full_label}, {full_points} points (overrides --points)")
    parser.add_argument("--out", type=Path, default=out, help=f"output folder (default {out})")
    return parser


def sweep_points(parser, args, full_points):
    """The number of frequencies asked for (an error through ``parser`` below 2)."""
    n = full_points if args.full else args.points
    if n < 2:
        parser.error(f"--points must be >= 2, got {n}")
    return n
