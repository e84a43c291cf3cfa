"""Start-up cost: ``import hbgear`` and the cold command line against their references.

In one run, each in fresh subprocesses, ``--repeats`` times (the minimum is reported,
the least disturbed by other load on the machine):

1. ``import numpy, scipy.linalg`` -- the floor any hbgear process pays;
2. ``import hbgear``;
3. the cold CLI: ``python -m hbgear frc --preset hb --omega 0.2:2.5 --method aft
   --harmonics 15 --json`` (interpreter start, imports, model build, numba's cache
   load of the AFT kernel, the FRC);
4. the same FRC in a warm process, on its compiled kernels (a fresh process starts in
   numpy, :func:`hbgear._backend.use_compiled`): one warm-up call, then the second timed.

Every subprocess runs with Python's bytecode cache on (``PYTHONDONTWRITEBYTECODE`` dropped
from its environment) after one untimed run of each command, as a user's shell has it:
otherwise every cold start would compile hbgear's sources.

It prints both ratios and whether the targets hold: ``import hbgear`` at most
:data:`IMPORT_TARGET` times the floor, the cold CLI at most :data:`CLI_TARGET` times
the warm FRC.  Run it with hbgear importable (``pip install -e .``, or ``PYTHONPATH``)
and numba's cache built (run the command once first)::

    OPENBLAS_NUM_THREADS=1 python bench/bench_startup.py --repeats 5
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import time

IMPORT_TARGET = 1.5     # import hbgear costs at most 1.5x numpy + scipy.linalg
CLI_TARGET = 3.0        # the cold CLI costs at most 3x the same FRC in a warm process
FRC_ARGS = ["frc", "--preset", "hb", "--omega", "0.2:2.5", "--method", "aft",
            "--harmonics", "15", "--json"]
WARM_CODE = """
import json, time
import hbgear
import hbgear._backend
hbgear._backend.compile_now()   # a warm process: its compiled kernels loaded and used
def once():
    t0, c0 = time.perf_counter(), time.process_time()
    hbgear.frequency_response(hbgear.preset("hb"), (0.2, 2.5), method="aft", harmonics=15,
                              throw=False)
    return time.perf_counter() - t0, time.process_time() - c0
once()                      # warm-up: imports, numba's cache load, first allocations
print(json.dumps(once()))
"""


ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def wall(cmd):
    """Wall-clock seconds of the subprocess ``cmd`` (its output discarded)."""
    return timed(cmd)[0]


def timed(cmd):
    """``(wall, cpu)`` seconds of the subprocess ``cmd``: its CPU time (user + system) is
    steadier than the wall time on a loaded machine."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=ENV)
    t1 = time.perf_counter()
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return t1 - t0, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def measure(repeats):
    """``{name: [seconds, ...]}`` for the four measurements, interleaved repeat by repeat
    so that a change of the machine's load touches all of them alike."""
    py = sys.executable
    out = {"numpy_scipy_linalg": [], "import_hbgear": [], "cli_cold": [], "frc_warm": [],
           "cli_cold_cpu": [], "frc_warm_cpu": []}
    wall([py, "-m", "hbgear", *FRC_ARGS])      # untimed: bytecode and numba's caches written
    subprocess.run([py, "-c", WARM_CODE], check=True, capture_output=True, env=ENV)
    for _ in range(repeats):
        out["numpy_scipy_linalg"].append(wall([py, "-c", "import numpy, scipy.linalg"]))
        out["import_hbgear"].append(wall([py, "-c", "import hbgear"]))
        w, c = timed([py, "-m", "hbgear", *FRC_ARGS])
        out["cli_cold"].append(w)
        out["cli_cold_cpu"].append(c)
        res = subprocess.run([py, "-c", WARM_CODE], check=True, capture_output=True, text=True,
                             env=ENV)
        w, c = json.loads(res.stdout.strip().splitlines()[-1])
        out["frc_warm"].append(w)
        out["frc_warm_cpu"].append(c)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="fresh subprocesses per measurement")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = ap.parse_args(argv)
    times = measure(args.repeats)
    best = {k: min(v) for k, v in times.items()}
    median = {k: sorted(v)[len(v) // 2] for k, v in times.items()}
    r_import = best["import_hbgear"] / best["numpy_scipy_linalg"]
    r_cli = best["cli_cold"] / best["frc_warm"]
    r_cpu = best["cli_cold_cpu"] / best["frc_warm_cpu"]
    if args.json:
        print(json.dumps(dict(times=times, min=best, median=median, import_ratio=r_import,
                              cli_ratio=r_cli, cli_cpu_ratio=r_cpu), indent=1))
        return 0
    print(f"{'':28}{'min':>8}{'median':>9}   (s, {args.repeats} fresh subprocesses each; "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')})")
    for key, label in (("numpy_scipy_linalg", "import numpy, scipy.linalg"),
                       ("import_hbgear", "import hbgear"),
                       ("cli_cold", "cold CLI frc (hb, aft, H=15)"),
                       ("frc_warm", "same FRC, warm process"),
                       ("cli_cold_cpu", "cold CLI, CPU time"),
                       ("frc_warm_cpu", "warm FRC, CPU time")):
        print(f"{label:28}{best[key]:8.3f}{median[key]:9.3f}")
    print(f"import hbgear / numpy+scipy.linalg = {r_import:.2f} (target <= {IMPORT_TARGET}: "
          f"{'holds' if r_import <= IMPORT_TARGET else 'MISSED'})")
    print(f"cold CLI / warm FRC              = {r_cli:.2f} (target <= {CLI_TARGET}: "
          f"{'holds' if r_cli <= CLI_TARGET else 'MISSED'})")
    print(f"  the same in CPU time           = {r_cpu:.2f} (steadier where the machine is loaded)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
