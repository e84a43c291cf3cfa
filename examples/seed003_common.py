"""Shared pieces of the studies of the ``bevel_dimensional`` preset (imported by the
``fig_seed003_*`` scripts and by ``bench/bench_seed003.py``).

- :func:`initial_state`: the static equilibrium plus a tiny asymmetric
  perturbation. The miter pair is mirror-symmetric (``x1 = -x2``, ...), the
  static state lies in that invariant subspace and the integration keeps it
  there to rounding; some symmetric orbits are unstable to antisymmetric
  disturbances (e.g. at Omega = 0.4, multiplier 2.7), so a sweep from the
  exact static state would report them as attractors.
- :func:`study`: the up and down sweeps of one damping ratio, with every point
  that is not periodic up to ``pmax`` classified by its largest Lyapunov
  exponent (``QP``: zero, ``C``: positive, ``P``: negative, i.e. periodic of a
  longer period).
"""
from __future__ import annotations

import numpy as np

from hbgear.shooting import lyapunov_exponent
from hbgear.timedomain import SweepOptions, sweep
from hbgear.timedomain.integrate import static_state

OMEGA_RANGE = (0.1, 2.5)       # the frequency range of the friction-and-clearance paper
PERTURBATION = 1e-6            # size of the symmetry-breaking start disturbance (in b_c)
NON_PERIODIC = ("QP", "C")


def initial_state(system, seed=0):
    """Static equilibrium plus a ``PERTURBATION``-sized random displacement."""
    x = static_state(system)
    x[:system.ndof] += PERTURBATION * np.random.default_rng(seed).standard_normal(system.ndof)
    return x


def classify(system, point, lyap_periods, lyap_blocks=10):
    """``"P<n>"`` for a periodic sweep point, else the Lyapunov label ``QP``, ``C`` or ``P``."""
    if not point.success:
        return "fail"
    if point.period:
        return f"P{point.period}"
    res = lyapunov_exponent(system, point.omega, point.state, transient=0, periods=lyap_periods,
                            blocks=lyap_blocks)
    return res.label


def study(system, omegas, *, lyap_periods=400, options=None):
    """Sweeps up and down over ``omegas`` with the labels of their points.

    Returns
    -------
    results : list of SweepResult
        Up, then down.
    labels : list of list of str
        One label per point of each sweep, in sweep order.
    """
    opts = options or SweepOptions()
    results = [sweep(system, omegas, direction=d, x0=initial_state(system), options=opts)
               for d in ("up", "down")]
    labels = [[classify(system, p, lyap_periods) for p in r.points] for r in results]
    return results, labels


def non_periodic_fraction(labels):
    """Fractions of the points (both sweeps) labelled ``QP`` and ``C``."""
    flat = [lab for run in labels for lab in run]
    return {lab: sum(v == lab for v in flat) / len(flat) for lab in NON_PERIODIC}


def label_runs(result, labels):
    """Runs of equal labels in Omega order: ``"0.100-0.560: P1, 0.570: C, ..."``."""
    pairs = sorted(zip((p.omega for p in result.points), labels))
    out, start = [], 0
    for i in range(1, len(pairs) + 1):
        if i == len(pairs) or pairs[i][1] != pairs[start][1]:
            lo, hi = pairs[start][0], pairs[i - 1][0]
            span = f"{lo:.3f}" if i - 1 == start else f"{lo:.3f}-{hi:.3f}"
            out.append(f"{span}: {pairs[start][1]}")
            start = i
    return ", ".join(out)


def jumps(result, threshold):
    """Frequencies between consecutive points where ``lam_max`` jumps by more than ``threshold``."""
    pts = sorted(result.points, key=lambda p: p.omega)
    return [(a.omega, b.omega, b.lam_max - a.lam_max) for a, b in zip(pts[:-1], pts[1:])
            if abs(b.lam_max - a.lam_max) > threshold]
