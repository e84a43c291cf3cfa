"""Brute-force sweeps: period detection, the linear steady state, metrics, errors."""
import math

import numpy as np
import pytest

from hbgear.model import preset
from hbgear.timedomain import (SweepOptions, detect_period, orbit_metrics, phase_portrait, simulate,
                               sweep)

FAST = SweepOptions(transient=400, transient_next=200, pmax=8)


def test_detect_period_on_built_sections():
    rng = np.random.default_rng(0)
    base = rng.normal(size=(3, 4))
    assert detect_period(np.tile(base, (10, 1)), 8) == 3
    assert detect_period(np.ones((20, 2)), 8) == 1
    assert detect_period(rng.normal(size=(40, 2)), 8) == 0
    noisy = np.tile(base, (10, 1)) + 1e-9 * rng.normal(size=(30, 4))
    assert detect_period(noisy, 8, rtol=1e-6) == 3
    assert detect_period(np.tile(base, (10, 1)), 2) == 0       # longer than pmax


def test_detect_period_is_the_smallest_shift_that_repeats_the_whole_section():
    # the definition, shift by shift, against sections of every period with noise from far
    # below to far above the tolerance (the fast path first screens on the first point);
    # including a section that repeats its first point early but not the rest
    rng = np.random.default_rng(3)

    def by_definition(x, pmax, rtol):
        x = np.asarray(x, dtype=float).reshape(len(x), -1)
        scale = rtol * (1.0 + np.max(np.abs(x)))
        return next((p for p in range(1, min(pmax, len(x) - 1) + 1)
                     if np.max(np.abs(x[p:] - x[:-p])) <= scale), 0)
    cases = [rng.normal(size=(64, 4)), np.zeros((64, 4)), np.ones((2, 1)), rng.normal(size=64)]
    for P in range(1, 36):
        base = rng.normal(size=(P, 4))
        for R in (5, 33, 64, 65):
            noise = 10.0 ** float(rng.integers(-12, -1))
            cases.append(base[np.arange(R) % P] + noise * rng.normal(size=(R, 4)))
    six = rng.normal(size=(6, 3))
    six[2] = six[0]                 # a shift of 2 brings the first point back, not the rest
    early = np.tile(six, (8, 1))
    cases.append(early)
    found = set()
    for x in cases:
        for pmax in (1, 8, 32, 100):
            for rtol in (1e-6, 1e-3):
                p = detect_period(x, pmax, rtol)
                assert p == by_definition(x, pmax, rtol)
                found.add(p)
    assert detect_period(early, 32) == 6
    assert {0, 1, 6, 20, 32} <= found


def linear_steady_state(system, omega):
    """lam(t) of the gear in permanent contact, alpha = 0: the exact linear FRF."""
    n = system.ndof
    K = system.K + sum(np.outer(e.vector, e.direction) for e in system.elements)
    F0 = system.mean_force + sum(e.gap * e.vector for e in system.elements)
    q0 = np.linalg.solve(K, F0)
    _, _, fc, _ = system.excitation(omega)
    Q = np.linalg.solve(-omega ** 2 * system.M + 1j * omega * system.C + K, fc[0])
    del n
    return q0[6], abs(Q[6])


def test_sweep_reproduces_the_linear_frf_in_permanent_contact():
    system = preset("cpnf", alpha=0.0, f_e=0.05)
    grid = [1.3, 1.45, 1.6]
    # the bearing modes decay as e^{-0.01 tau}: 2500 periods leave ~1e-24
    res = sweep(system, grid, options=SweepOptions(transient=2500, transient_next=2500, pmax=4))
    for p in res.points:
        mean, amp = linear_steady_state(system, p.omega)
        assert p.period == 1 and p.impact_state == 0 and p.label == "0/1"
        assert p.lam_min == pytest.approx(mean - amp, abs=1e-8)
        assert p.lam_max == pytest.approx(mean + amp, abs=1e-8)
        assert p.metrics.nmdc == 0.0 and p.metrics.bmdc == 0.0


def test_periodic_point_metrics_match_an_independent_simulation():
    system = preset("cpnf", alpha=0.2)
    res = sweep(system, [1.5], options=FAST)
    p = res.points[0]
    assert p.period == 1 and p.impact_state == 1
    tr = simulate(system, 1.5, p.state, periods=1, samples_per_period=2048)
    m = orbit_metrics(system, 1.5, tr.tau, tr.x, 1)
    assert m.label == p.label == "1/1"
    for key in ("nmdc", "bmdc", "dlc", "lam_min", "lam_max"):
        assert getattr(p.metrics, key) == pytest.approx(getattr(m, key), abs=1e-8), key
    # the orbit really is periodic: one more period returns to the same state
    assert np.max(np.abs(tr.state - p.state)) < 1e-6
    assert p.poincare.shape == (1,)
    assert p.poincare[0] == pytest.approx(p.state[6], abs=1e-6)


