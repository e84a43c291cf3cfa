"""Bifurcations along shooting branches: SN, PD, NS, grazing, and PD branch switching."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from hbgear.continuation import ContinuationOptions, continuation
from hbgear.model import Element, Harmonic, System, preset
from hbgear.shooting import (CPNFOptions, continue_orbit, periodic_orbit, psi_pd, psi_sn,
                             unstable_count)
from hbgear.timedomain import Flow

EPS = 0.1   # Mathieu: x'' + (delta + eps cos t) x = 0


def mathieu_trace(delta, eps=EPS):
    """trace of the monodromy of the Mathieu equation by solve_ivp (an independent integrator)."""
    def f(t, y):
        return [y[1], -(delta + eps * math.cos(t)) * y[0], y[3], -(delta + eps * math.cos(t)) * y[2]]
    sol = solve_ivp(f, (0.0, 2 * math.pi), [1.0, 0.0, 0.0, 1.0], method="DOP853", rtol=1e-13,
                    atol=1e-14)
    return sol.y[0, -1] + sol.y[3, -1]


def mathieu_branch(lo, hi, ds_max):
    system = preset("mathieu", eps=EPS, delta=lo)
    return continue_orbit(system, lo, hi, param="delta", omega=1.0, period=1, guess=np.zeros(2),
                          options=CPNFOptions(ds=ds_max, ds_max=ds_max))


def test_mathieu_first_tongue_is_bounded_by_period_doublings():
    br = mathieu_branch(0.15, 0.35, 0.01)
    assert br.success and np.all(br.x == 0.0)
    assert [sp.kind for sp in br.special_points] == ["pd", "pd"]
    lo, hi = (sp.p for sp in br.special_points)
    # transition curves delta = 1/4 -+ eps/2 - eps^2/8 + O(eps^3) (eps^3/32 = 3e-5)
    assert lo == pytest.approx(0.25 - EPS / 2 - EPS ** 2 / 8, abs=1e-4)
    assert hi == pytest.approx(0.25 + EPS / 2 - EPS ** 2 / 8, abs=1e-4)
    # independent: trace(M) = -2 by solve_ivp and Brent
    assert lo == pytest.approx(brentq(lambda d: mathieu_trace(d) + 2, 0.15, 0.25, xtol=1e-13), abs=1e-6)
    assert hi == pytest.approx(brentq(lambda d: mathieu_trace(d) + 2, 0.25, 0.35, xtol=1e-13), abs=1e-6)
    for sp in br.special_points:
        assert sp.bracket[0] <= sp.p <= sp.bracket[1] and sp.data["located"]
        assert abs(sp.data["mu_re"] + 1) < 1e-3     # a double -1: it splits like sqrt(delta - delta*)
    inside = (br.p > lo) & (br.p < hi)
    assert np.all(~br.stable[inside]) and np.all(br.stable[~inside & ((br.p < lo - 1e-3) | (br.p > hi + 1e-3))])


def test_mathieu_second_tongue_is_bounded_by_multipliers_through_plus_one():
    br = mathieu_branch(0.99, 1.01, 0.001)
    assert [sp.kind for sp in br.special_points] == ["sn", "sn"]
    lo, hi = (sp.p for sp in br.special_points)
    assert not any(sp.data["fold"] for sp in br.special_points)   # the trivial branch passes
    # delta = 1 - eps^2/12 and 1 + 5 eps^2/12, + O(eps^4) (2e-5)
    assert lo == pytest.approx(1 - EPS ** 2 / 12, abs=1e-4)
    assert hi == pytest.approx(1 + 5 * EPS ** 2 / 12, abs=1e-4)
    assert lo == pytest.approx(brentq(lambda d: mathieu_trace(d) - 2, 0.99, 1.0, xtol=1e-13), abs=1e-6)
    assert hi == pytest.approx(brentq(lambda d: mathieu_trace(d) - 2, 1.0, 1.01, xtol=1e-13), abs=1e-6)


def test_bifurcation_test_functions():
    mu = np.array([-1.5, -1 / 1.5, 0.3 + 0.4j, 0.3 - 0.4j])
    assert psi_pd(mu) < 0 and psi_sn(mu) > 0
    assert unstable_count(mu) == 1 and unstable_count(np.array([1.0 + 1e-9]), tol=1e-6) == 0
    assert psi_sn(np.array([1.2, 0.5])) < 0 and psi_pd(np.array([1.2, 0.5])) > 0


def duffing_hb_folds(H=7, N=64, zeta=0.025, gamma=0.1, F=0.18):
    """Folds of the multi-harmonic balance FRC of q'' + 2 zeta q' + q + gamma q^3 = F cos(w t),
    written here from scratch (AFT, analytic Jacobian) and continued by hbgear.continuation:
    a frequency-domain method independent of the shooting."""
    th = 2 * np.pi * np.arange(N) / N
    k = np.arange(1, H + 1)
    E = np.ones((N, 2 * H + 1))
    E[:, 1::2], E[:, 2::2] = np.cos(np.outer(th, k)), np.sin(np.outer(th, k))
    P = E.T * (2.0 / N)
    P[0] /= 2
    f = np.zeros(2 * H + 1)
    f[1] = F

    def L(w):
        A = np.zeros((2 * H + 1, 2 * H + 1))
        A[0, 0] = 1.0
        for j in k:
            c, s = 2 * j - 1, 2 * j
            A[c, c] = A[s, s] = 1 - (j * w) ** 2
            A[c, s], A[s, c] = 2 * zeta * j * w, -2 * zeta * j * w
        return A

    def dL(w):
        A = np.zeros((2 * H + 1, 2 * H + 1))
        for j in k:
            c, s = 2 * j - 1, 2 * j
            A[c, c] = A[s, s] = -2 * j * j * w
            A[c, s], A[s, c] = 2 * zeta * j, -2 * zeta * j
        return A

    def residual(X, w):
        q = E @ X
        R = L(w) @ X + P @ (gamma * q ** 3) - f
        J = L(w) + P @ (3 * gamma * q[:, None] ** 2 * E)
        return R, J, dL(w) @ X

    x0 = np.linalg.solve(L(0.5), f)
    br = continuation(residual, x0, 0.5, 1.6, options=ContinuationOptions(ds=0.02, ds_max=0.05,
                                                                          fold_tol=1e-10))
    assert br.success
    return sorted(sp.p for sp in br.folds)


def test_duffing_saddle_nodes_coincide_with_the_harmonic_balance_folds():
    system = preset("duffing")                          # NLvib example 01
    br = continue_orbit(system, 0.5, 1.6, period=1, guess=[0.0, 0.0])
    assert br.success
    sn = [sp for sp in br.special_points if sp.kind == "sn"]
    assert len(sn) == 2 and all(sp.data["fold"] and sp.data["located"] for sp in sn)
    assert [sp.kind for sp in br.special_points] == ["sn", "sn"]      # no PD, NS, grazing
    folds = sorted(sp.p for sp in sn)
    hb = duffing_hb_folds()
    assert folds == pytest.approx(hb, abs=1e-3)
    assert folds == pytest.approx([1.1157, 1.2696], abs=1e-3)         # NLvib's HB folds
    for sp in sn:     # a multiplier at +1 (smooth fold)
        assert abs(sp.data["mu_re"] - 1) < 1e-6 and sp.data["mu_im"] == 0
    # the branch between the two folds is the unstable middle one
    i, j = sorted(sp.index for sp in sn)
    assert np.all(~br.stable[i + 1:j + 1]) and br.stable[i] and br.stable[j + 1]


def nlvib03():
    """NLvib example 03: masses [1, 1], chain springs [0, 1, 1], dampers 0.03 times the
    springs, 0.1 cos(Omega t) on DOF 2, a unilateral spring 100 max(q1 - 1, 0) on DOF 1.

    The unilateral spring is a dead zone read through an auxiliary coordinate z held
    at 1 (``z'' + 2.5 z' + z = 1``, overdamped, uncoupled): ``u = q1 + L z`` with gap
    ``L + 1`` engages for ``q1 > 1`` and, on its other side, only for
    ``q1 < -2L - 1`` (never reached). z's multipliers are exp(-0.5 T), exp(-2 T).
    """
    Lz = 10.0
    K = np.array([[1.0, -1.0, 0.0], [-1.0, 2.0, 0.0], [0.0, 0.0, 1.0]])
    C = 0.03 * K
    C[2, 2] = 2.5
    spring = Element("deadzone", [1.0, 0.0, Lz], [100.0, 0.0, 0.0], gap=Lz + 1.0)
    return System(np.eye(3), C, K, (spring,), [0.0, 0.0, 1.0],
                  (Harmonic(1, [0.0, 0.1, 0.0], [0.0, 0.0, 0.0]),), dof_names=("q1", "q2", "z"),
                  name="nlvib03")


def test_nlvib03_period_doubling_near_the_peak_and_neimark_sacker_near_0_6():
    system = nlvib03()
    x0 = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    br = continue_orbit(system, 0.8, 0.5, period=1, guess=x0, options=CPNFOptions(ds_max=0.02))
    assert br.success and br.p[-1] == pytest.approx(0.5)
    assert np.all(np.abs(br.x[:, 2] - 1.0) < 1e-9)               # the auxiliary z stays at 1
    peak = br.p[np.argmax(br.lam_max)]
    assert 0.745 < peak < 0.76 and br.lam_max.max() > 1.0        # the contact resonance
    pd = [sp for sp in br.special_points if sp.kind == "pd"]
    ns = [sp for sp in br.special_points if sp.kind == "ns"]
    assert pd and all(0.73 < sp.p < 0.76 for sp in pd)
    for sp in pd:
        assert abs(sp.data["mu_re"] + 1) < 1e-5 and sp.data["mu_im"] == 0
    # the point of largest amplitude lies beyond a PD (unstable), as in NLvib's figure
    assert not br.stable[np.argmax(br.lam_max)]
    assert len(ns) == 2
    lo, hi = sorted(ns, key=lambda sp: sp.p)
    assert 0.57 < lo.p < 0.6 < hi.p < 0.63                        # 0.6 is beyond NS
    mu = complex(hi.data["mu_re"], hi.data["mu_im"])
    assert abs(abs(mu) - 1) < 1e-5 and abs(mu.imag) > 0.1         # a complex pair on the circle
    # the lower one is induced by grazing: the contact is lost there (max q1 = gap 1) and the
    # pair jumps across the circle (1.49 -> 0.94) instead of crossing it smoothly
    # (the located point sits within 1e-7 of the grazing, where |mu| is anywhere on that jump)
    mu = complex(lo.data["mu_re"], lo.data["mu_im"])
    assert 0.9 < abs(mu) < 1.5 and abs(mu.imag) > 0.1
    assert abs(br.lam_max[lo.index] - 1) < 1e-3
    at = int(np.argmin(np.abs(br.p - 0.6)))
    assert not br.stable[at] and np.sum(np.abs(br.multipliers[at]) > 1) == 2


def test_nlvib03_with_its_unilateral_spring_gives_the_same_bifurcations():
    """The stated model (a genuine unilateral element, one-sided switching surface) against
    the dead-zone formulation above: the same PD and NS points."""
    K = np.array([[1.0, -1.0], [-1.0, 2.0]])
    system = System(np.eye(2), 0.03 * K, K,
                    (Element("unilateral", [1.0, 0.0], [100.0, 0.0], gap=1.0),), [0.0, 0.0],
                    (Harmonic(1, [0.0, 0.1], [0.0, 0.0]),), dof_names=("q1", "q2"))
    opts = CPNFOptions(ds_max=0.02)
    br = continue_orbit(system, 0.8, 0.5, period=1, guess=np.zeros(4), options=opts)
    ref = continue_orbit(nlvib03(), 0.8, 0.5, period=1,
                         guess=np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]), options=opts)
    assert br.success and br.p[-1] == pytest.approx(0.5)
    for kind in ("pd", "ns"):
        got = sorted(sp.p for sp in br.special_points if sp.kind == kind)
        want = sorted(sp.p for sp in ref.special_points if sp.kind == kind)
        assert len(got) == len(want) > 0
        np.testing.assert_allclose(got, want, atol=1e-5)


def test_gear_grazing_and_folds_are_located():
    system = preset("cpnf", alpha=0.2)
    br = continue_orbit(system, 1.37, 1.43, period=1, options=CPNFOptions(ds_max=0.01))
    kinds = [sp.kind for sp in br.special_points]
    assert kinds == ["grazing", "sn", "sn"]
    g = br.special_points[0]
    # located: the orbits next to grazing integrate with the sensitivity column (a dip of
    # 1e-5 below b used to make the switching logic chatter)
    assert g.data["extreme"] == "lam_min" and g.data["boundary"] == "+b" and g.data["located"]
    assert br.label[g.index] == "0/1" and br.label[g.index + 1] == "1/1"
    orb = periodic_orbit(system, g.p, 1, g.x)
    assert abs(orb.lam_min - system.params.b) < 1e-6           # grazes +b
    # regression values, each backed by two independent methods in
    # tests/test_crosscheck_bifurcations.py: the grazing 1.4189598 by the HB FRC (H = 25:
    # 1.4189563, 3.5e-6) and by a brute-force sweep's lam_min (1.418958, 2e-6); the folds
    # 1.42186 and 1.38242 by the HB turning points (1.4e-6 and 1.6e-5) and by the jumps of
    # an up/down sweep (5e-4, the sweep's step)
    assert abs(g.p - 1.4189598) < 1e-6
    fold = br.special_points[1]
    assert fold.data["fold"] and abs(fold.p - 1.42186) < 1e-4 and abs(fold.data["mu_re"] - 1) < 1e-4
    assert br.special_points[2].data["fold"] and abs(br.special_points[2].p - 1.38242) < 1e-4


def test_period_doubling_branch_switching_on_the_gear():
    system = preset("cpnf", alpha=0.2)
    br = continue_orbit(system, 1.2, 1.35, period=1, options=CPNFOptions(switch=True, pmax=4))
    pds = [sp for sp in br.special_points if sp.kind == "pd"]
    # regression values: Hill's PD on the HB FRC (H = 25, full Hill matrix) agrees to 2.4e-6
    # and 1.1e-6, and a brute-force sweep's section splits between the two sweep points
    # (5e-4 apart) that bracket each (tests/test_crosscheck_bifurcations.py)
    assert [round(sp.p, 4) for sp in pds] == [1.2254, 1.2985]
    assert len(br.children) == 2 and all(c.period == 2 for c in br.children)
    for child in br.children:
        assert child.origin.kind == "pd" and child.success
        assert abs(child.p[0] - child.origin.p) < 0.02
        # genuinely of period 2: one period does not close the orbit, two do
        flow = Flow(system, float(child.p[0]))
        x1 = flow.advance(child.x[0], 0.0, flow.period)[0]
        x2 = flow.advance(x1, 0.0, flow.period)[0]
        assert np.max(np.abs(x1 - child.x[0])) > 1e-2 and np.max(np.abs(x2 - child.x[0])) < 1e-8
    # the second child becomes stable through a Neimark-Sacker point (the torus of the sweep)
    second = br.children[1]
    ns = [sp for sp in second.special_points if sp.kind == "ns"]
    assert len(ns) == 1 and 1.23 < ns[0].p < 1.24
    assert second.stable[-1] and second.label[-1] == "1/2"
    # and its stable end equals the attractor a transient settles on at Omega = 1.2
    orb = periodic_orbit(system, 1.2, 2, second.x[-1])
    flow = Flow(system, 1.2)
    x = flow.advance(orb.x0 + 1e-3, 0.0, 2000 * flow.period)[0]
    assert np.max(np.abs(x - orb.x0)) < 1e-8


def double_well(p):
    """``q'' + 2 zeta q' - q + gamma q^3 = F cos(Omega t)`` (the Duffing parameters, negative
    linear stiffness): its period-doubling cascade in ``F`` is the textbook route to chaos."""
    one = np.ones(1)
    return System(np.eye(1), [[2 * p.zeta]], [[-1.0]], (Element("cubic", one, p.gamma * one),),
                  [0.0], (Harmonic(1, [p.F], [0.0]),), name="double-well", params=p,
                  builder=double_well)


def test_period_doubling_cascade_by_branch_switching():
    from hbgear.model import DuffingParams

    system = double_well(DuffingParams(zeta=0.15, gamma=1.0, F=0.2))
    first = periodic_orbit(system, 1.2, 1, [1.0, 0.0])
    br = continue_orbit(system, 0.2, 0.36, param="F", omega=1.2, period=1, guess=first.x0,
                        options=CPNFOptions(ds_max=0.005, switch=True, pmax=8))
    chain, b = [], br
    while True:
        pds = [sp for sp in b.special_points if sp.kind == "pd"]
        assert len(pds) == 1 and pds[0].data["located"] and abs(pds[0].data["mu_re"] + 1) < 1e-5
        chain.append((b.period, pds[0].p))
        if not b.children:
            break
        assert len(b.children) == 1
        b = b.children[0]
        assert b.origin is pds[0] and b.stable[1] and abs(b.p[0] - pds[0].p) < 1e-2
    assert [P for P, _ in chain] == [1, 2, 4, 8]       # the period-16 branch is beyond pmax
    f = [p for _, p in chain]
    # regression value: an independent Newton shooting on scipy's solve_ivp puts the first
    # PD at 0.2655818 (tests/test_crosscheck_bifurcations.py)
    assert f[0] == pytest.approx(0.26558, abs=1e-5)
    # successive intervals shrink by about Feigenbaum's 4.669
    for a, b_, c in zip(f, f[1:], f[2:]):
        assert 4.2 < (b_ - a) / (c - b_) < 5.2
