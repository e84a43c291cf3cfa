"""The switching DOP853 integrator: order, accuracy against scipy, both paths, variations."""
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hbgear.model import Element, Harmonic, System, preset
from hbgear.timedomain import (Flow, IntegrationError, IntegratorOptions, get_backend,
                               numba_available, simulate, static_state)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BACKENDS = ["numba", "scipy"] if numba_available() else ["scipy"]


def gear_reference(system, omega, x0, t1, rtol=1e-12):
    """An independent solve_ivp of the gear with the dead zone written out (no events)."""
    M, C, K = system.M, system.C, system.K
    Minv = np.linalg.inv(M)
    n = system.ndof

    def f(t, y):
        q, v = y[:n], y[n:]
        F = system.force(t, omega) - C @ v - K @ q - system.nonlinear_force(q, t, omega)
        return np.concatenate([v, Minv @ F])

    sol = solve_ivp(f, (0.0, t1), x0, method="DOP853", rtol=rtol, atol=rtol * 1e-2)
    return sol.y[:, -1]


def fixed_step_error(system, omega, x0, periods, fraction, ref):
    """Error of the integrator forced to take steps of ``fraction * T``."""
    opts = IntegratorOptions(rtol=1.0, atol=1.0, max_step_fraction=fraction, backend=BACKENDS[0],
                             propagator=False)
    flow = Flow(system, omega, opts)
    flow.h = fraction * flow.period
    y, _ = flow.advance(x0, 0.0, periods * flow.period)
    return np.max(np.abs(y - ref))


def test_nominal_order_on_a_smooth_problem():
    # forced linear oscillator: exact steady state q = Re(F e^{i w t} / (1 - w^2 + 2 i z w))
    zeta, F, w = 0.05, 1.0, 1.3
    system = preset("duffing", gamma=0.0, zeta=zeta, F=F)
    amp = F / (1 - w ** 2 + 2j * zeta * w)
    x0 = np.array([amp.real, (1j * w * amp).real])
    T = 2 * math.pi / w
    ref = np.array([(amp * np.exp(1j * w * 2 * T)).real, (1j * w * amp * np.exp(1j * w * 2 * T)).real])
    fractions = np.array([1 / 4, 1 / 6, 1 / 8, 1 / 12])
    errs = [fixed_step_error(system, w, x0, 2, f, ref) for f in fractions]
    slope = np.polyfit(np.log(fractions), np.log(errs), 1)[0]
    assert 7.3 < slope < 8.8, (slope, errs)


def test_order_kept_across_the_kinks():
    # one-DOF spur gear with double-sided impacts: every period crosses +-b several times
    system = preset("spur1dof", F_a=0.6, F_m=0.1)
    w = 0.8
    x0 = np.array([0.5, 0.0])
    T = 2 * math.pi / w
    ref_flow = Flow(system, w, IntegratorOptions(rtol=1e-13, atol=1e-15, backend=BACKENDS[0],
                                                 propagator=False))
    ref, _ = ref_flow.advance(x0, 0.0, 3 * T)
    assert ref_flow.counters[2] >= 6          # the run does cross the boundaries
    fractions = np.array([1 / 8, 1 / 12, 1 / 16, 1 / 24])
    errs = [fixed_step_error(system, w, x0, 3, f, ref) for f in fractions]
    slope = np.polyfit(np.log(fractions), np.log(errs), 1)[0]
    # a step across a kink without switching would drop the order to ~2
    assert slope > 6.5, (slope, errs)


@pytest.mark.parametrize("backend", BACKENDS)
def test_agrees_with_scipy_dop853_on_the_separating_gear(backend):
    system = preset("cpnf", alpha=0.2)
    omega = 1.5
    x0 = static_state(system)
    tr = simulate(system, omega, x0, periods=50, options=IntegratorOptions(backend=backend))
    assert tr.success
    assert tr.nevents > 50                    # the teeth separate every period
    assert tr.lam_min < system.params.b       # separating regime
    ref = gear_reference(system, omega, x0, 50 * 2 * math.pi / omega)
    assert np.max(np.abs(tr.state - ref)) < 1e-8


