"""The effect of the mesh damping ratio on the extent of chaos in the dimensional miter
pair (section 3.2 of the paper on a miter gear pair with tooth friction, backlash and
bearing clearance built from physical data).

Bifurcation diagrams of the ``bevel_dimensional`` preset for zeta_m = 0.06, 0.07 and
0.08 (Omega in [0.1, 2.5], swept up and down), and a bar chart of the
fraction of the sweep points that are not periodic, split into
quasi-periodic (QP, largest Lyapunov exponent zero) and chaotic (C,
positive). Writes ``examples/out/seed003_damping.png`` and
``examples/out/seed003_nonperiodic.png`` and prints the fractions, to compare
with the paper: more damping shrinks the chaotic ranges.

Run ``python examples/fig_seed003_damping.py [--points N | --full] [--out DIR]``;
the default (81 points) takes about a minute and a half, ``--full`` (241 points and
2000-period Lyapunov estimates) some ten minutes.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from example_args import sweep_parser, sweep_points  # noqa: E402
from seed003_common import OMEGA_RANGE, label_runs, non_periodic_fraction, study  # noqa: E402

from hbgear import plots  # noqa: E402
from hbgear.model import preset  # noqa: E402

ZETAS = (0.06, 0.07, 0.08)    # the paper's three damping ratios
DEFAULT_POINTS = 81
FULL_POINTS = 241
OUT = Path(__file__).resolve().parent / "out"


def main(argv=None):
    parser = sweep_parser(__doc__, DEFAULT_POINTS, FULL_POINTS, OUT, "the paper's resolution")
    args = parser.parse_args(argv)
    n = sweep_points(parser, args, FULL_POINTS)
    import matplotlib.pyplot as plt

    omegas = np.linspace(*OMEGA_RANGE, n)
    fig, axes = plt.subplots(len(ZETAS), 1, figsize=(9, 3.2 * len(ZETAS)), sharex=True)
    fractions = {}
    for ax, zeta in zip(axes, ZETAS):
        system = preset("bevel_dimensional", zeta_m=zeta)
        t0 = time.perf_counter()
        results, labels = study(system, omegas, lyap_periods=2000 if args.full else 400)
        fractions[zeta] = non_periodic_fraction(labels)
        print(f"zeta_m = {zeta}: {n} points up and down in {time.perf_counter() - t0:.0f} s; "
              f"QP {fractions[zeta]['QP']:.3f}, C {fractions[zeta]['C']:.3f}")
        for res, lab in zip(results, labels):
            print(f"  {res.direction}: {label_runs(res, lab)}")
        plots.bifurcation_diagram(results, ax=ax, b=system.mesh.b,
                                  title=rf"bevel_dimensional, $\zeta_m$ = {zeta}")
    axes[-1].set_xlabel(r"frequency ratio $\Omega = \omega_m / \omega_n$")
    fig.tight_layout()
    print(f"wrote {plots.save(fig, args.out / 'seed003_damping.png')}")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5, 3.6))
    x = np.arange(len(ZETAS))
    qp = [fractions[z]["QP"] for z in ZETAS]
    c = [fractions[z]["C"] for z in ZETAS]
    ax.bar(x, c, color="tab:red", label="chaotic (C)")
    ax.bar(x, qp, bottom=c, color="tab:orange", label="quasi-periodic (QP)")
    ax.set_xticks(x, [str(z) for z in ZETAS])
    ax.set_xlabel(r"mesh damping ratio $\zeta_m$")
    ax.set_ylabel("fraction of the sweep points")
    ax.set_title(rf"non-periodic motion, $\Omega \in$ [{OMEGA_RANGE[0]}, {OMEGA_RANGE[1]}], {n} points")
    ax.legend()
    fig.tight_layout()
    print(f"wrote {plots.save(fig, args.out / 'seed003_nonperiodic.png')}")
    plt.close(fig)
    (args.out / "seed003_nonperiodic.json").write_text(json.dumps(
        {"points": n, "fractions": {str(z): fractions[z] for z in ZETAS}}, indent=1))


if __name__ == "__main__":
    main()
