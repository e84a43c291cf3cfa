"""Shooting: periodic orbits, monodromy, sensitivities, CPNF continuation, Lyapunov, CLI."""
import argparse
import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hbgear.model import Element, Harmonic, System, preset
from hbgear.shooting import (CPNFOptions, ShootingError, ShootingOptions, continue_orbit,
                             lyapunov_exponent, periodic_orbit)
from hbgear.cli.shooting import add_continue_parser, add_orbit_parser
from hbgear.shooting.periodmap import ParameterFamily, PeriodMap
from hbgear.timedomain import _dop853
from hbgear.timedomain import Flow, IntegratorOptions, numba_available, static_state, sweep

BACKENDS = ["numba", "scipy"] if numba_available() else ["scipy"]
TIGHT = IntegratorOptions(rtol=1e-13, atol=1e-15, propagator=False)


def linear_two_dof():
    """``M q'' + C q' + K q = F0 + Omega^2 (c cos + s sin)(Omega t) + f1 cos(2 Omega t)``."""
    M = np.array([[1.0, 0.0], [0.3, 1.0]])          # not symmetric, like the gear's
    K = np.array([[2.0, -1.0], [-1.0, 1.5]])
    C = 0.04 * K + 0.01 * np.eye(2)
    harmonics = (Harmonic(1, [0.0, 0.2], [0.1, 0.0], omega_power=2), Harmonic(2, [0.3, 0.0], [0.0, 0.0]))
    return System(M, C, K, (), [0.5, 0.0], harmonics, name="linear2")


def state_map(system, omega, x, periods=1, options=TIGHT):
    flow = Flow(system, omega, options)
    return flow.advance(x, 0.0, periods * flow.period)[0]


def test_forced_linear_oscillator_orbit_and_multipliers():
    system = linear_two_dof()
    w = 1.3
    res = periodic_orbit(system, w, period=1)
    assert res.success and res.period == 1
    # analytic steady state: the mean, then each harmonic from the complex FRF
    M, C, K = system.M, system.C, system.K
    q = np.linalg.solve(K, system.mean_force)
    v = np.zeros(2)
    for h in system.harmonics:
        lw = h.order * w
        Q = np.linalg.solve(K - lw ** 2 * M + 1j * lw * C, w ** h.omega_power * (h.cos - 1j * h.sin))
        q, v = q + Q.real, v + (1j * lw * Q).real
    assert np.max(np.abs(res.x0 - np.concatenate([q, v]))) < 1e-9
    # multipliers = exp(lambda_i T) of the state matrix
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    expected = np.exp(np.linalg.eigvals(A) * 2 * math.pi / w)
    got = res.multipliers
    for mu in expected:
        assert np.min(np.abs(got - mu)) < 1e-9
    assert res.stable and res.max_multiplier == pytest.approx(np.max(np.abs(expected)), abs=1e-9)
    assert res.metrics is None and res.label is None and res.impact_state == -1


@pytest.mark.parametrize("name,kw,omega,label", [
    ("cpnf", dict(alpha=0.2), 1.5, "1/1"),                       # single-sided impacts
    ("cpnf", dict(alpha=0.2, f_e=0.8, f_m=0.3), 1.3, "2/1"),     # double-sided impacts
    ("spur1dof", dict(F_a=0.5), 0.7, None),
    ("duffing", {}, 1.2, None),
])
def test_monodromy_equals_finite_differences_of_the_flow(name, kw, omega, label):
    system = preset(name, **kw)
    if name == "duffing":
        res = periodic_orbit(system, omega, period=1, guess=[1.0, 0.0])
    else:
        res = periodic_orbit(system, omega)       # transient, period detection, Newton
    assert res.success and res.period == 1
    if label is not None:
        assert res.label == label
    n2 = 2 * system.ndof
    eps = 1e-6
    fd = np.empty((n2, n2))
    for j in range(n2):
        d = np.zeros(n2)
        d[j] = eps
        fd[:, j] = (state_map(system, omega, res.x0 + d) - state_map(system, omega, res.x0 - d)) / (2 * eps)
    # measured 1e-9 .. 1.8e-8 (the central differences' own O(eps^2) and noise)
    assert np.max(np.abs(res.monodromy - fd)) < 1e-7 * max(1.0, np.max(np.abs(fd)))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("param,h", [("omega", 1e-6), ("alpha", 1e-6), ("b", 1e-6), ("f_e", 1e-6),
                                     ("xi_h", 1e-6), ("pressure_angle", 1e-4)])