@pytest.mark.skipif(not numba_available(), reason="the compiled path needs numba (extra 'fast')")
@pytest.mark.parametrize("name,omega,kw", [
    ("cpnf", 1.5, dict(alpha=0.2)),
    ("cpnf", 1.62, dict(alpha=0.4)),
    ("hb", 0.8, dict(alpha=0.3, formulation="consistent")),
    ("spur1dof", 0.7, dict(F_a=0.5)),
    ("duffing", 1.2, {}),
    ("mathieu", 1.0, dict(delta=0.3, eps=0.2, zeta=0.01)),
])
def test_compiled_and_fallback_paths_agree(name, omega, kw):
    system = preset(name, **kw)
    x0 = static_state(system) + 0.1
    a = simulate(system, omega, x0, periods=10, samples_per_period=8,
                 options=IntegratorOptions(backend="numba"))
    b = simulate(system, omega, x0, periods=10, samples_per_period=8,
                 options=IntegratorOptions(backend="scipy"))
    assert np.max(np.abs(a.x - b.x)) < 1e-8
    assert abs(a.lam_min - b.lam_min) < 1e-8 and abs(a.lam_max - b.lam_max) < 1e-8


def test_fallback_is_forced_by_the_environment():
    code = ("import hbgear.timedomain as s, numpy as np; from hbgear.model import preset;"
            "assert s.get_backend() == 'scipy';"
            "t = s.simulate(preset('spur1dof'), 0.9, [1.2, 0.0], periods=5);"
            "print(repr(float(t.state[0])))")
    env = dict(os.environ, HBGEAR_NO_NUMBA="1", PYTHONPATH=ROOT)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)
    here = simulate(preset("spur1dof"), 0.9, [1.2, 0.0], periods=5)
    assert abs(float(out.stdout.strip()) - here.state[0]) < 1e-8


def test_extremes_are_located_between_samples():
    system = preset("cpnf", alpha=0.2)
    tr = simulate(system, 1.5, periods=30, samples_per_period=4)
    fine = simulate(system, 1.5, periods=30, samples_per_period=4096)
    lam = fine.coordinate("lam")
    assert tr.lam_max == pytest.approx(lam.max(), abs=1e-6)
    assert tr.lam_min == pytest.approx(lam.min(), abs=1e-6)
    assert tr.lam_max >= lam.max() - 1e-12


def test_static_equilibrium_is_a_fixed_point():
    system = preset("cpnf", alpha=0.0, f_e=0.0)
    x0 = static_state(system)
    assert x0[6] == pytest.approx(system.params.b + system.params.f_m / system.params.geometry[2])
    tr = simulate(system, 1.0, x0, periods=5)
    assert np.max(np.abs(tr.state - x0)) < 1e-12


def test_variational_columns_equal_finite_differences():
    system = preset("cpnf", alpha=0.2)
    omega = 1.5
    flow0 = Flow(system, omega)
    x0 = static_state(system)
    x0, _ = flow0.advance(x0, 0.0, 20 * flow0.period)
    n2 = 2 * system.ndof
    flow = Flow(system, omega, IntegratorOptions(rtol=1e-12, atol=1e-14), ncol=n2)
    y0 = np.concatenate([x0, np.eye(n2).ravel()])
    y1, _ = flow.advance(y0, 0.0, flow.period)
    assert flow.counters[2] >= 2              # crossings inside the period
    Phi = y1[n2:].reshape(n2, n2).T
    eps = 1e-6
    fd = np.empty((n2, n2))
    for j in range(n2):
        d = np.zeros(n2)
        d[j] = eps
        plus = Flow(system, omega, IntegratorOptions(rtol=1e-13, atol=1e-15)).advance(x0 + d, 0, flow.period)[0]
        minus = Flow(system, omega, IntegratorOptions(rtol=1e-13, atol=1e-15)).advance(x0 - d, 0, flow.period)[0]
        fd[:, j] = (plus - minus) / (2 * eps)
    assert np.max(np.abs(Phi - fd)) < 1e-6 * max(1.0, np.max(np.abs(fd)))


