"""Frequency-response throughput: one FRC of the 7-DOF gear against a brute-force sweep.

The benchmark: the ``miter7`` preset at alpha = 0.2, Omega in [0.2, 2.5]:

- the DF FRC (mean + first harmonic), target under 0.3 s;
- the AFT FRC with H = 15, Hill stability included, target under 1 s;
- points per second of each, and the ratio to a brute-force time-domain sweep
  (``hbgear.timedomain.sweep``, default options: 600 transient periods at the
  first frequency, 300 at the next ones, 64 recorded) over the same
  frequencies -- the AFT curve's distinct Omega values, all of them unless
  ``--sweep-points`` asks for an evenly spread subsample, whose time is then
  scaled to the full count (the table says which) -- measured in the same run.

Each FRC time is the best of ``--repeat`` runs after one warm-up run (imports,
cached linear blocks, numba compilation of the sweep kernel are excluded). With
``--profile`` (on by default when a target is missed) cProfile shows where an
AFT and a DF run spend their time.

``--blas-threads K`` sets ``OPENBLAS_NUM_THREADS`` (and OMP/MKL) before numpy is
imported: on a shared machine, multithreaded LAPACK calls (Hill's ``eig``) can
take many times longer than single-threaded ones while other jobs run.

    python bench/bench_frc.py [--repeat 3] [--sweep-points N] [--blas-threads K]
                              [--profile | --no-profile]
"""
import argparse
import cProfile
import io
import os
import pstats
import sys
import time


def _blas_threads_from_argv(argv):
    """``--blas-threads K``: must act before numpy is imported."""
    for i, a in enumerate(argv):
        value = a.split("=", 1)[1] if a.startswith("--blas-threads=") else (
            argv[i + 1] if a == "--blas-threads" and i + 1 < len(argv) else None)
        if value is not None:
            for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
                os.environ[var] = value


_blas_threads_from_argv(sys.argv[1:])

import numpy as np  # noqa: E402


from hbgear import FRCOptions, frequency_response  # noqa: E402
from hbgear.model import preset  # noqa: E402
from hbgear.timedomain import get_backend, sweep  # noqa: E402

ALPHA = 0.2
OMEGA_RANGE = (0.2, 2.5)
HARMONICS = 15
TARGET_DF = 0.3          # s, target
TARGET_AFT = 1.0         # s, target, stability included
PROFILE_ROWS = 18
# the functions whose cumulative time the profile summary lists, by (file suffix, name)
KEY_FUNCTIONS = [
    ("frc.py", "frequency_response"), ("frc.py", "_first_point"), ("frc.py", "_continue"),
    ("frc.py", "_assemble"), ("continuation.py", "continuation"), ("continuation.py", "correct"),
    ("continuation.py", "_locate_fold"), ("solve.py", "solve"), ("aft.py", "residual"),
    ("aft.py", "_condensed"), ("aft.py", "_samples"), ("fourier.py", "galerkin"),
    ("describing.py", "residual"), ("describing.py", "element_harmonics"),
    ("hill.py", "hill"), ("hill.py", "_reduced_exponents"), ("hill.py", "element_galerkin"),
    ("hill.py", "hill_matrices"), ("reduction.py", "reduced_hill_matrix"),
    ("contact.py", "deadzone_galerkin"), ("contact.py", "contact_arcs"),
    ("_linalg.py", "eig"), ("fourier.py", "extrema"), ("frc.py", "step_hook"),
    ("frc.py", "_all_extremes"), ("frc.py", "_multipliers"),
]


def best_of(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times)), out


def profile(fn):
    pr = cProfile.Profile()
    pr.enable()
    fn()
    pr.disable()
    return pr


