"""Bifurcation diagram of the dimensional miter pair with tooth friction and bearing
clearance at zeta_m = 0.07 (section 3.1 of the paper on a miter gear pair with tooth
friction, backlash and bearing clearance built from physical data), with phase
portraits and Poincaré maps at chosen frequencies.

The model is the ``bevel_dimensional`` preset (the paper's dimensional data,
tooth friction mu = 0.05, bearing clearance b_j / b_c = 1). Runge-Kutta
(DOP853) Poincaré points of the relative mesh displacement ``lam(tau = nT)``
against the frequency ratio Omega in [0.1, 2.5], swept up and down; points
that do not repeat within 32 periods are classified by their largest
Lyapunov exponent (QP or C). Writes into ``examples/out/``:

- ``seed003_bifurcation.png``: the diagram;
- ``seed003_phase.png``: phase portraits ``(lam, lam')`` with their Poincaré
  points at Omega = 0.5, 0.85, 1.0 and 1.2;

and prints the label runs of each sweep, the jumps of ``max lam``, and the
special points of the period-1 branch continued by shooting (CPNF) from
Omega = 0.75 to 0.95, to compare with the paper: a jump near 0.57, period
doubling from about 0.87 into chaos.

Run ``python examples/fig_seed003_bifurcation.py [--points N | --full] [--out DIR]``;
the default (81 points) takes about a minute, ``--full`` (241 points, the
paper's resolution, and 2000-period Lyapunov estimates) several minutes.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from example_args import sweep_parser, sweep_points  # noqa: E402
from seed003_common import OMEGA_RANGE, initial_state, jumps, label_runs, study  # noqa: E402

from hbgear import plots  # noqa: E402
from hbgear.model import preset  # noqa: E402
from hbgear.shooting import continue_orbit, periodic_orbit  # noqa: E402
from hbgear.timedomain import phase_portrait  # noqa: E402

DEFAULT_POINTS = 81
FULL_POINTS = 241             # the paper's Omega grid 0.1:0.01:2.5
PORTRAIT_OMEGAS = (0.5, 0.85, 1.0, 1.2)
JUMP = 0.05                   # a change of max lam larger than this between neighbours is a jump
BRANCH = (0.75, 0.95)         # the P1 branch continued across the first jump into chaos
OUT = Path(__file__).resolve().parent / "out"


def main(argv=None):
    parser = sweep_parser(__doc__, DEFAULT_POINTS, FULL_POINTS, OUT, "the paper's resolution")
    parser.add_argument("--zeta", type=float, default=0.07, help="mesh damping ratio (default 0.07)")
    args = parser.parse_args(argv)
    n = sweep_points(parser, args, FULL_POINTS)
    import matplotlib.pyplot as plt

    system = preset("bevel_dimensional", zeta_m=args.zeta)
    omegas = np.linspace(*OMEGA_RANGE, n)
    t0 = time.perf_counter()
    results, labels = study(system, omegas, lyap_periods=2000 if args.full else 400)
    print(f"bevel_dimensional, zeta_m = {args.zeta}: {n} points up and down in "
          f"{time.perf_counter() - t0:.0f} s")
    for res, lab in zip(results, labels):
        print(f"  {res.direction}: {label_runs(res, lab)}")
        print(f"  {res.direction} jumps of max lam > {JUMP}: "
              + ", ".join(f"{a:.3f}->{b:.3f} ({d:+.3f})" for a, b, d in jumps(res, JUMP)))
    start = periodic_orbit(system, BRANCH[0], period=1, guess=initial_state(system))
    branch = continue_orbit(system, *BRANCH, period=1, guess=start.x0, throw=False)
    print(f"  P1 branch {BRANCH[0]} -> {BRANCH[1]} by CPNF ({branch.stop_reason}): "
          + ", ".join(f"{sp.kind} at {sp.p:.4f}" for sp in branch.special_points))
    ax = plots.bifurcation_diagram(
        results, b=system.mesh.b,
        title=rf"bevel_dimensional, $\zeta_m$ = {args.zeta}: Poincaré points of $\lambda$, "
              "swept up and down")
    ax.set_xlabel(r"frequency ratio $\Omega = \omega_m / \omega_n$")
    print(f"  wrote {plots.save(ax, args.out / 'seed003_bifurcation.png')}")
    plt.close(ax.figure)

    fig, axes = plt.subplots(1, len(PORTRAIT_OMEGAS), figsize=(4 * len(PORTRAIT_OMEGAS), 3.6))
    for ax, w in zip(axes, PORTRAIT_OMEGAS):
        pp = phase_portrait(system, w, x0=initial_state(system), transient=600, periods=200)
        plots.phase_portrait(pp, ax=ax, title=rf"$\Omega$ = {w}, P = {pp.period or '-'}")
        print(f"  phase portrait at Omega = {w}: period {pp.period or 'none up to 32'}")
    fig.tight_layout()
    print(f"  wrote {plots.save(fig, args.out / 'seed003_phase.png')}")
    plt.close(fig)


if __name__ == "__main__":
    main()