def test_sensitivity_equals_finite_differences_of_the_period_map(backend, param, h):
    system = preset("cpnf", alpha=0.2)
    w = 1.5
    x0 = periodic_orbit(system, w, 1).x0 + 0.01
    opts = IntegratorOptions(rtol=1e-12, atol=1e-14, propagator=False, backend=backend)
    dphi = PeriodMap(system, w, 1, opts, param=param)(x0, 2).dphi_dp

    def end(p):
        if param == "omega":
            return state_map(system, p, x0, options=opts)
        return state_map(system.replace(**{param: p}), w, x0, options=opts)

    p0 = w if param == "omega" else getattr(system.params, param)
    fd = (end(p0 + h) - end(p0 - h)) / (2 * h)
    assert np.max(np.abs(fd)) > 1e-3                  # the map does depend on it
    # measured 1e-11 .. 2.6e-9 on both backends
    assert np.max(np.abs(dphi - fd)) < 2e-8 * max(1.0, np.max(np.abs(fd)))


def test_sensitivity_of_a_smooth_model_to_omega_and_to_a_parameter():
    system = preset("mathieu", delta=0.3, eps=0.2, zeta=0.02)
    x0 = np.array([1.0, -0.3])
    for param, p0 in (("omega", 1.1), ("eps", 0.2)):
        dphi = PeriodMap(system, 1.1, 2, TIGHT, param=param)(x0, 2).dphi_dp
        if param == "omega":
            fd = (state_map(system, p0 + 1e-6, x0, 2) - state_map(system, p0 - 1e-6, x0, 2)) / 2e-6
        else:
            fd = (state_map(system.replace(eps=p0 + 1e-6), 1.1, x0, 2)
                  - state_map(system.replace(eps=p0 - 1e-6), 1.1, x0, 2)) / 2e-6
        assert np.max(np.abs(dphi - fd)) < 2e-8 * max(1.0, np.max(np.abs(fd)))   # measured 2e-10


def test_sensitivity_needs_a_column_and_a_valid_parameter():
    system = preset("cpnf", alpha=0.2)
    with pytest.raises(ValueError, match="ncol"):
        Flow(system, 1.5, ncol=0, sensitivity="omega")
    with pytest.raises(ValueError, match="parameter"):
        Flow(system, 1.5, ncol=1, sensitivity="no_such_parameter")
    with pytest.raises(ValueError, match="structure"):       # alpha = 0 drops the modulated element
        Flow(preset("cpnf", alpha=0.0), 1.5, ncol=1, sensitivity="alpha")


def test_flow_retargeted_in_omega_equals_a_fresh_flow():
    system = preset("cpnf", alpha=0.2)
    x = static_state(system) + 0.1
    for ncol, sens in ((0, None), (15, "omega")):
        a = Flow(system, 1.5, TIGHT, ncol=ncol, sensitivity=sens).at_omega(1.37)
        b = Flow(system, 1.37, TIGHT, ncol=ncol, sensitivity=sens)
        assert np.array_equal(a.P, b.P) and np.array_equal(a.I, b.I)
        y = np.zeros(a.size)
        y[:14] = x
        assert np.array_equal(a.advance(y, 0, a.period)[0], b.advance(y, 0, b.period)[0])
        # in place: the same arrays and the same integration, after the flow was used elsewhere
        c = Flow(system, 1.5, TIGHT, ncol=ncol, sensitivity=sens)
        c.advance(y, 0, c.period)
        assert c.retarget(1.37) is c
        fresh = Flow(system, 1.37, TIGHT, ncol=ncol, sensitivity=sens)
        assert np.array_equal(c.P[:c.I[_dop853.I_OWORK]], fresh.P[:fresh.I[_dop853.I_OWORK]])
        assert np.array_equal(c.advance(y, 0, c.period)[0], fresh.advance(y, 0, fresh.period)[0])


# A state next to grazing (lam dips 1.5e-5 below b right after a switch) found by a Newton
# iterate of the grazing location: the old boundary-start search in the kernel, with the step
# size that the sensitivity column leads to, missed the dip and chattered.
NEAR_GRAZING = [-0.01577039737009748, -0.0073538570658238395, 0.016351317121522622,
                0.015770397370097344, 0.007353857065823814, -0.01635131712152261, 1.93220110999391,
                0.1197880301823805, 0.0558580758293463, -0.12420055264990304, -0.1197880301823807,
                -0.05585807582934628, 0.12420055264990304, 0.3380785505784607]
