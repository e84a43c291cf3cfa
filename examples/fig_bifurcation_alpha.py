"""Brute-force bifurcation diagrams of the 7-DOF miter gear at alpha = 0.2 and 0.4.

Reproduces the brute-force validation slices (section 4.3) of
*Parametric Solution Domain Structures for Bifurcation and Non-Meshing Dynamic
Characteristics of Miter Gear Systems*: Runge-Kutta Poincaré points ``lam(tau = nT)``
against ``Omega`` in [1.2, 1.7], swept up and down, for the ``miter7`` preset
with mesh-stiffness modulation ``alpha = 0.2`` and ``alpha = 0.4``. Writes
``out/bifurcation_alpha_0.2.png`` and ``out/bifurcation_alpha_0.4.png`` next
to this script and prints, per sweep, the runs of ``I/P`` labels in Omega
order (``P = -``: not periodic up to 32 periods, i.e. quasi-periodic or
chaotic), to compare with the sequences the paper reports:

- alpha = 0.2: 1/1 -> 2/3 -> QP -> chaos -> 1/1
- alpha = 0.4: 0/1 -> 2/1 -> 2/3 -> 2/9 -> 2/18 -> chaos

Run ``python examples/fig_bifurcation_alpha.py [--points N | --full] [--out DIR]``;
each 101-point sweep takes 10 to 40 s.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from example_args import sweep_parser, sweep_points  # noqa: E402

from hbgear import plots  # noqa: E402
from hbgear.model import preset  # noqa: E402
from hbgear.timedomain import sweep  # noqa: E402

ALPHAS = (0.2, 0.4)          # the paper's two slices (its section 4.3)
OMEGA_RANGE = (1.2, 1.7)     # the Omega range of the I/P map plane
DEFAULT_POINTS = 101
FULL_POINTS = 401
B = 1.0                      # half-backlash of the miter7 preset
OUT = Path(__file__).resolve().parent / "out"


def point_label(p):
    """``I/P`` with ``P = -`` when not periodic, ``fail`` when the integration failed."""
    if not p.success:
        return "fail"
    return f"{p.impact_state}/{p.period if p.period else '-'}"


def runs(result):
    """Runs of equal labels in Omega order: ``"1.20-1.24: 0/1, 1.245-1.30: 1/-"``."""
    pts = sorted(result.points, key=lambda p: p.omega)
    out, start = [], 0
    for i in range(1, len(pts) + 1):
        if i == len(pts) or point_label(pts[i]) != point_label(pts[start]):
            lo, hi = pts[start].omega, pts[i - 1].omega
            span = f"{lo:.3f}" if i - 1 == start else f"{lo:.3f}-{hi:.3f}"
            out.append(f"{span}: {point_label(pts[start])}")
            start = i
    return ", ".join(out)


def main(argv=None):
    parser = sweep_parser(__doc__, DEFAULT_POINTS, FULL_POINTS, OUT, "full resolution")
    args = parser.parse_args(argv)
    n = sweep_points(parser, args, FULL_POINTS)
    omegas = np.linspace(*OMEGA_RANGE, n)
    for alpha in ALPHAS:
        system = preset("miter7", alpha=alpha)
        results = []
        for direction in ("up", "down"):
            t0 = time.perf_counter()
            res = sweep(system, omegas, direction=direction)
            results.append(res)
            print(f"alpha = {alpha}, sweep {direction} ({n} points, "
                  f"{time.perf_counter() - t0:.0f} s):\n  {runs(res)}")
        ax = plots.bifurcation_diagram(
            results, b=B, title=rf"miter7, $\alpha$ = {alpha}: brute-force sweeps up ($\blacktriangle$) "
                                rf"and down ($\blacktriangledown$)")
        path = plots.save(ax, args.out / f"bifurcation_alpha_{alpha}.png")
        print(f"  wrote {path}")
        import matplotlib.pyplot as plt
        plt.close(ax.figure)


if __name__ == "__main__":
    main()
