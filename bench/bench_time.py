"""Time-integration throughput: model periods per second of the 7-DOF gear.

Compares, in one run on one core:

- hbgear's compiled path with the grid propagators (the default),
- hbgear's switching DOP853 kernel alone (``propagator=False``),
- the baseline ``scipy.integrate.solve_ivp(method="DOP853", rtol=1e-10)``
  with the dead zone written as a plain numpy right-hand side (no events),

on the ``miter7`` preset at alpha = 0.2, Omega = 1.5 (teeth separate every period).
Each path's accuracy is its largest state error after ``--check`` periods against
a tight reference (the kernel at rtol 1e-13).

    python bench/bench_time.py [--periods 5000] [--baseline-periods 20]
"""
import argparse
import math
import time

import numpy as np
from scipy.integrate import solve_ivp


from hbgear.model import preset  # noqa: E402
from hbgear.timedomain import Flow, IntegratorOptions, static_state  # noqa: E402


def baseline_rhs(system, omega):
    Minv = np.linalg.inv(system.M)
    n = system.ndof

    def f(t, y):
        q, v = y[:n], y[n:]
        F = system.force(t, omega) - system.C @ v - system.K @ q - system.nonlinear_force(q, t, omega)
        return np.concatenate([v, Minv @ F])

    return f


def time_flow(system, omega, x0, periods, options, extremes=False):
    flow = Flow(system, omega, options)
    y, _ = flow.advance(x0, 0.0, 2 * flow.period)      # compile + build the propagators
    ext = np.array([np.inf, -np.inf]) if extremes else None
    t = time.perf_counter()
    flow.advance(y, 0.0, periods * flow.period, extremes=ext)
    return periods / (time.perf_counter() - t)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--periods", type=int, default=5000)
    ap.add_argument("--baseline-periods", type=int, default=20)
    ap.add_argument("--check", type=int, default=50, help="periods of the accuracy check")
    args = ap.parse_args()

    system = preset("miter7", alpha=0.2)
    omega = 1.5
    T = 2 * math.pi / omega
    x0 = static_state(system)
    ref = Flow(system, omega, IntegratorOptions(rtol=1e-13, atol=1e-15, propagator=False))
    x_ref, _ = ref.advance(x0, 0.0, args.check * T)

    rows = []
    for label, opts, ext in [
        ("hbgear propagators (default, rtol 1e-10)", IntegratorOptions(), False),
        ("hbgear propagators, extremes tracked", IntegratorOptions(), True),
        ("hbgear kernel only, rtol 1e-10", IntegratorOptions(propagator=False), False),
        ("hbgear kernel only, rtol 1e-8", IntegratorOptions(rtol=1e-8, atol=1e-10, propagator=False), False),
    ]:
        rate = time_flow(system, omega, x0, args.periods, opts, ext)
        x, _ = Flow(system, omega, opts).advance(x0, 0.0, args.check * T)
        rows.append((label, rate, np.max(np.abs(x - x_ref))))

    f = baseline_rhs(system, omega)
    t = time.perf_counter()
    sol = solve_ivp(f, (0.0, args.baseline_periods * T), x0, method="DOP853", rtol=1e-10, atol=1e-12)
    base_rate = args.baseline_periods / (time.perf_counter() - t)
    sol_c = solve_ivp(f, (0.0, args.check * T), x0, method="DOP853", rtol=1e-10, atol=1e-12)
    rows.append(("scipy solve_ivp DOP853 rtol 1e-10 (baseline)", base_rate,
                 np.max(np.abs(sol_c.y[:, -1] - x_ref))))
    del sol

    print(f"miter7 preset, alpha = 0.2, Omega = 1.5, one core; accuracy = max state error after "
          f"{args.check} periods vs the kernel at rtol 1e-13")
    print(f"{'path':<48} {'periods/s':>11} {'x baseline':>11} {'error':>10}")
    for label, rate, err in rows:
        print(f"{label:<48} {rate:>11.0f} {rate / base_rate:>11.0f} {err:>10.1e}")


if __name__ == "__main__":
    main()
