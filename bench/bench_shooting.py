"""Shooting costs on the 7-DOF gear (``miter7`` preset, alpha = 0.2), measured in one run.

1. One converged CPNF continuation step in Omega (Hermite predictor from the
   last three orbits and their tangents, the sensitivity equation's, a
   quasi-Newton corrector on state-only integrations from the extrapolated
   inverse Jacobian, then the monodromy and the sensitivity at the new orbit,
   at ``jacobian_rtol``, for its multipliers, the next predictor and the
   certification of the last correction: :func:`hbgear.shooting.corrector.correct`),
   against reaching the same orbit, to the same accuracy, by transient
   integration from the previous orbit (the fastest path: grid propagators,
   their build at the new frequency included), and by the switching kernel
   alone. Target: >= 20x cheaper.
2. The same for a pseudo-arclength step (bordered Newton with the monodromy
   at every iteration).
3. The monodromy (14 tangent columns) per period against plain integration
   per period (switching kernel, and grid propagators), and the period map's own
   monodromy, which integrates the 4 observed directions only.

    python bench/bench_shooting.py [--start 1.5] [--steps 20] [--dp 0.005] [--tol 1e-8]
"""
import argparse
import time

import numpy as np


from hbgear import continuation as cont  # noqa: E402
from hbgear.model import preset  # noqa: E402
from hbgear.shooting import CPNFOptions, ShootingOptions, periodic_orbit  # noqa: E402
from hbgear.shooting.tracer import Evaluator, _arclength, _natural  # noqa: E402
from hbgear.shooting.periodmap import ParameterFamily, PeriodMap  # noqa: E402
from hbgear.timedomain import Flow, IntegratorOptions  # noqa: E402


def transient_to(system, omega, x_start, target, tol, max_periods=20000, options=None):
    """Periods and seconds for the flow from ``x_start`` to come within ``tol`` of ``target``
    (checked every period, the check costing nothing on the grid path)."""
    t = time.perf_counter()
    flow = Flow(system, omega, options)
    T = flow.period
    x = x_start
    chunk = 25
    k = 0
    while k < max_periods:
        times = T * np.arange(1, chunk + 1)
        x, sec = flow.advance(x, 0.0, chunk * T, times)
        err = np.max(np.abs(sec - target), axis=1)
        hit = np.flatnonzero(err <= tol * (1 + np.max(np.abs(target))))
        if hit.size:
            k += int(hit[0]) + 1
            break
        k += chunk
    return k, time.perf_counter() - t


def per_period(flow, y, periods):
    flow.advance(y, 0.0, flow.period)
    t = time.perf_counter()
    for _ in range(periods):
        flow.reset(y)
        flow.advance(y, 0.0, flow.period)
    return (time.perf_counter() - t) / periods