NEAR_GRAZING_OMEGA = 1.4189628006369512


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("ncol,sens", [(0, None), (14, None), (15, "omega")])
def test_a_brief_dip_past_a_boundary_is_integrated(backend, ncol, sens):
    system = preset("cpnf", alpha=0.2)
    opts = IntegratorOptions(rtol=1e-10, atol=1e-12, propagator=False, backend=backend)
    flow = Flow(system, NEAR_GRAZING_OMEGA, opts, ncol=ncol, sensitivity=sens)
    y = np.zeros(flow.size)
    y[:14] = NEAR_GRAZING
    y[14:14 * min(ncol + 1, 15)] = np.eye(14).ravel()[:14 * min(ncol, 14)]
    ext = np.array([np.inf, -np.inf])
    y1, _ = flow.advance(y, 0.0, flow.period, extremes=ext)
    assert 0 < system.params.b - ext[0] < 2e-5                  # it does dip past b
    # against solve_ivp on the dead zone written out (no events), an independent reference
    Minv = np.linalg.inv(system.M)

    def f(t, z):
        q, v = z[:7], z[7:]
        F = system.force(t, NEAR_GRAZING_OMEGA) - system.C @ v - system.K @ q \
            - system.nonlinear_force(q, t, NEAR_GRAZING_OMEGA)
        return np.concatenate([v, Minv @ F])

    ref = solve_ivp(f, (0.0, flow.period), NEAR_GRAZING, method="DOP853", rtol=1e-12, atol=1e-14)
    # at rtol 1e-10 the dip is too short for the cubic Hermite crossing test of a whole step:
    # integrating through it unswitched costs ~1.5e-7 here (rtol 1e-11 resolves it, to 4e-12)
    assert np.max(np.abs(y1[:14] - ref.y[:, -1])) < 3e-7


def test_gear_orbit_equals_the_end_of_a_long_transient():
    system = preset("cpnf", alpha=0.2)
    w = 1.5
    res = periodic_orbit(system, w, period=1)
    flow = Flow(system, w)                       # the fast default path
    x, _ = flow.advance(static_state(system), 0.0, 1000 * flow.period)
    assert res.success and res.stable and res.label == "1/1"
    assert np.max(np.abs(res.x0 - x)) < 1e-8
    assert res.max_multiplier < 0.97               # the transient has converged


def test_period_is_detected_after_a_transient():
    system = preset("cpnf", alpha=0.2, f_e=0.8, f_m=0.3)
    w = 1.2
    res = periodic_orbit(system, w)
    assert res.success and res.period == 4 and res.label == "2/4" and res.stable
    x4 = state_map(system, w, res.x0, 4)
    x2 = state_map(system, w, res.x0, 2)
    assert np.max(np.abs(x4 - res.x0)) < 1e-8
    assert np.max(np.abs(x2 - res.x0)) > 1e-2         # not of period 2
    assert res.bmdc > 0 and res.nmdc > 0 and res.lam_min < -system.params.b


def test_samples_and_json_of_an_orbit():
    system = preset("cpnf", alpha=0.2)
    res = periodic_orbit(system, 1.5, 1, samples=True)
    T = 2 * math.pi / 1.5
    assert res.tau[0] == 0.0 and res.tau[-1] == pytest.approx(T)
    assert np.max(np.abs(res.x[0] - res.x0)) == 0.0
    assert np.max(np.abs(res.x[-1] - res.x0)) < 1e-9
    assert res.x[:, 6].min() - 1e-4 < res.lam_min <= res.x[:, 6].min()   # refined between samples
    d = json.loads(json.dumps(res.to_dict()))
    for key in ("success", "omega", "period", "impact_state", "label", "lam_min", "lam_max",
                "nmdc", "bmdc", "dlc", "stable", "multipliers"):
        assert key in d
    assert d["impact_state"] == 1 and d["label"] == "1/1" and len(d["multipliers"]) == 14
    assert all(len(m) == 2 for m in d["multipliers"])
    mu = np.array([complex(*m) for m in d["multipliers"]])
    assert np.allclose(mu, res.multipliers)