def test_unbounded_solution_is_reported():
    # negative stiffness: the solution grows without bound
    one = np.ones(1)
    system = System(np.eye(1), [[0.0]], [[-4.0]], (Element("cubic", one, -one),), [0.0],
                    (Harmonic(1, [1.0], [0.0]),))
    tr = simulate(system, 1.0, [1.0, 0.0], periods=50)
    assert not tr.success
    assert "non-finite" in tr.message or "steps" in tr.message or "step size" in tr.message
    with pytest.raises(IntegrationError):
        Flow(system, 1.0).advance([1.0, 0.0], 0.0, 100.0)


@pytest.mark.parametrize("kwargs,match", [
    (dict(omega=0.0), "omega"),
    (dict(omega=-1.0), "omega"),
    (dict(omega=float("nan")), "omega"),
    (dict(omega=1.0, periods=0), "periods"),
    (dict(omega=1.0, periods=2.5), "periods"),
    (dict(omega=1.0, x0=[1.0, 2.0]), "x0"),
    (dict(omega=1.0, samples_per_period=0), "samples_per_period"),
])
def test_bad_simulate_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        simulate(preset("cpnf"), **kwargs)


@pytest.mark.parametrize("kwargs,match", [
    (dict(rtol=0.0), "rtol"), (dict(rtol=1e-16), "rtol"), (dict(atol=-1.0), "atol"),
    (dict(max_step_fraction=float("inf")), "max_step_fraction"), (dict(backend="cuda"), "backend"),
])
def test_bad_integrator_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        IntegratorOptions(**kwargs)


@pytest.mark.skipif(get_backend() != "numba", reason="the grid propagators are on the compiled path")
@pytest.mark.parametrize("name,omega,kw", [
    ("cpnf", 1.5, dict(alpha=0.2)),            # single-sided impacts
    ("cpnf", 1.62, dict(alpha=0.4)),           # double-sided impacts
    ("spur1dof", 0.7, dict(F_a=0.5)),
])
def test_grid_propagators_equal_the_switching_kernel(name, omega, kw):
    system = preset(name, **kw)
    x0 = static_state(system)
    fast = Flow(system, omega, IntegratorOptions(propagator=True))
    slow = Flow(system, omega, IntegratorOptions(propagator=False, rtol=1e-12, atol=1e-14))
    T = fast.period
    times = T * np.arange(41)
    ext_f, ext_s = np.array([np.inf, -np.inf]), np.array([np.inf, -np.inf])
    yf, sec_f = fast.advance(x0, 0.0, 40 * T, times, ext_f)
    ys, sec_s = slow.advance(x0, 0.0, 40 * T, times, ext_s)
    assert fast.counters[3] > 100             # the propagators did the work
    assert np.max(np.abs(sec_f - sec_s)) < 1e-8
    assert np.max(np.abs(ext_f - ext_s)) < 1e-8


