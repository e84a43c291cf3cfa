"""hbgear against a peer harmonic-balance tool, side by side in one run.

Two problems, both continued with H = 7 harmonics:

1. NLvib's example 01, ``q'' + 0.05 q' + q + 0.1 q^3 = 0.18 cos(Omega t)``,
   N = 29 time samples, Omega from 0.5 to 1.6, about 190 points;
2. the one-DOF spur gear with ``F_a = 0.05``,
   ``x'' + 0.1 x' + f(x) = 0.1 + 0.05 cos(Omega t)`` (b = 1, preset ``spur1dof``),
   N = 128, Omega from 1.5 down to 0.3, largest step 0.02.

The peer is ``harmonicbalance`` 0.2.0 from PyPI. With ``--install-peers`` it is
installed into a throwaway virtual environment (a temporary directory, or
``--venv``, never inside this repository) and run in a subprocess of that
environment's python by a small driver script written next to it. The driver
times only the continuation (``PredictorCorrectorSolver.solve()``) and prints
the timing and the curve as JSON. Without ``--install-peers`` only hbgear and
the reference run, and the peer is reported as skipped.

The peer's API (read from the installed source, ``harmonicbalance/*.py``):

- ``Fourier(omega, n)`` holds ``x = c_dc + sum_k a_k cos(k w t) + b_k sin(k w t)``
  (``coeffs() = [c_dc, a_1..a_n, b_1..b_n]``); ``X.dt()`` differentiates,
  ``X * Y``, ``X ** p`` and ``X.nonlinearity(f)`` go through the time domain
  with ``N = 4 n + 1`` samples (``_to_time_domain(osr=4)``; the oversampling
  ratio is not a parameter of the public API).
- ``PredictorCorrectorSolver(residual, X0, alpha_start, alpha_end, alpha_step,
  use_jac=False, **root_kwargs).solve()`` continues in ``X0.omega`` (which must
  equal ``alpha_start``): a secant predictor of fixed length ``alpha_step`` in
  the unscaled space ``(coefficients, omega)``, corrected by
  ``scipy.optimize.root`` on the residual plus the hypersphere constraint
  ``|y - y_prev|^2 = alpha_step^2``. ``use_jac=True`` passes a central-difference
  Jacobian to ``root``; otherwise ``hybr`` builds its own by forward differences.
  The step never adapts, an unconverged corrector is kept without notice, there
  is no step limit, and it stops only once omega leaves
  ``[min(start, end), max(start, end)]`` (so the last point lies outside).
  Every corrector call prints its runtime (``@timer``); the driver sends that
  to a buffer.

To get N = 128 for the gear, the driver replaces ``Fourier._to_time_domain`` by
the same formula with ``N = 128`` samples (with N = 4n + 1 = 29 it keeps the
original). The driver also wraps the corrector to count unconverged steps and
to stop after ``max_steps`` (the peer has no such guard; at 29 samples it
zig-zags for ever near the gear's resonance).

Accuracy: every curve's fundamental amplitude ``a1`` and ``max x`` are compared
with a time-integration reference (:func:`hbgear.timedomain.sweep` up and down
over a grid of frequencies, period-1 points only; ``a1`` from the FFT of one
period of 512 samples, ``max x`` from the densely sampled period). The curve is
interpolated at each reference frequency on every segment that brackets it (a
cubic spline in the chord length along the curve), and the deviation is the
distance to the nearest branch; the table gives the largest over the grid.

Timings are the best of ``--repeats`` runs (the machine is shared); hbgear is
warmed up once before it is timed.

    python bench/bench_peers.py                    # hbgear and the reference only
    python bench/bench_peers.py --install-peers    # + harmonicbalance 0.2.0
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import tempfile
import time
import venv

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

from hbgear.continuation import ContinuationOptions, continuation  # noqa: E402
from hbgear.frc import FRCOptions, frequency_response, make_problem  # noqa: E402
from hbgear.model import preset  # noqa: E402
from hbgear.timedomain import Flow, sweep  # noqa: E402

PEER = "harmonicbalance"
PEER_VERSION = "0.2.0"
TARGET_RATIO = 5.0
TARGET_DEVIATION = 2e-3
FINE = 4096           # samples of a period for max x (both tools, same routine)
REF_SAMPLES = 512     # samples of one period of the reference for its FFT

# ----------------------------------------------------------------------- problems
# peer_step: the peer's fixed arclength step (unscaled).  0.05 gives the ~190
# points of the Duffing reference; 0.02 is the gear's "max step".
# hb_ds_max: hbgear's largest step (in its scaled units, x / |x0|_inf), chosen
# for a comparable number of points (194 and 189).
PROBLEMS = {
    "duffing": dict(
        title="Duffing (NLvib ex. 01)", preset="duffing", H=7, N=29, start=0.5, end=1.6,
        peer_step=0.05, peer_use_jac=False, hb_ds_max=0.2,
        ref_grid=np.unique(np.r_[np.round(np.arange(0.5, 1.6001, 0.02), 4), 1.11, 1.12, 1.26, 1.265])),
    "gear": dict(
        title="1-DOF gear, F_a = 0.05", preset="spur1dof", H=7, N=128, start=1.5, end=0.3,
        peer_step=0.02, peer_use_jac=True, hb_ds_max=0.02,
        ref_grid=np.unique(np.r_[np.round(np.arange(0.3, 1.5001, 0.02), 4), 0.44, 0.45, 0.455, 0.46,
                                 0.70, 0.74, 0.745, 0.75])),
}

# ----------------------------------------------------------------------- the peer's driver
DRIVER = r'''
import contextlib, io, json, sys, time
import numpy as np
from harmonicbalance.fourier import Fourier
import harmonicbalance.predictorcorrector as pc
from harmonicbalance.predictorcorrector import PredictorCorrectorSolver

cfg = json.loads(sys.argv[1])
n, NS = cfg["H"], cfg["N"]
if NS != 4 * n + 1:       # the peer hard-codes N = 4 n + 1 (osr = 4): same formula, NS samples
    def _to_time_domain(self, osr=4):
        c = np.hstack([self.coeff_dc, 0.5 * (self.coeffs_cos - 1j * self.coeffs_sin)])
        return np.fft.irfft(NS * c, n=NS)
    Fourier._to_time_domain = _to_time_domain


class MaxSteps(Exception):
    pass


_corrector = pc.fouriersolve_arclength
stats = {"steps": 0, "unconverged": 0}


def counted(*args, **kwargs):          # the loop looks this name up in its module
    if stats["steps"] >= cfg["max_steps"]:
        raise MaxSteps()
    stats["steps"] += 1
    X, sol = _corrector(*args, **kwargs)
    if not sol.success:
        stats["unconverged"] += 1
    return X, sol


pc.fouriersolve_arclength = counted

U = Fourier(omega=cfg["start"], n=n)
U[1] = 1.0
if cfg["problem"] == "duffing":
    def residual(X):
        return X.dt().dt() + 0.05 * X.dt() + X + 0.1 * X ** 3 - 0.18 * U
    X0 = U.copy()                      # as in the peer's README example
else:
    b = 1.0
    def deadzone(x):
        return np.where(x > b, x - b, np.where(x < -b, x + b, 0.0))
    def residual(X):
        return X.dt().dt() + 0.1 * X.dt() + X.nonlinearity(deadzone) - 0.1 - 0.05 * U
    X0 = Fourier(omega=cfg["start"], n=n)
    X0[0] = b + 0.1                    # the static equilibrium in contact

times, out = [], None
for _ in range(cfg["repeats"]):
    stats.update(steps=0, unconverged=0)
    solver = PredictorCorrectorSolver(residual, X0.copy(), alpha_start=cfg["start"],
                                      alpha_end=cfg["end"], alpha_step=cfg["step"],
                                      use_jac=cfg["use_jac"], method="hybr")
    stop = "left the range"
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        try:
            solver.solve()
        except MaxSteps:
            stop = "max steps"
    times.append(time.perf_counter() - t0)
    sols = solver.solutions
    out = {"omega": [float(s.omega) for s in sols], "coeffs": [s.coeffs().tolist() for s in sols],
           "stop": stop, "steps": stats["steps"], "unconverged": stats["unconverged"]}
out["times"] = times
print(json.dumps(out))
'''


def _inside(path, root):
    path, root = os.path.realpath(path), os.path.realpath(root)
    return os.path.commonpath([path, root]) == root


def install_peer(venv_dir):
    """A virtual environment with harmonicbalance 0.2.0; returns its python."""
    if _inside(venv_dir, REPO):
        raise SystemExit(f"refusing to create the peer's environment inside the repository: {venv_dir}")
    py = os.path.join(venv_dir, "bin", "python")
    if not os.path.exists(py):
        print(f"creating a virtual environment in {venv_dir}", flush=True)
        venv.EnvBuilder(with_pip=True, clear=False).create(venv_dir)
    print(f"pip install {PEER}=={PEER_VERSION}", flush=True)
    subprocess.run([py, "-m", "pip", "install", "-q", "--disable-pip-version-check",
                    f"{PEER}=={PEER_VERSION}"], check=True)
    ver = subprocess.run([py, "-c", "import importlib.metadata as m; print(m.version('harmonicbalance'))"],
                         check=True, capture_output=True, text=True).stdout.strip()
    if ver != PEER_VERSION:
        raise SystemExit(f"installed {PEER} {ver}, expected {PEER_VERSION}")
    return py


def run_peer(py, workdir, problem, N, use_jac, repeats, max_steps, timeout):
    prob = PROBLEMS[problem]
    driver = os.path.join(workdir, "peer_driver.py")
    with open(driver, "w") as fh:
        fh.write(DRIVER)
    cfg = dict(problem=problem, H=prob["H"], N=N, start=prob["start"], end=prob["end"],
               step=prob["peer_step"], use_jac=use_jac, repeats=repeats, max_steps=max_steps)
    try:
        proc = subprocess.run([py, driver, json.dumps(cfg)], capture_output=True, text=True,
                              timeout=timeout, cwd=workdir)
    except subprocess.TimeoutExpired:
        return {"error": f"timed out after {timeout} s"}
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "failed"}
    d = json.loads(proc.stdout.strip().splitlines()[-1])
    H = prob["H"]
    C = np.array(d["coeffs"])                         # [dc, a_1..a_H, b_1..b_H]
    X = np.empty_like(C)                              # -> hbgear's [q0, c1, s1, c2, s2, ...]
    X[:, 0], X[:, 1::2], X[:, 2::2] = C[:, 0], C[:, 1:H + 1], C[:, H + 1:]
    w = np.array(d["omega"])
    lo, hi = sorted((prob["start"], prob["end"]))
    end_side = prob["end"]
    reached = bool(w.size and ((w[-1] - end_side) * np.sign(end_side - prob["start"]) >= 0)
                   and d["stop"] != "max steps")
    note = f"{d['stop']}, last Omega {w[-1]:.4f}" if w.size else d["stop"]
    if d["unconverged"]:
        note += f", {d['unconverged']} of {d['steps']} correctors unconverged (kept)"
    return {"time": min(d["times"]), "times": d["times"], "omega": w, "X": X, "reached": reached,
            "note": note, "range": (lo, hi)}


# ----------------------------------------------------------------------- hbgear
def hb_options(prob, stability, locate_folds=True):
    return FRCOptions(continuation=ContinuationOptions(ds=min(0.02, prob["hb_ds_max"]), ds_min=1e-7,
                                                       ds_max=prob["hb_ds_max"], max_steps=4000, tol=1e-9,
                                                       locate_folds=locate_folds),
                      stability=stability)


def run_hbgear(problem, stability, repeats, locate_folds=True):
    prob = PROBLEMS[problem]
    model = preset(prob["preset"])
    lo, hi = sorted((prob["start"], prob["end"]))
    opts = hb_options(prob, stability, locate_folds)

    def once():
        return frequency_response(model, (lo, hi), method="aft", harmonics=prob["H"],
                                  samples=prob["N"], options=opts, throw=False)

    once()                                            # warm-up (caches, first imports)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = once()
        times.append(time.perf_counter() - t0)
    folds = [round(float(s.p), 4) for s in r.folds]
    note = f"{r.message}; {len(folds)} folds at {folds}" if len(folds) <= 4 else \
        f"{r.message}; {len(folds)} folds in [{min(folds)}, {max(folds)}]"
    if stability:
        note += f"; {int(np.sum(~r.stable))} unstable points"
    return {"time": min(times), "times": times, "omega": r.omega, "X": r.X, "reached": bool(r.success),
            "note": note, "result": r}


def run_hbgear_down(problem, repeats):
    """The bare generic continuation, from ``start`` to ``end`` in the peer's direction."""
    prob = PROBLEMS[problem]
    model = preset(prob["preset"])
    hp = make_problem(model, "aft", prob["H"], 1, prob["N"])
    opts = hb_options(prob, False).continuation

    def once():
        return continuation(hp.residual, hp.linear_solution(prob["start"]), prob["start"], prob["end"],
                            options=opts)

    once()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        br = once()
        times.append(time.perf_counter() - t0)
    X = np.array([hp.expand(x, p) if hasattr(hp, "expand") else x for x, p in zip(br.x, br.p)])
    return {"time": min(times), "times": times, "omega": br.p, "X": X, "reached": bool(br.success),
            "note": f"{br.message}; {len(br.folds)} folds"}