def test_failed_newton_raises_unless_asked_for_the_result():
    system = preset("cpnf", alpha=0.2)
    bad = static_state(system) + 3.0
    opts = ShootingOptions(max_iter=1)
    with pytest.raises(ShootingError, match="shooting failed") as info:
        periodic_orbit(system, 1.5, 1, bad, options=opts)
    assert isinstance(info.value, RuntimeError)
    assert info.value.result is not None and not info.value.result.success
    res = periodic_orbit(system, 1.5, 1, bad, options=opts, throw=False)
    assert not res.success and not res.stable and res.status < 0 and "max_iter" in res.message


@pytest.mark.parametrize("kwargs,match", [
    (dict(omega=0.0), "omega"),
    (dict(omega=1.5, period=0), "period"),
    (dict(omega=1.5, period=1.5), "period"),
    (dict(omega=1.5, period=True), "period"),
    (dict(omega=1.5, period=1, guess=[1.0, 2.0]), "guess"),
    (dict(omega=1.5, period=1, options="fast"), "options"),
])
def test_bad_orbit_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        periodic_orbit(preset("cpnf"), **kwargs)


@pytest.mark.parametrize("kwargs,match", [
    (dict(tol=0.0), "tol"), (dict(max_iter=0), "max_iter"), (dict(pmax=0), "pmax"),
    (dict(stability_tol=-1.0), "stability_tol"), (dict(samples_per_period=4), "samples_per_period"),
])
def test_bad_shooting_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ShootingOptions(**kwargs)


@pytest.mark.parametrize("kwargs,match", [
    (dict(method="newton"), "method"), (dict(ds=1.0, ds_max=0.1), "ds"),
    (dict(detect=("hopf",)), "detect"), (dict(locate_tol=0.0), "locate_tol"),
])
def test_bad_continuation_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CPNFOptions(**kwargs)


def test_bad_continuation_arguments():
    system = preset("cpnf", alpha=0.2)
    with pytest.raises(ValueError, match="end must differ"):
        continue_orbit(system, 1.3, 1.3)
    with pytest.raises(ValueError, match="omega range"):
        continue_orbit(system, -1.0, 1.3)
    with pytest.raises(ValueError, match="fixed omega"):
        continue_orbit(system, 0.1, 0.3, param="alpha")
    with pytest.raises(ValueError, match="param"):
        continue_orbit(system, 0.1, 0.3, param="colour", omega=1.5)


def test_tangent_predictor_is_the_derivative_along_the_branch():
    # -G_X^{-1} G_p from the variational and sensitivity equations equals dX0/dp
    system = preset("cpnf", alpha=0.2)
    for param, p0, w in (("omega", 1.5, None), ("alpha", 0.2, 1.5)):
        fam = ParameterFamily(system, param, w if w else p0, 1, ShootingOptions().integrator)
        x = periodic_orbit(fam.system_at(p0), fam.omega_at(p0), 1).x0
        v = fam.at(p0)(x, 2)
        tangent = np.linalg.solve(np.eye(14) - v.monodromy, v.dphi_dp)
        h = 1e-5
        xp = periodic_orbit(fam.system_at(p0 + h), fam.omega_at(p0 + h), 1, x).x0
        xm = periodic_orbit(fam.system_at(p0 - h), fam.omega_at(p0 - h), 1, x).x0
        fd = (xp - xm) / (2 * h)
        assert np.max(np.abs(tangent - fd)) < 1e-5 * max(1.0, np.max(np.abs(fd)))