def test_directions_and_order():
    system = preset("spur1dof", F_a=0.2)
    grid = np.linspace(0.5, 0.9, 5)
    up = sweep(system, grid, direction="up", options=FAST)
    down = sweep(system, grid, direction="down", options=FAST)
    assert np.all(np.diff(up.omega) > 0) and np.all(np.diff(down.omega) < 0)
    assert len(up.to_list()) == 5 and set(up.to_list()[0]) >= {
        "omega", "period", "impact_state", "lam_min", "lam_max", "poincare"}


def test_phase_portrait_data():
    system = preset("cpnf", alpha=0.2)
    pp = phase_portrait(system, 1.5, transient=400, periods=8, samples_per_period=32)
    assert pp.tau.shape == pp.lam.shape == pp.dlam.shape == (8 * 32 + 1,)
    assert pp.poincare_lam.shape == (9,)
    assert pp.period == 1
    assert np.allclose(pp.poincare_lam, pp.lam[::32])
    assert pp.b == 1.0


@pytest.mark.parametrize("kwargs,match", [
    (dict(omega=[1.0], direction="sideways"), "direction"),
    (dict(omega=[]), "omega"),
    (dict(omega=[1.0, -1.0]), "omega"),
    (dict(omega=[1.0], x0=[0.0]), "x0"),
])
def test_bad_sweep_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        sweep(preset("cpnf"), **kwargs)


@pytest.mark.parametrize("kwargs,match", [
    (dict(transient=-1), "transient"), (dict(pmax=0), "pmax"), (dict(record=3, pmax=8), "record"),
    (dict(period_rtol=0.0), "period_rtol"), (dict(samples_per_period=4), "samples_per_period"),
    (dict(transient=2.5), "transient"), (dict(pmax=True), "pmax"),
    (dict(transient_next=float("nan")), "transient_next"), (dict(period_rtol="1e-6"), "period_rtol"),
])
def test_bad_sweep_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SweepOptions(**kwargs)


def test_period_two_is_found_on_a_subharmonic_orbit():
    # the miter gear at alpha = 0.4, Omega = 1.2 settles on its 1/2 attractor (a stable
    # period-2 orbit beside the unstable period-1 one); the sweep's period is checked against
    # the Poincare section of an independent run, by hand: the section repeats after two
    # periods and not after one
    system = preset("miter7", alpha=0.4)
    omega = 1.2
    res = sweep(system, [omega], options=SweepOptions(transient=600, pmax=8))
    p = res.points[0]
    assert p.period == 2
    tr = simulate(system, omega, p.state, periods=16, samples_per_period=1)
    sec = tr.x[1:]                                   # X(k T), k = 1..16
    scale = 1.0 + np.max(np.abs(sec))
    assert np.max(np.abs(sec[2:] - sec[:-2])) < 1e-6 * scale      # repeats after 2 periods
    assert np.min(np.max(np.abs(sec[1:] - sec[:-1]), axis=1)) > 1e-2 * scale   # never after 1
    lam = sec[:, 6]
    assert np.allclose(sorted(p.poincare), sorted(lam[:2]), atol=1e-6)
    assert abs(lam[0] - lam[1]) > 0.1                 # two distinct section points
    assert math.isfinite(p.lam_min)
    assert p.lam_min == pytest.approx(0.0621, abs=2e-3) and p.impact_state == 1


@pytest.mark.parametrize("alpha,omega,period", [(0.2, 1.5, 1), (0.4, 1.62, 1), (0.2, 1.26, 2)])
def test_one_pass_metrics_equal_the_interpolated_ones(alpha, omega, period):
    # the duty coefficients from the integrator's region times and the located extremes
    # against the Hermite-interpolated crossings of the refined samples (two passes)
    from hbgear.shooting import periodic_orbit
    from hbgear.timedomain import Flow, orbit_metrics, orbit_samples_and_metrics, periodic_samples
    system = preset("cpnf", alpha=alpha)
    orb = periodic_orbit(system, omega, period)
    assert orb.period == period
    flow = Flow(system, omega)
    _, _, fast = orbit_samples_and_metrics(flow, orb.x0, period, 256)
    tau, x = periodic_samples(Flow(system, omega), orb.x0, period, 256)
    ref = orbit_metrics(system, omega, tau, x, period)
    assert fast.label == ref.label
    for key in ("nmdc", "bmdc", "lam_min", "lam_max"):
        assert getattr(fast, key) == pytest.approx(getattr(ref, key), abs=1e-8), key
    assert fast.dlc == pytest.approx(ref.dlc, rel=1e-6)
    rt = flow.region_times()[0]
    assert rt.sum() == pytest.approx(period * flow.period, rel=1e-13)   # the whole span
