"""The grid propagators' switching steps: by the interpolated flows against the switching kernel.

For a few cells of the ``miter7`` plane, one period of the motion (after a 300-period
transient from the static state) is timed over 200 periods on the grid propagators, state
only and with one tangent column (a Lyapunov run's load), with the switching steps taken
by the interpolated flows (:func:`hbgear.timedomain._propagator.dense_step`, the default)
and by the DOP853 switching kernel (``DENSE_SWITCHING = False``); each configuration runs
on a model of its own, since a ``System`` shares its propagators among its flows.  Also
printed: the kernel steps and switches per period, the interpolation error of the built
regions, and the error of 20 periods against the kernel alone at rtol 1e-13.

    python bench/bench_switching.py [--periods 200] [--repeats 3]
"""
import argparse
import time

import numpy as np

from hbgear import _backend
from hbgear.hb.reduction import observable_split
from hbgear.model import preset
from hbgear.shooting.lyapunov import estimate_exponent
from hbgear.timedomain import Flow, IntegratorOptions, static_state
from hbgear.timedomain import integrate

CELLS = ((0.39, 1.525, "a torus"), (0.2, 1.5, "1/1"), (0.4, 1.62, "1/1"),
         (0.1, 1.3, "0/1: no switching step"))


def run(alpha, omega, dense, periods, repeats):
    integrate.DENSE_SWITCHING = dense
    system = preset("miter7", alpha=alpha)
    opts = IntegratorOptions(rtol=1e-8, atol=1e-10)
    flow = Flow(system, omega, opts, ncol=1, grid_tangents=True).use_split(observable_split(system))
    state = flow.with_columns(0)
    T = flow.period
    x0 = static_state(system)
    x, section = state.advance(x0, 0.0, 300 * T, T * np.arange(21))
    best_s = best_t = np.inf
    for _ in range(repeats):
        c0 = state.counters.copy()
        t = time.perf_counter()
        state.advance(x, 0.0, periods * T)
        best_s = min(best_s, (time.perf_counter() - t) / periods)
        per = (state.counters - c0) / periods
        t = time.perf_counter()
        estimate_exponent(flow, x, periods=periods, min_periods=periods)
        best_t = min(best_t, (time.perf_counter() - t) / periods)
    fit = flow._gridbox[0][3][5]
    return best_s, best_t, per, fit, section


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    _backend.compile_now()
    run(0.2, 1.5, True, 20, 1)          # compile and warm up both paths
    run(0.2, 1.5, False, 20, 1)
    print("per period (best of %d runs of %d periods); kernel steps, switches per period"
          % (args.repeats, args.periods))
    print(f"{'alpha, Omega':12s} {'motion':24s} {'switching':>9s} {'state':>9s} {'+tangent':>9s} "
          f"{'kernel':>7s} {'switch':>7s} {'fit':>8s} {'err 20 T':>9s}")
    for alpha, omega, what in CELLS:
        system = preset("miter7", alpha=alpha)
        tight = Flow(system, omega, IntegratorOptions(propagator=False, rtol=1e-13, atol=1e-15))
        T = tight.period
        _, ref = tight.advance(static_state(system), 0.0, 20 * T, T * np.arange(21))
        for dense in (False, True):
            s, t, per, fit, section = run(alpha, omega, dense, args.periods, args.repeats)
            err = np.max(np.abs(section - ref))
            print(f"{alpha:.2f}, {omega:.3f} {what:24s} {'dense' if dense else 'kernel':>9s} "
                  f"{s * 1e6:7.1f}us {t * 1e6:7.1f}us {per[0]:7.2f} {per[2]:7.2f} "
                  f"{np.max(fit):8.1e} {err:9.1e}")
    integrate.DENSE_SWITCHING = True


if __name__ == "__main__":
    main()