def per_call(fn, calls):
    fn()
    t = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - t) / calls


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--start", type=float, default=1.5)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--dp", type=float, default=0.005, help="continuation step in Omega")
    ap.add_argument("--tol", type=float, default=1e-8,
                    help="accuracy of both the orbit and the transient (relative)")
    args = ap.parse_args()

    system = preset("miter7", alpha=0.2)
    sh = ShootingOptions(tol=args.tol * 1e-2)
    w0 = args.start
    first = periodic_orbit(system, w0, 1, options=sh)
    jac = sh.jacobian_integrator()     # the tangent runs' tolerance, as continue_orbit has it
    w_end = w0 + args.steps * args.dp

    # 1. natural CPNF steps of exactly dp (the first call compiles nothing new: warm up once)
    opts = CPNFOptions(method="natural", ds=args.dp, ds_min=args.dp, ds_max=args.dp,
                       shooting=sh, detect=())
    fam = ParameterFamily(system, "omega", w0, 1, sh.integrator, jac)
    _natural(Evaluator(fam), first.x0, w0, w0 + 2 * args.dp, opts)
    fam = ParameterFamily(system, "omega", w0, 1, sh.integrator, jac)
    ev = Evaluator(fam)
    t = time.perf_counter()
    xs, ps, nits, reason, msg, values = _natural(ev, first.x0, w0, w_end, opts)
    for k in range(1, len(ps)):     # every point's monodromy (a Newton fallback leaves none)
        if values[k] is None:
            ev.value(xs[k], ps[k], 2, state=False)
    t_step = (time.perf_counter() - t) / (len(ps) - 1)
    assert reason == cont.STOP_END_OF_RANGE, msg

    # the same orbits by transients from the previous orbit
    periods, t_tr = [], []
    for k in range(1, len(ps)):
        n, dt = transient_to(system, ps[k], xs[k - 1], xs[k], args.tol)
        periods.append(n)
        t_tr.append(dt)
    t_transient = float(np.mean(t_tr))
    # ... and on the switching kernel alone: the integrator the CPNF step itself runs on
    kern = IntegratorOptions(rtol=sh.integrator.rtol, atol=sh.integrator.atol, propagator=False)
    t_kern = float(np.mean([transient_to(system, ps[k], xs[k - 1], xs[k], args.tol,
                                         options=kern)[1] for k in range(1, len(ps), 4)]))

    # 2. pseudo-arclength steps over the same range, of the arclength of the natural steps
    X, Pn = np.array(xs), np.array(ps)
    scale = max(1.0, np.max(np.abs(first.x0)))
    ds = float(np.mean(np.hypot(np.linalg.norm(np.diff(X, axis=0) / scale, axis=1), np.diff(Pn))))
    aopts = CPNFOptions(method="arclength", ds=ds, ds_min=1e-6, ds_max=ds, shooting=sh, detect=())
    fam = ParameterFamily(system, "omega", w0, 1, sh.integrator, jac)
    ev = Evaluator(fam)
    t = time.perf_counter()
    br = _arclength(ev, first.x0, w0, w_end, aopts)
    t_arc = (time.perf_counter() - t) / max(len(br.p) - 1, 1)

    # 3. monodromy per period against plain integration per period
    n2 = 2 * system.ndof
    y_mono = np.concatenate([first.x0, np.eye(n2).ravel()])
    y_sens = np.concatenate([y_mono, np.zeros(n2)])
    t_mono = per_period(Flow(system, w0, kern, ncol=n2), y_mono, 50)
    t_sens = per_period(Flow(system, w0, kern, ncol=n2 + 1, sensitivity="omega"), y_sens, 50)
    t_mono_j = per_period(Flow(system, w0, jac, ncol=n2), y_mono, 50)
    t_sens_j = per_period(Flow(system, w0, jac, ncol=n2 + 1, sensitivity="omega"), y_sens, 50)
    # the period map's own monodromy: the observed directions only (4 of 14 columns), the
    # rest from e^{A0 T} (hbgear.hb.reduction.ObservableSplit)
    pm = PeriodMap(system, w0, 1, kern, "omega", jacobian=jac)
    t_map = per_call(lambda: pm(first.x0, 1, state=False), 50)
    t_map_s = per_call(lambda: pm(first.x0, 2, state=False), 50)
    t_plain = per_period(Flow(system, w0, kern), first.x0, 200)
    grid = Flow(system, w0)
    grid.advance(first.x0, 0.0, 2 * grid.period)
    tg = time.perf_counter()
    grid.advance(first.x0, 0.0, 4000 * grid.period)
    t_grid = (time.perf_counter() - tg) / 4000

    dp_arc = abs(br.p[-1] - br.p[0]) / max(len(br.p) - 1, 1)
    print(f"miter7 preset, alpha = 0.2, Omega {w0:g} to {w_end:g}; orbits and transients to "
          f"{args.tol:g} (relative); one core")
    rows = [
        (f"natural CPNF step, dOmega = {args.dp:g} (predictor, quasi-Newton corrector, "
         f"monodromy + sensitivity; {np.mean(nits[1:]):.1f} state runs)", t_step),
        (f"pseudo-arclength step ({len(br.p) - 1} steps, mean dOmega = {dp_arc:.2g})", t_arc),
        (f"transient from the previous orbit, grid propagators ({np.mean(periods):.0f} periods "
         f"on average, {min(periods)} to {max(periods)})", t_transient),
    ]
    for label, t in rows:
        print(f"  {label:<100} {t * 1e3:7.2f} ms")
    print(f"  {'transient on the switching kernel alone (the integrator of the CPNF step)':<100} "
          f"{t_kern * 1e3:7.2f} ms")
    print(f"  ratio transient / natural CPNF step: {t_transient / t_step:5.1f}x  (target >= 20x)")
    print(f"  ratio kernel transient / natural CPNF step: {t_kern / t_step:5.1f}x")
    print(f"  ratio transient / arclength step:    {t_transient / t_arc:5.1f}x")
    print(f"per period of the orbit at Omega = {w0:g}:")
    for label, t in [("plain integration, switching kernel", t_plain),
                     ("plain integration, grid propagators", t_grid),
                     ("monodromy (14 tangent columns), kernel", t_mono),
                     ("monodromy + Omega sensitivity (15 columns), kernel", t_sens),
                     (f"monodromy at jacobian_rtol = {jac.rtol:g}", t_mono_j),
                     (f"monodromy + sensitivity at jacobian_rtol = {jac.rtol:g}", t_sens_j),
                     ("PeriodMap monodromy (4 observed columns), 1e-08", t_map),
                     ("PeriodMap monodromy + sensitivity (5 columns), 1e-08", t_map_s)]:
        print(f"  {label:<52} {t * 1e3:7.3f} ms  = {t / t_plain:4.1f}x kernel, "
              f"{t / t_grid:5.1f}x propagators")

if __name__ == "__main__":
    main()
