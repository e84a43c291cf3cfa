"""The damping study of the dimensional miter pair (``bevel_dimensional``): wall time of
hbgear against ``solve_ivp``.

The study is the brute-force sweeps of the ``bevel_dimensional`` preset (tooth
friction, bearing clearances) over Omega in [0.1, 2.5] at ``--points``
frequencies, up and down, for zeta_m = 0.06, 0.07 and 0.08, with the
default :class:`~hbgear.timedomain.SweepOptions` (600 transient periods at the
first point, 300 at the next ones, 64 recorded). hbgear runs all of it; the
Lyapunov classification of the non-periodic points is timed apart.

The baseline is ``scipy.integrate.solve_ivp(method="DOP853", rtol=1e-10,
atol=1e-12)`` with the model written as a plain numpy right-hand side
(``System.force``, ``nonlinear_force`` and ``friction_force``: no events, no
stops at the friction switches), timed on ``--sample`` frequencies for
``--baseline-periods`` periods each in the same run and scaled to the
number of periods of the study. The accuracy of both is the distance of the
state after 20 periods from a tight reference (the kernel at rtol 1e-13) at a
periodic point.

    python bench/bench_seed003.py [--points 241] [--sample 3] [--baseline-periods 60]
"""
import argparse
import importlib.util
import os
import time

import numpy as np
from scipy.integrate import solve_ivp

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def _example_module(name):
    """The module ``examples/<name>.py``, loaded from its file: the examples are scripts,
    not a package on the path."""
    found = importlib.util.spec_from_file_location(name, os.path.join(ROOT, "examples", name + ".py"))
    module = importlib.util.module_from_spec(found)
    found.loader.exec_module(module)
    return module


_common = _example_module("seed003_common")
OMEGA_RANGE, classify, initial_state = _common.OMEGA_RANGE, _common.classify, _common.initial_state

from hbgear.model import preset  # noqa: E402
from hbgear.timedomain import Flow, IntegratorOptions, SweepOptions, sweep  # noqa: E402

ZETAS = (0.06, 0.07, 0.08)
CHECK_OMEGA = 0.5         # a periodic point (P1, bearing-clearance crossings every period)
CHECK_PERIODS = 20


def baseline_rhs(system, omega):
    Minv = np.linalg.inv(system.M)
    n = system.ndof

    def f(t, y):
        q, v = y[:n], y[n:]
        F = (system.force(t, omega) - system.C @ v - system.K @ q
             - system.nonlinear_force(q, t, omega) - system.friction_force(q, v, t, omega))
        return np.concatenate([v, Minv @ F])

    return f


def baseline(system, omega, x0, periods):
    T = 2 * np.pi / omega
    sol = solve_ivp(baseline_rhs(system, omega), (0.0, periods * T), x0, method="DOP853",
                    rtol=1e-10, atol=1e-12)
    return sol.y[:, -1], sol.nfev


def study_periods(n, opts):
    """Periods integrated by one sweep of ``n`` points."""
    return opts.transient + (n - 1) * opts.transient_next + n * opts.n_record


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--points", type=int, default=241)
    ap.add_argument("--sample", type=int, default=3, help="frequencies timed with solve_ivp")
    ap.add_argument("--baseline-periods", type=int, default=60)
    ap.add_argument("--lyapunov-periods", type=int, default=400)
    args = ap.parse_args()
    omegas = np.linspace(*OMEGA_RANGE, args.points)
    opts = SweepOptions()

    system = preset("bevel_dimensional")
    Flow(system, 1.0).advance(initial_state(system), 0.0, 1.0)       # compile
    # accuracy at a periodic point
    x0 = initial_state(system)
    T = 2 * np.pi / CHECK_OMEGA
    f = Flow(system, CHECK_OMEGA)
    x0, _ = f.advance(x0, 0.0, 600 * T)
    ref = Flow(system, CHECK_OMEGA, IntegratorOptions(rtol=1e-13, atol=1e-15))
    ref.reset(x0)
    x_ref, _ = ref.advance(x0, 0.0, CHECK_PERIODS * T)
    fk = Flow(system, CHECK_OMEGA)
    fk.reset(x0)
    err_kernel = np.max(np.abs(fk.advance(x0, 0.0, CHECK_PERIODS * T)[0] - x_ref))
    err_base = np.max(np.abs(baseline(system, CHECK_OMEGA, x0, CHECK_PERIODS)[0] - x_ref))

    total_sweep, total_lyap, nonper, periods = 0.0, 0.0, 0, 0
    for zeta in ZETAS:
        system = preset("bevel_dimensional", zeta_m=zeta)
        for direction in ("up", "down"):
            t0 = time.perf_counter()
            res = sweep(system, omegas, direction=direction, x0=initial_state(system), options=opts)
            total_sweep += time.perf_counter() - t0
            periods += study_periods(args.points, opts)
            t0 = time.perf_counter()
            for p in res.points:
                if p.success and not p.period:
                    classify(system, p, args.lyapunov_periods)
                    nonper += 1
            total_lyap += time.perf_counter() - t0
        print(f"zeta_m = {zeta}: done, {total_sweep:.0f} s of sweeps so far", flush=True)

    system = preset("bevel_dimensional")
    sample = np.linspace(*OMEGA_RANGE, args.sample + 2)[1:-1]
    t_base, nfev = 0.0, 0
    for w in sample:
        x = initial_state(system)
        t0 = time.perf_counter()
        _, ne = baseline(system, float(w), x, args.baseline_periods)
        t_base += time.perf_counter() - t0
        nfev += ne
    per_period = t_base / (args.sample * args.baseline_periods)
    est = per_period * periods
    print(f"\nbevel_dimensional damping: {len(ZETAS)} damping ratios x {args.points} frequencies x "
          f"up/down = {periods} periods")
    print(f"  hbgear sweeps           {total_sweep:8.1f} s   ({periods / total_sweep:8.0f} periods/s)")
    print(f"  + Lyapunov ({nonper:3d} points, {args.lyapunov_periods} periods each) {total_lyap:6.1f} s")
    print(f"  solve_ivp (estimated)   {est:8.0f} s   ({1 / per_period:8.1f} periods/s, from "
          f"{args.sample} x {args.baseline_periods} periods, {nfev} evaluations)")
    print(f"  speed-up of the sweeps  {est / total_sweep:8.0f} x")
    print(f"  error after {CHECK_PERIODS} periods at Omega = {CHECK_OMEGA}: hbgear {err_kernel:.1e}, "
          f"solve_ivp {err_base:.1e}")


if __name__ == "__main__":
    main()