def test_continuation_in_a_model_parameter_matches_direct_solves():
    """Points of a continuation in alpha against direct solves that never see the branch:
    ``periodic_orbit`` without a guess (a 600-period transient from the static state, period
    detection, Newton from the transient's end).  At Omega = 1.5 the only attractor for
    alpha 0.1-0.3 is the impacting period-1 orbit, so both must reach it; a continuation that
    drifted off the orbit would not be found again."""
    system = preset("cpnf", alpha=0.2)
    for method in ("natural", "arclength"):
        br = continue_orbit(system, 0.1, 0.3, param="alpha", omega=1.5, period=1,
                            options=CPNFOptions(method=method, ds=0.01, ds_max=0.02))
        assert br.success and br.p[0] == 0.1 and br.p[-1] == pytest.approx(0.3, abs=1e-12)
        assert np.all(br.omega == 1.5) and br.param == "alpha"
        for i in (0, len(br.p) // 2, len(br.p) - 1):
            direct = periodic_orbit(system.replace(alpha=float(br.p[i])), 1.5, 1)
            assert direct.success and not direct.period_mismatch, direct.message
            assert np.max(np.abs(direct.x0 - br.x[i])) < 1e-8
            # both integrate the monodromy at JACOBIAN_RTOL = 1e-8: multipliers to ~1e-8
            # (compared as sets: five pairs share one modulus, so their order is arbitrary)
            gap = np.abs(direct.multipliers[:, None] - br.multipliers[i][None, :])
            assert np.max(gap.min(axis=1)) < 5e-8 and np.max(gap.min(axis=0)) < 5e-8
            assert direct.label == br.label[i]


def test_natural_and_arclength_continuation_agree_and_natural_stops_at_the_fold():
    system = preset("cpnf", alpha=0.2)
    nat = continue_orbit(system, 1.35, 1.45, period=1,
                         options=CPNFOptions(method="natural", ds=0.005, ds_max=0.01),
                         throw=False)     # stops at the fold: a failed branch, returned
    arc = continue_orbit(system, 1.35, 1.45, period=1, options=CPNFOptions(ds_max=0.01))
    assert not nat.success and "fold" in nat.message and nat.p[-1] < 1.4219
    assert arc.success
    kinds_nat = [(sp.kind, sp.data.get("extreme")) for sp in nat.special_points]
    assert kinds_nat == [("grazing", "lam_min")]
    g_nat = nat.special_points[0].p
    g_arc = [sp.p for sp in arc.special_points if sp.kind == "grazing"]
    assert len(g_arc) == 1 and abs(g_arc[0] - g_nat) < 1e-6
    folds = [sp.p for sp in arc.special_points if sp.kind == "sn"]
    assert len(folds) == 2 and nat.p[-1] < max(folds) and abs(nat.p[-1] - max(folds)) < 1e-3


def _phases(system, w, x0, period):
    """The ``period`` Poincaré points of the orbit from ``x0``."""
    flow = Flow(system, w, TIGHT)
    pts = [x0]
    for _ in range(period - 1):
        pts.append(flow.advance(pts[-1], 0.0, flow.period)[0])
    return pts


def test_continuation_periods_agree_with_the_brute_force_sweep():
    system = preset("cpnf", alpha=0.2)
    grid = 1.2 + 0.01 * np.arange(26)
    br = continue_orbit(system, 1.2, 1.45, period=1, options=CPNFOptions(ds_max=0.02, switch=True,
                                                                           pmax=2))
    branches = br.all_branches()
    assert {b.period for b in branches} == {1, 2}
    matched, period1 = [], 0
    for res in (sweep(system, grid, direction="up"), sweep(system, grid, direction="down")):
        for pt in res.points:
            if pt.period == 0:
                continue
            period1 += pt.period == 1
            for b in branches:
                for i in range(len(b.p) - 1):
                    if (b.p[i] - pt.omega) * (b.p[i + 1] - pt.omega) > 0 or not (b.stable[i] or b.stable[i + 1]):
                        continue
                    s = (pt.omega - b.p[i]) / (b.p[i + 1] - b.p[i])
                    orb = periodic_orbit(system, pt.omega, b.period, (1 - s) * b.x[i] + s * b.x[i + 1],
                                         throw=False)
                    if not (orb.success and orb.stable):
                        continue
                    # the sweep has settled on this orbit (its transients leave ~1e-8; a slowly
                    # converging focus at 1.22, |mu| = 0.94, is still 3e-7 away and is labelled
                    # 1/18 by the sweep's repetition test)
                    d = min(np.max(np.abs(x - pt.state)) for x in _phases(system, pt.omega, orb.x0, b.period))
                    if d < 1e-7:
                        assert pt.period == b.period, (pt.omega, pt.period, b.period)
                        assert pt.label == orb.label
                        matched.append((res.direction, round(pt.omega, 9), pt.period))
    ones = {m for m in matched if m[2] == 1}
    assert period1 >= 30 and len(ones) == period1                # every period-1 cell
    assert {m for m in matched if m[2] == 2} == {("down", 1.2, 2), ("down", 1.21, 2)}


def test_lyapunov_exponent_of_a_linear_oscillator_is_minus_the_damping():
    res = lyapunov_exponent(preset("duffing", gamma=0.0), 1.3, transient=10, periods=400, blocks=10)
    assert res.exponent == pytest.approx(-0.025, abs=2e-4)
    assert res.label == "P" and res.stderr < 1e-3


def test_lyapunov_exponent_labels_quasi_periodic_and_chaotic_motion():
    # Ueda's oscillator x'' + 0.05 x' + x^3 = 7.5 cos t: a classical strange attractor
    one = np.ones(1)
    ueda = System(np.eye(1), [[0.05]], [[0.0]], (Element("cubic", one, one),), [0.0],
                  (Harmonic(1, [7.5], [0.0]),))
    chaos = lyapunov_exponent(ueda, 1.0, x0=[2.5, 0.0], transient=200, periods=1000, blocks=10)
    assert chaos.label == "C" and 0.05 < chaos.exponent < 0.2 and chaos.stderr < 0.02
    # undamped Mathieu inside a stable region: bounded and not periodic
    qp = lyapunov_exponent(preset("mathieu", delta=0.5, eps=0.1), 1.0, x0=[1.0, 0.0], transient=0,
                           periods=1000, blocks=10)
    assert qp.label == "QP" and abs(qp.exponent) < 1e-3
    # the gear after the Neimark-Sacker point of its period-2 branch (the sweep finds no period)
    gear = lyapunov_exponent(preset("cpnf", alpha=0.2), 1.26, periods=1000, blocks=10)
    assert gear.label == "QP"


@pytest.mark.parametrize("case", ["gear", "ueda"])
def test_lyapunov_exponent_does_not_depend_on_the_renormalisation_interval(case, monkeypatch):
    # the tangent is rescaled after stretches as long as its growth allows (a first one of
    # RENORM_TIME, about 28 periods at Omega = 1.5, then up to RENORM_LONG periods) or every
    # RENORM = 10 periods. On the gear's grid propagators the state's arithmetic does not see
    # the stretches: the logarithms of the growth, and so the exponent, are the same. Ueda's
    # chaotic oscillator runs on the kernel, whose steps end where the stretches do, so its
    # chaotic trajectories part: the two estimates agree within their uncertainty
    from hbgear.shooting import lyapunov as _ly
    if case == "gear":
        system, omega, kw = preset("cpnf", alpha=0.45), 1.45, {}
    else:
        one = np.ones(1)
        system = System(np.eye(1), [[0.05]], [[0.0]], (Element("cubic", one, one),), [0.0],
                        (Harmonic(1, [7.5], [0.0]),))
        omega, kw = 1.0, dict(x0=[2.5, 0.0], transient=200)
    long = lyapunov_exponent(system, omega, periods=400, blocks=20, **kw)
    monkeypatch.setattr(_ly, "RENORM_TIME", 0.0)
    monkeypatch.setattr(_ly, "RENORM_LONG", _ly.RENORM)
    short = lyapunov_exponent(system, omega, periods=400, blocks=20, **kw)
    if case == "ueda":
        assert long.label == short.label == "C" and long.exponent > 0.05
        assert abs(long.exponent - short.exponent) <= 2 * (long.stderr + short.stderr)
        return
    assert long.label == short.label
    assert abs(long.exponent - short.exponent) <= 1e-9 * max(1.0, abs(short.exponent))
    assert np.allclose(long.blocks_exponent, short.blocks_exponent, rtol=1e-8, atol=1e-10)


def test_adaptive_lyapunov_run_stops_early_only_when_the_label_is_clear():
    one = np.ones(1)
    ueda = System(np.eye(1), [[0.05]], [[0.0]], (Element("cubic", one, one),), [0.0],
                  (Harmonic(1, [7.5], [0.0]),))
    full = lyapunov_exponent(ueda, 1.0, x0=[2.5, 0.0], transient=200, periods=1600, blocks=10)
    quick = lyapunov_exponent(ueda, 1.0, x0=[2.5, 0.0], transient=200, periods=1600, blocks=10,
                              min_periods=200)
    assert quick.label == full.label == "C" and quick.periods == 200
    assert quick.exponent == pytest.approx(full.exponent, abs=5 * quick.stderr + 0.01)
    # bounded motion: the estimate decays like 1/(K T), 1.2e-4 after 100 periods, far inside
    # the zero band (2e-3): clear at once; with a band of 3e-4 it is not, and the run doubles
    mathieu = preset("mathieu", delta=0.5, eps=0.1)
    qp = lyapunov_exponent(mathieu, 1.0, x0=[1.0, 0.0], transient=0, periods=800, blocks=10,
                           min_periods=100)
    assert qp.label == "QP" and qp.periods == 100
    tight = lyapunov_exponent(mathieu, 1.0, x0=[1.0, 0.0], transient=0, periods=800, blocks=10,
                              min_periods=100, zero_tol=3e-4)
    assert tight.label == "QP" and tight.periods >= 200
    damped = lyapunov_exponent(preset("duffing", gamma=0.0), 1.3, transient=10, periods=400,
                               blocks=10, min_periods=40)
    assert damped.label == "P" and damped.periods == 40


@pytest.mark.parametrize("kwargs,match", [
    (dict(min_periods=30, periods=400, blocks=20), "min_periods"),
    (dict(min_periods=800, periods=400, blocks=20), "min_periods"),
    (dict(blocks=1), "blocks"), (dict(periods=25, blocks=10), "multiple"),
    (dict(transient=-1), "transient"), (dict(x0=[0.0]), "x0"),
])
def test_bad_lyapunov_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        lyapunov_exponent(preset("duffing"), 1.0, **kwargs)


def _cli(argv):
    parser = argparse.ArgumentParser(prog="hbgear")
    sub = parser.add_subparsers(dest="command", required=True)
    add_orbit_parser(sub)
    add_continue_parser(sub)
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_orbit_json(capsys):
    code = _cli(["orbit", "--preset", "cpnf", "--set", "omega=1.5", "--set", "alpha=0.2",
                 "--period", "1", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["success"] and out["period"] == 1 and out["omega"] == 1.5
    assert out["impact_state"] == 1 and out["label"] == "1/1" and out["stable"] is True
    assert 0 < out["nmdc"] < 1 and out["bmdc"] == 0.0 and out["dlc"] > 1
    assert out["lam_min"] < 1.0 < out["lam_max"]
    assert len(out["multipliers"]) == 14 and max(math.hypot(*m) for m in out["multipliers"]) < 1


def test_cli_continue_json(capsys, tmp_path):
    path = tmp_path / "branch.json"
    code = _cli(["continue", "--preset", "cpnf", "--set", "alpha=0.2", "--omega", "1.38:1.45",
                 "--period", "1", "--ds-max", "0.01", "--json", "--out", str(path)])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["success"] and out["param"] == "omega" and out["period"] == 1
    n = len(out["omega"])
    for key in ("stable", "label", "lam_min", "lam_max", "impact_state", "nmdc", "bmdc", "dlc",
                "multipliers"):
        assert len(out[key]) == n
    kinds = sorted(sp["kind"] for sp in out["special_points"])
    assert kinds == ["grazing", "sn", "sn"]
    assert all(1.38 < sp["omega"] < 1.45 and len(sp["multipliers"]) == 14 for sp in out["special_points"])
    assert json.loads(path.read_text())["omega"] == out["omega"]


def test_cli_errors():
    with pytest.raises(ValueError, match="omega"):
        _cli(["orbit", "--preset", "cpnf", "--period", "1"])
    with pytest.raises(ValueError, match="range"):
        _cli(["continue", "--preset", "cpnf", "--period", "1"])
    with pytest.raises(ValueError, match="--set omega"):
        _cli(["continue", "--preset", "cpnf", "--param", "alpha", "--range", "0.1:0.2"])
    with pytest.raises(ValueError, match="--omega"):
        _cli(["continue", "--preset", "cpnf", "--omega", "1.3:1.2"])


def test_hermite_predictor_is_exact_for_polynomials_of_its_degree():
    from hbgear.shooting.stepping import hermite_extrapolation as _hermite_extrapolation
    # X(p) = p^5 - 2 p^3 + p (degree 5 = 2 * 3 - 1): three points with tangents give it exactly
    X = lambda p: np.array([p ** 5 - 2 * p ** 3 + p, 3.0 * p])
    dX = lambda p: np.array([5 * p ** 4 - 6 * p ** 2 + 1, 3.0])
    ps = [0.1, 0.17, 0.24]
    got = _hermite_extrapolation(ps, [X(p) for p in ps], [dX(p) for p in ps], 0.31)
    np.testing.assert_allclose(got, X(0.31), rtol=1e-12, atol=1e-13)
    # two points: the cubic Hermite, exact for cubics only
    got = _hermite_extrapolation(ps[1:], [X(p) for p in ps[1:]], [dX(p) for p in ps[1:]], 0.31)
    assert np.max(np.abs(got - X(0.31))) > 1e-6


def test_loose_jacobian_keeps_the_orbit_and_gives_multipliers_to_its_tolerance():
    system = preset("cpnf", alpha=0.2)
    tight = periodic_orbit(system, 1.5, 1, options=ShootingOptions(jacobian_rtol=1e-10))
    loose = periodic_orbit(system, 1.5, 1, options=ShootingOptions(jacobian_rtol=1e-8))
    assert np.max(np.abs(tight.x0 - loose.x0)) < 1e-9          # Newton's residual stays exact
    gap = np.abs(tight.multipliers[:, None] - loose.multipliers[None, :]).min(axis=1)
    assert np.max(gap) < 5e-8
    with pytest.raises(ValueError, match="jacobian_rtol"):
        ShootingOptions(jacobian_rtol=1e-2)


# --------------------------------------------------------------------------- minimal period
P2_GEAR = dict(alpha=0.4)      # miter7 at Omega = 1.2: the stable 1/2 attractor next to an
P2_OMEGA = 1.2                 # unstable period-1 orbit


def test_requested_period_is_solved_from_the_attractor_and_says_when_it_differs():
    system = preset("miter7", **P2_GEAR)
    free = periodic_orbit(system, P2_OMEGA)
    assert free.period == 2 and free.label == "1/2" and free.stable
    assert free.requested_period is None and not free.period_mismatch
    assert free.status == 0
    two = periodic_orbit(system, P2_OMEGA, period=2)
    assert two.period == 2 and two.label == "1/2" and two.stable
    assert two.lam_min == pytest.approx(0.0621, abs=1e-3)
    assert two.lam_max == pytest.approx(2.2726, abs=1e-3)
    assert two.requested_period == 2 and not two.period_mismatch and two.status == 0
    one = periodic_orbit(system, P2_OMEGA, period=1)
    assert one.success and one.period == 2 and one.label == "1/2"
    assert one.period_mismatch and one.requested_period == 1
    from hbgear.errors import PERIOD_DIFFERS
    assert one.status == PERIOD_DIFFERS > 0
    assert "period 1 was requested" in one.message and "period 2" in one.message
    d = one.to_dict()
    assert d["period_mismatch"] is True and d["requested_period"] == 1 and d["period"] == 2


def test_an_orbit_solved_at_a_multiple_of_its_period_reports_its_minimal_period():
    system = preset("miter7", **P2_GEAR)
    # the unstable period-1 orbit, from the static equilibrium (a guess: no transient)
    p1 = periodic_orbit(system, P2_OMEGA, period=1, guess=static_state(system))
    assert p1.period == 1 and not p1.stable and p1.label == "0/1"
    twice = periodic_orbit(system, P2_OMEGA, period=2, guess=p1.x0)
    assert twice.success and twice.period == 1 and twice.label == "0/1"
    assert twice.period_mismatch and "minimal period 1" in twice.message
    np.testing.assert_allclose(twice.x0, p1.x0, atol=1e-8)
    np.testing.assert_allclose(np.abs(twice.multipliers), np.abs(p1.multipliers), rtol=1e-5)
    # and independently: the state repeats after one period
    x1 = state_map(system, P2_OMEGA, twice.x0, 1, IntegratorOptions(rtol=1e-11, atol=1e-13,
                                                                      propagator=False))
    assert np.max(np.abs(x1 - twice.x0)) < 1e-7


def test_orbit_cli_with_period_two_finds_the_stable_attractor(capsys):
    from hbgear.cli import main
    code = main(["orbit", "--preset", "miter7", "--set", "omega=1.2", "--set", "alpha=0.4",
                 "--period", "2", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["label"] == "1/2" and out["period"] == 2 and out["stable"]
    assert out["lam_min"] == pytest.approx(0.0621, abs=1e-3)
    assert out["lam_max"] == pytest.approx(2.2726, abs=1e-3)
    assert out["period_mismatch"] is False
    code = main(["orbit", "--preset", "miter7", "--set", "omega=1.2", "--set", "alpha=0.4",
                 "--period", "1"])
    text = capsys.readouterr().out
    assert code == 0
    assert "period 2, label 1/2" in text and "note: " in text and "period 1 was requested" in text