# ----------------------------------------------------------------------- reference and accuracy
def fourier_series(X, H, M):
    """Samples (m, M) of one period of x from rows [q0, c1, s1, ..., cH, sH]."""
    X = np.atleast_2d(X)
    c = np.zeros((X.shape[0], M // 2 + 1), dtype=complex)
    c[:, 0] = X[:, 0]
    c[:, 1:H + 1] = 0.5 * (X[:, 1:2 * H:2] - 1j * X[:, 2:2 * H + 1:2])
    return np.fft.irfft(M * c, n=M, axis=1)


def curve_quantities(X, H):
    """(a1, max x) of every point."""
    a1 = np.hypot(X[:, 1], X[:, 2])
    return np.column_stack([a1, fourier_series(X[:, :2 * H + 1], H, FINE).max(axis=1)])


def _jumps(chain):
    """Jumps of a sweep: a change of a1 over four times the changes of both neighbouring steps."""
    if len(chain) < 3:
        return []
    a = np.array([c[1] for c in chain])
    d = np.abs(np.diff(a))
    out = []
    for i in range(d.size):
        nb = max(d[i - 1] if i > 0 else 0.0, d[i + 1] if i + 1 < d.size else 0.0)
        if d[i] > 4.0 * nb and d[i] > 0.02:
            out.append(("up" if a[i + 1] > a[i] else "down", chain[i][0], chain[i + 1][0]))
    return out


def reference(problem):
    """Period-1 points of time-integration sweeps up and down: (omega, a1, max x, direction)."""
    prob = PROBLEMS[problem]
    model = preset(prob["preset"])
    rows, jumps = [], {}
    for direction in ("up", "down"):
        res = sweep(model, prob["ref_grid"], direction=direction)
        chain = []                                    # consecutive period-1 points of this sweep
        for pt in list(res.points) + [None]:
            if pt is None or pt.period != 1 or not pt.success:
                jumps.setdefault(direction, []).extend(_jumps(chain))
                chain = []
                continue
            flow = Flow(model, pt.omega)
            T = flow.period
            tau = T * np.arange(REF_SAMPLES) / REF_SAMPLES
            _, x = flow.advance(pt.state, 0.0, tau[-1], tau)
            a1 = 2.0 * abs(np.fft.rfft(x[:, 0])[1]) / REF_SAMPLES
            rows.append((pt.omega, a1, pt.lam_max, direction))
            chain.append((pt.omega, a1))
    return rows, jumps


def deviation(omega, Q, ref):
    """Largest distance of the reference points to the curve (omega, Q = (a1, max x)).

    Returns (max |d a1|, max |d max x|, number of reference points not bracketed).
    """
    omega = np.asarray(omega, float)
    keep = np.r_[True, np.hypot(np.diff(omega), np.diff(Q[:, 0])) > 1e-12]
    omega, Q = omega[keep], Q[keep]
    s = np.r_[0.0, np.cumsum(np.hypot(np.diff(omega), np.diff(Q[:, 0])))]
    if s.size < 2:
        return math.inf, math.inf, len(ref)
    kind = "not-a-knot" if s.size > 3 else "natural"
    sw, sq = CubicSpline(s, omega, bc_type=kind), CubicSpline(s, Q, bc_type=kind)
    da, dx, missed = 0.0, 0.0, 0
    for w, a1, xmax, _ in ref:
        cands = []
        g = omega - w
        for i in np.flatnonzero(g[:-1] * g[1:] <= 0):
            if g[i] == 0:
                si = s[i]
            elif g[i + 1] == 0:
                si = s[i + 1]
            else:
                try:
                    si = brentq(lambda t: sw(t) - w, s[i], s[i + 1], xtol=1e-14)
                except ValueError:           # the spline left the bracket: linear fallback
                    si = s[i] + (s[i + 1] - s[i]) * g[i] / (g[i] - g[i + 1])
            cands.append(sq(si))
        if not cands:
            missed += 1
            continue
        err = np.array([[abs(c[0] - a1), abs(c[1] - xmax)] for c in cands])
        j = int(np.argmin(err[:, 0]))
        da, dx = max(da, err[j, 0]), max(dx, err[j, 1])
    return da, dx, missed


# ----------------------------------------------------------------------- main
def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--install-peers", action="store_true",
                    help=f"install {PEER}=={PEER_VERSION} in a throwaway virtual environment and run it")
    ap.add_argument("--venv", help="where to create (or reuse) that environment; default a temp dir, "
                                   "removed afterwards")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per tool (the best is reported)")
    ap.add_argument("--no-peer-n29", action="store_true",
                    help="skip the extra peer run of the gear at its native N = 4H + 1 = 29 samples")
    ap.add_argument("--n29-max-steps", type=int, default=500)
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per peer subprocess")
    ap.add_argument("--json", help="write the table as JSON to this file")
    args = ap.parse_args()

    print("time-integration reference (hbgear.timedomain.sweep up and down, period-1 points) ...", flush=True)
    refs, t_ref = {}, {}
    for name in PROBLEMS:
        t0 = time.perf_counter()
        refs[name] = reference(name)
        t_ref[name] = time.perf_counter() - t0

    rows = {name: [] for name in PROBLEMS}            # (label, run dict, primary?)
    print("hbgear ...", flush=True)
    for name in PROBLEMS:
        rows[name].append(("hbgear, no stability", run_hbgear(name, False, args.repeats), "hb"))
        rows[name].append(("hbgear, Hill stability", run_hbgear(name, True, args.repeats), None))
    rows["gear"].append(("hbgear, no stab., folds not located", run_hbgear("gear", False, args.repeats,
                                                                            locate_folds=False), None))
    rows["gear"].append(("hbgear continuation() 1.5->0.3, bare", run_hbgear_down("gear", args.repeats), None))

    tmp = None
    peer_status = f"{PEER} skipped (run with --install-peers to time it)"
    if args.install_peers:
        venv_dir = args.venv
        if venv_dir is None:
            tmp = tempfile.mkdtemp(prefix="hbgear-peers-")
            venv_dir = os.path.join(tmp, "venv")
        venv_dir = os.path.abspath(venv_dir)
        try:
            py = install_peer(venv_dir)
            workdir = os.path.dirname(venv_dir)
            peer_status = f"{PEER} {PEER_VERSION} in {venv_dir}"
            for name, prob in PROBLEMS.items():
                uj = prob["peer_use_jac"]
                print(f"{PEER} on {name} (use_jac={uj}) ...", flush=True)
                run = run_peer(py, workdir, name, prob["N"], uj, args.repeats, 100000, args.timeout)
                rows[name].insert(0, (f"{PEER}, use_jac={uj}", run, "peer"))
            print(f"{PEER} on duffing (use_jac=True) ...", flush=True)
            rows["duffing"].insert(1, (f"{PEER}, use_jac=True", run_peer(
                py, workdir, "duffing", 29, True, 1, 100000, args.timeout), None))
            if not args.no_peer_n29:
                print(f"{PEER} on gear at N = 29 ...", flush=True)
                rows["gear"].insert(1, (f"{PEER}, use_jac=True, N=29", run_peer(
                    py, workdir, "gear", 29, True, 1, args.n29_max_steps, args.timeout), None))
        finally:
            if tmp is not None:
                shutil.rmtree(tmp, ignore_errors=True)

    # ------------------------------------------------------------------ table
    table = []
    header = ("problem", "tool", "wall (s)", "points", "peer/hbgear", "max |d a1|", "max |d max x|",
              "reached end")
    for name, prob in PROBLEMS.items():
        ref, _ = refs[name]
        peer = next((r for _, r, tag in rows[name] if tag == "peer" and "time" in r), None)
        hb = next(r for _, r, tag in rows[name] if tag == "hb")
        for label, run, tag in rows[name]:
            if "error" in run:
                table.append((prob["title"], label, "-", "-", "-", "-", "-", f"no: {run['error']}"))
                continue
            Q = curve_quantities(run["X"], prob["H"])
            da, dx, missed = deviation(run["omega"], Q, ref)
            if label.startswith(PEER):
                ratio = f"{run['time'] / hb['time']:.2f}"
            else:
                ratio = f"{peer['time'] / run['time']:.2f}" if peer is not None else "-"
            mark = "*" if tag else ""
            dev = (f"{da:.1e}", f"{dx:.1e}") if missed == 0 else \
                (f"{da:.1e} ({missed} ref. pts off the curve)", f"{dx:.1e}")
            table.append((prob["title"], mark + label, f"{run['time']:.3f}", str(len(run["omega"])), ratio,
                          dev[0], dev[1], ("yes" if run["reached"] else "no") + f" ({run['note']})"))
    widths = [max(len(str(r[i])) for r in table + [header]) for i in range(len(header))]
    line = "| " + " | ".join(h.ljust(w) for h, w in zip(header, widths)) + " |"
    print()
    print(line)
    print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    for r in table:
        print("| " + " | ".join(str(v).ljust(w) for v, w in zip(r, widths)) + " |")
    print()
    print("* = the pair the ratio and the targets refer to; peer/hbgear of an hbgear row is the starred")
    print("  peer's time over that row's, of a peer row that row's time over the starred hbgear's.")
    print(f"  Times: best of {args.repeats} (peer extras: 1 run); hbgear warmed up first. {peer_status}.")
    for name, prob in PROBLEMS.items():
        ref, jumps = refs[name]
        js = "; ".join(f"sweep {d}: jump {k} between {a:g} and {b:g}" for d, lst in jumps.items()
                       for k, a, b in lst)
        print(f"reference {prob['title']}: {len(ref)} period-1 points in {t_ref[name]:.1f} s; {js}")
        hb = next(r for _, r, tag in rows[name] if tag == "hb")
        a1 = curve_quantities(hb["X"], prob["H"])[:, 0]
        k = int(np.argmax(a1))
        print(f"  hbgear peak a1 = {a1[k]:.4f} at Omega = {hb['omega'][k]:.4f}")
        peer = next((r for _, r, tag in rows[name] if tag == "peer" and "time" in r), None)
        if peer is not None:
            a1p = curve_quantities(peer["X"], prob["H"])[:, 0]
            k = int(np.argmax(a1p))
            print(f"  {PEER} peak a1 = {a1p[k]:.4f} at Omega = {peer['omega'][k]:.4f}")
            ratio = peer["time"] / hb["time"]
            devs = deviation(hb["omega"], curve_quantities(hb["X"], prob["H"]), ref)
            print(f"  target: hbgear >= {TARGET_RATIO:g}x faster: {'met' if ratio >= TARGET_RATIO else 'MISSED'} "
                  f"({ratio:.2f}x); hbgear within {TARGET_DEVIATION:g} of the reference: "
                  f"{'met' if max(devs[:2]) <= TARGET_DEVIATION and devs[2] == 0 else 'MISSED'}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"header": header, "rows": table, "peer": peer_status}, fh, indent=1)


if __name__ == "__main__":
    main()