def profile_report(name, pr):
    buf = io.StringIO()
    stats = pstats.Stats(pr, stream=buf)
    total = stats.total_tt
    print(f"\n--- profile of the {name} FRC (total {total:.3f} s under cProfile) ---")
    print(f"{'function':<48} {'calls':>7} {'cumulative s':>13} {'share':>6}")
    by_key = {}
    for (path, _, func), (cc, nc, tt, ct, _) in stats.stats.items():
        for suffix, fname in KEY_FUNCTIONS:
            if path.endswith(suffix) and func == fname:
                by_key[(suffix, fname)] = (nc, ct)
    for key in KEY_FUNCTIONS:
        if key in by_key:
            nc, ct = by_key[key]
            print(f"{key[0] + ':' + key[1]:<48} {nc:>7} {ct:>13.3f} {100 * ct / total:>5.0f}%")
    stats.sort_stats("tottime").print_stats(PROFILE_ROWS)
    lines = [ln for ln in buf.getvalue().splitlines() if ln.strip()]
    start = next(i for i, ln in enumerate(lines) if ln.lstrip().startswith("ncalls"))
    print(f"\ntop {PROFILE_ROWS} by own time:")
    for ln in lines[start:start + PROFILE_ROWS + 1]:
        print("  " + ln.replace(os.path.dirname(os.path.dirname(os.path.abspath(__file__))) + "/", ""))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="FRC runs timed (best is reported)")
    ap.add_argument("--blas-threads", type=int, default=None,
                    help="BLAS/LAPACK threads (set before numpy is imported; default: unchanged)")
    ap.add_argument("--sweep-points", type=int, default=0,
                    help="time the sweep on this many of the FRC's frequencies and scale (0: all)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--profile", dest="profile", action="store_true", default=None)
    g.add_argument("--no-profile", dest="profile", action="store_false")
    args = ap.parse_args()

    system = preset("miter7", alpha=ALPHA)
    df_run = lambda: frequency_response(system, OMEGA_RANGE, method="df")              # noqa: E731
    aft_run = lambda: frequency_response(system, OMEGA_RANGE, method="aft", harmonics=HARMONICS)  # noqa: E731
    aft_nostab = lambda: frequency_response(system, OMEGA_RANGE, method="aft",              # noqa: E731
                                            harmonics=HARMONICS, options=FRCOptions(stability=False))
    aft_mono = lambda: frequency_response(system, OMEGA_RANGE, method="aft",                # noqa: E731
                                          harmonics=HARMONICS,
                                          options=FRCOptions(stability="monodromy"))
    df_run(), aft_run(), aft_mono()                                       # warm-up
    t_df, med_df, df = best_of(df_run, args.repeat)
    t_aft, med_aft, aft = best_of(aft_run, args.repeat)
    t_ns, med_ns, _ = best_of(aft_nostab, args.repeat)
    t_mo, med_mo, _ = best_of(aft_mono, args.repeat)

    grid = np.unique(aft.omega)
    sub = grid if not args.sweep_points or args.sweep_points >= grid.size else \
        grid[np.round(np.linspace(0, grid.size - 1, args.sweep_points)).astype(int)]
    sweep(system, grid[:1])                                              # numba compilation
    t0 = time.perf_counter()
    res = sweep(system, sub, direction="up")
    t_sub = time.perf_counter() - t0
    t_sweep = t_sub * grid.size / sub.size
    how = ("all of them" if sub.size == grid.size
           else f"{sub.size} of them, time scaled x{grid.size / sub.size:.2f}")

    print(f"hbgear FRC benchmark: miter7 preset, alpha = {ALPHA}, Omega in {list(OMEGA_RANGE)}; "
          f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}, "
          f"time-domain backend {get_backend()}")
    print(f"FRC times: best of {args.repeat} (median in brackets)\n")
    print("| run | points | time s | target s | points/s | sweep time / FRC time |")
    print("|---|---:|---:|---:|---:|---:|")
    rows = [("DF FRC (stability included)", df, t_df, med_df, TARGET_DF),
            (f"AFT FRC, H = {HARMONICS}, Hill stability (default)", aft, t_aft, med_aft, TARGET_AFT),
            (f"AFT FRC, H = {HARMONICS}, monodromy stability", aft, t_mo, med_mo, TARGET_AFT),
            (f"AFT FRC, H = {HARMONICS}, no stability", aft, t_ns, med_ns, None)]
    for name, r, t, med, target in rows:
        ok = "" if target is None else (" (met)" if t < target else " (MISSED)")
        print(f"| {name} | {r.omega.size} | {t:.3f} [{med:.3f}] | "
              f"{'-' if target is None else target}{ok} | {r.omega.size / t:.0f} | {t_sweep / t:.1f} |")
    periodic = int(np.sum(res.period > 0))
    print(f"| brute-force sweep up over the AFT curve's {grid.size} distinct Omega ({how}) | "
          f"{grid.size} | {t_sweep:.3f} | - | {grid.size / t_sweep:.0f} | 1 |")
    print(f"\nsweep: {periodic} of {sub.size} frequencies periodic; the FRC gives "
          f"{aft.omega.size} points with stability and impact state, unstable ones included, "
          f"in {t_aft:.2f} s; the sweep gives {sub.size} stable attractors in {t_sub:.2f} s")
    print(f"Hill stability costs {t_aft - t_ns:.3f} s of the AFT run "
          f"({100 * (t_aft - t_ns) / t_aft:.0f}%), monodromy stability {t_mo - t_ns:.3f} s")

    missed = t_df >= TARGET_DF or t_aft >= TARGET_AFT
    if args.profile or (args.profile is None and missed):
        profile_report(f"AFT (H = {HARMONICS})", profile(aft_run))
        profile_report("DF", profile(df_run))


if __name__ == "__main__":
    main()