@pytest.mark.skipif(get_backend() != "numba", reason="the grid propagators are on the compiled path")
@pytest.mark.parametrize("name,omega,kw", [
    ("cpnf", 1.5, dict(alpha=0.2)),            # single-sided impacts
    ("cpnf", 1.62, dict(alpha=0.4)),           # double-sided impacts
])
def test_tangent_columns_on_the_grid_equal_the_switching_kernel(name, omega, kw):
    # the monodromy over 5 periods with the tangents on the propagators (Y <- Phi Y inside a
    # region, the kernel across the switching steps) against the kernel alone at tight tolerance
    system = preset(name, **kw)
    n2 = 2 * system.ndof
    T = 2 * np.pi / omega
    x, _ = Flow(system, omega).advance(static_state(system), 0.0, 200 * T)
    y0 = np.concatenate([x, np.eye(n2).ravel()])
    fast = Flow(system, omega, ncol=n2, grid_tangents=True)
    slow = Flow(system, omega, IntegratorOptions(propagator=False, rtol=1e-12, atol=1e-14),
                ncol=n2)
    yf, _ = fast.advance(y0, 0.0, 5 * T)
    ys, _ = slow.advance(y0, 0.0, 5 * T)
    assert fast.counters[3] > 40 and fast.counters[2] > 0     # propagators and switchings both
    Mf, Ms = yf[n2:].reshape(n2, n2), ys[n2:].reshape(n2, n2)
    assert np.max(np.abs(Mf - Ms)) < 1e-7 * max(1.0, np.max(np.abs(Ms)))
    assert np.max(np.abs(yf[:n2] - ys[:n2])) < 1e-8
    # the state-only sibling keeps the grid; without grid_tangents a tangent flow stays on the kernel
    assert fast.with_columns(0)._grid_ok
    assert not Flow(system, omega, ncol=n2)._grid_ok


@pytest.mark.skipif(get_backend() != "numba", reason="the grid propagators are on the compiled path")
@pytest.mark.parametrize("omega,alpha", [(1.5, 0.2), (1.62, 0.4)])
def test_propagators_from_the_observable_split_equal_the_full_build(omega, alpha):
    # the step propagators built from the 4 observed tangent columns and the exact flow on the
    # unobservable subspace (Flow.use_split) against the build from all 14 columns, and the
    # monodromy over 5 periods on them against the switching kernel alone at tight tolerance
    from hbgear.hb.reduction import observable_split
    system = preset("cpnf", alpha=alpha)
    split = observable_split(system)
    n2 = 2 * system.ndof
    assert split is not None and split.basis.shape == (n2, 4)
    T = 2 * np.pi / omega
    x, _ = Flow(system, omega).advance(static_state(system), 0.0, 200 * T)
    y0 = np.concatenate([x, np.eye(n2).ravel()])
    full = Flow(system, omega, ncol=n2, grid_tangents=True)
    fast = Flow(system, omega, ncol=n2, grid_tangents=True).use_split(split)
    assert fast.with_columns(0).split is split and fast.at_omega(omega + 0.01).split is split
    slow = Flow(system, omega, IntegratorOptions(propagator=False, rtol=1e-12, atol=1e-14),
                ncol=n2)
    full.advance(y0, 0.0, 5 * T)
    yf, _ = fast.advance(y0, 0.0, 5 * T)
    ys, _ = slow.advance(y0, 0.0, 5 * T)
    (Pf, cf, hf), (Pg, cg, hg) = full._gridbox[0][:3], fast._gridbox[0][:3]
    assert hf.tolist() == hg.tolist() == [0, 1, 1]
    assert np.max(np.abs(Pf - Pg)) < 1e-12 and np.max(np.abs(cf - cg)) < 1e-12
    Mf, Ms = yf[n2:].reshape(n2, n2), ys[n2:].reshape(n2, n2)
    assert np.max(np.abs(Mf - Ms)) < 1e-7 * max(1.0, np.max(np.abs(Ms)))
    assert np.max(np.abs(yf[:n2] - ys[:n2])) < 1e-8


@pytest.mark.skipif(get_backend() != "numba", reason="the grid propagators are on the compiled path")
def test_propagators_are_built_only_for_the_regions_visited():
    # in permanent contact (the 0/1 orbit near Omega = 1.3, alpha = 0.1) only region +1 is built;
    # a run that then separates builds region 0 mid-run, with the outputs before and after
    # the build on the kernel's trajectory (its short back-flank contacts fall inside
    # switching steps, which the kernel integrates: region -1 is never needed)
    system = preset("cpnf", alpha=0.1)
    flow = Flow(system, 1.3)
    x, _ = flow.advance(static_state(system), 0.0, 50 * flow.period)
    assert flow._gridbox[0][2].tolist() == [0, 0, 1]
    system = preset("cpnf", alpha=0.4)
    fast = Flow(system, 1.62)
    slow = Flow(system, 1.62, IntegratorOptions(propagator=False, rtol=1e-12, atol=1e-14))
    T = fast.period
    times = T * np.arange(0, 80.5, 0.5)
    x0 = static_state(system)
    _, a = fast.advance(x0, 0.0, 80 * T, times)
    _, b = slow.advance(x0, 0.0, 80 * T, times)
    assert fast._gridbox[0][2].tolist() == [0, 1, 1]
    assert np.max(np.abs(a - b)) < 1e-8


@pytest.mark.parametrize("backend_name", ["numba", "scipy"])
def test_unilateral_contact_integrates_like_its_dead_zone_equivalent(backend_name):
    # NLvib example 03's one-sided spring 100 max(q1 - 1, 0), against the same force written
    # as a dead zone read through an auxiliary coordinate z = 1 (u = q1 + 10 z, gap 11: its
    # lower side at q1 < -21 is never reached), from the same state over 20 periods
    if backend_name == "numba" and not numba_available():
        pytest.skip("numba not installed")
    K = np.array([[1.0, -1.0], [-1.0, 2.0]])
    uni = System(np.eye(2), 0.03 * K, K, (Element("unilateral", [1.0, 0.0], [100.0, 0.0], gap=1.0),),
                 [0.0, 0.0], (Harmonic(1, [0.0, 0.1], [0.0, 0.0]),))
    K3 = np.zeros((3, 3)); K3[:2, :2] = K; K3[2, 2] = 1.0
    C3 = 0.03 * K3; C3[2, 2] = 2.5
    dz = System(np.eye(3), C3, K3, (Element("deadzone", [1.0, 0.0, 10.0], [100.0, 0.0, 0.0],
                                            gap=11.0),), [0.0, 0.0, 1.0],
                (Harmonic(1, [0.0, 0.1, 0.0], [0.0, 0.0, 0.0]),))
    omega = 0.754
    T = 2 * np.pi / omega
    opts = IntegratorOptions(backend=backend_name, rtol=1e-11, atol=1e-13)
    times = T * np.arange(21)
    x0 = np.array([1.2, 0.5, 0.0, 0.0])
    fu = Flow(uni, omega, opts)
    _, a = fu.advance(x0, 0.0, 20 * T, times)
    _, b = Flow(dz, omega, opts).advance(np.array([1.2, 0.5, 1.0, 0.0, 0.0, 0.0]), 0.0, 20 * T,
                                         times)
    assert fu.counters[2] >= 4                          # the contact closed and opened
    assert np.max(np.abs(a[:, [0, 1]] - b[:, [0, 1]])) < 1e-8
    assert np.max(np.abs(a[:, [2, 3]] - b[:, [3, 4]])) < 1e-8
    assert np.min(a[:, 0]) < -0.5     # far below the gap: where the dead zone's second side
                                      # would act on a symmetric (wrong) one-sided model


def test_stale_numba_cache_of_the_kernel_is_dropped(tmp_path):
    # numba keys its cache on a function's own file: the hash of every source the kernel
    # module inlines decides (here the propagator, which calls the integrator's functions)
    import shutil
    from hbgear import _backend
    from hbgear.timedomain import _dop853, _propagator
    for mod in (_dop853, _propagator):
        shutil.copy(mod.__file__, tmp_path / os.path.basename(mod.__file__))
    own, dep = tmp_path / "_propagator.py", tmp_path / "_dop853.py"
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    stale = [cache / "_propagator.propagate-30.py311.nbi", cache / "_propagator.build-75.py311.1.nbc"]
    keep = [cache / "other.f-1.py311.nbi", cache / "_dop853.rhs-75.py311.1.nbc"]
    for f in stale + keep:
        f.write_text("x")
    assert _backend.invalidate_stale_cache(str(own), [str(own), str(dep)])
    assert not any(f.exists() for f in stale) and all(f.exists() for f in keep)
    stamp = (cache / ("_propagator" + _backend.STAMP_SUFFIX)).read_text()
    for f in stale:
        f.write_text("x")
    assert not _backend.invalidate_stale_cache(str(own), [str(own), str(dep)])  # unchanged: kept
    assert all(f.exists() for f in stale)
    with open(dep, "a") as fh:
        fh.write("\n# changed\n")
    assert _backend.invalidate_stale_cache(str(own), [str(own), str(dep)])      # a changed callee
    assert not any(f.exists() for f in stale)
    assert (cache / ("_propagator" + _backend.STAMP_SUFFIX)).read_text() != stamp


@pytest.mark.parametrize("name,kw", [("cpnf", dict(alpha=0.3)), ("bevel_dimensional", {}),
                                     ("spur1dof", dict(F_a=0.5))])
def test_a_model_packed_again_at_another_frequency_equals_its_fresh_packing(name, kw):
    # hbgear.timedomain.integrate.packed patches the system's first packing (forcing
    # amplitudes Omega^k, Omega itself) instead of packing it again
    from hbgear.timedomain import backend
    from hbgear.timedomain.integrate import packed
    system = preset(name, **kw)
    omega0 = 1.3 if name != "bevel_dimensional" else 0.9
    for omega in (omega0, 1.1 * omega0, 0.8 * omega0):
        P, I, w, g = packed(system, omega)
        P2, I2, w2, g2 = backend.pack(system, omega)
        assert np.array_equal(I, I2) and np.array_equal(w, w2) and np.array_equal(g, g2)
        assert np.allclose(P, P2, rtol=1e-14, atol=1e-300)
        P[:] = 0.0                                   # a flow's writes do not reach the next one
    assert np.allclose(packed(system, omega0)[0], backend.pack(system, omega0)[0], rtol=1e-14)


def test_first_exit_bound_agrees_with_the_sampled_cubic():
    """The exit test's shortcut (the Hermite cubic within ``HERMITE_REACH (|d0| + |d1|)``
    of its end values) never hides an exit: wherever it answers "inside", the cubic
    sampled finely stays inside; elsewhere the extrema search answers."""
    from hbgear.timedomain import _kernel_dense as dense
    from hbgear.timedomain import _kernel_events as ev
    rng = np.random.default_rng(7)
    theta = np.linspace(0.0, 1.0, 2001)
    work = np.empty(4)
    shortcut = 0
    for _ in range(4000):
        lo, hi = (-1.0, 1.0) if rng.random() < 0.7 else ((1.0, np.inf) if rng.random() < 0.5
                                                         else (-np.inf, -1.0))
        p0 = rng.uniform(max(lo, -2.0), min(hi, 2.0))      # a step starts in its region
        p1 = p0 + rng.normal(0.0, 0.3)
        d0, d1 = rng.normal(0.0, 10.0 ** rng.uniform(-3, 1), 2)
        tol = 1e-12
        got = ev._first_exit(p0, p1, d0, d1, lo, hi, tol, work)
        v = dense.hermite(theta, p0, p1, d0, d1)
        reach = ev.HERMITE_REACH * (abs(d0) + abs(d1))
        if min(p0, p1) - reach >= lo - tol and max(p0, p1) + reach <= hi + tol:
            shortcut += 1
            assert got == -1.0
            assert np.all((v >= lo - tol) & (v <= hi + tol))
        elif got == -1.0:
            # no exit at the extrema and the end: the sampled cubic stays inside too
            assert np.all((v >= lo - 1e-9) & (v <= hi + 1e-9))
        else:
            # an extremum or the end outside the region
            w = dense.hermite(got, p0, p1, d0, d1)
            assert 0.0 < got <= 1.0 and (w < lo - tol or w > hi + tol)
    assert 1000 < shortcut < 4000          # both branches are exercised
