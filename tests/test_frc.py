"""Acceptance tests of ``hbgear.frequency_response`` (acceptance).

Every number is checked against an independent result: the exact linear FRF,
NLvib's published Duffing curve, a shooting solution of NLvib's example 03
written here with ``scipy.integrate.solve_ivp``, hbgear's time integrator
(sweeps, long transients, the variational equations), and the folds of the
one-DOF spur gear.  Tests marked ``xfail(strict=True)`` hold acceptance items
the engines do not meet yet; each reason says what fails and by how much, and
the mark must go when the engine is fixed (a strict xfail that passes fails).
"""
import csv
import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hbgear import FRCOptions, FRCResult, frequency_response, preset
from hbgear import cli
from hbgear.continuation import ContinuationOptions, continuation
from hbgear.frc import make_problem
from hbgear.hb import hill
from hbgear.model import Element, Harmonic, MeshInfo, System
from hbgear.solve import SolverOptions, solve
from hbgear.timedomain import Flow, IntegratorOptions, sweep

# A corrector tolerance far below the default (1e-9 RMS): the linear FRF check
# must see the HB equations, not the corrector's stopping rule.
TIGHT = FRCOptions(continuation=ContinuationOptions(ds=0.02, ds_min=1e-7, ds_max=0.08,
                                                    max_steps=4000, tol=1e-13))
GEAR_SAMPLES = 256      # AFT samples for the 7-DOF checks; the default N = 64 at H = 15 is
                        # 2.5e-3 off the time integrator at alpha = 0.2 (N = 128: 4e-5)
TD_RTOL = 1e-12         # integrator tolerances of the monodromy and shooting references
TD_ATOL = 1e-14


# ------------------------------------------------------------------ helpers
def initial_state(X, omega, n, nu=1):
    """``[q(0), q'(0)]`` of a harmonic-major HB vector (phase 0 = tau 0)."""
    Q = np.asarray(X, dtype=float).reshape(-1, n)
    k = np.arange(1, (Q.shape[0] - 1) // 2 + 1)[:, None]
    w = omega / nu
    return np.concatenate([Q[0] + Q[1::2].sum(0), w * (k * Q[2::2]).sum(0)])


def periodic_orbit(system, omega, x0, tol=1e-10, max_iter=20):
    """Period-1 orbit by Newton on ``P(x) - x`` with the monodromy from the variational
    equations (hbgear's Flow, ``ncol = 2n``). Returns ``(x, Phi)``."""
    n2 = 2 * system.ndof
    flow = Flow(system, omega, IntegratorOptions(rtol=TD_RTOL, atol=TD_ATOL), ncol=n2)
    x = np.asarray(x0, dtype=float)
    for _ in range(max_iter):
        y0 = np.concatenate([x, np.eye(n2).ravel()])
        flow.reset(y0)
        y1, _ = flow.advance(y0, 0.0, flow.period)
        Phi = y1[n2:].reshape(n2, n2).T
        G = y1[:n2] - x
        if np.max(np.abs(G)) < tol:
            return x, Phi
        x = x - np.linalg.solve(Phi - np.eye(n2), G)
    raise AssertionError(f"shooting did not converge at Omega = {omega}: |G| = {np.max(np.abs(G)):.2e}")


def monodromy(system, omega, x):
    """Monodromy over one period from ``x`` (variational equations)."""
    n2 = 2 * system.ndof
    flow = Flow(system, omega, IntegratorOptions(rtol=TD_RTOL, atol=TD_ATOL), ncol=n2)
    y1, _ = flow.advance(np.concatenate([x, np.eye(n2).ravel()]), 0.0, flow.period)
    return y1[n2:].reshape(n2, n2).T, np.max(np.abs(y1[:n2] - x))


def arc_parts(result):
    """Index arrays of the parts of branch 0 before, between and after its two folds."""
    folds = sorted(sp.index for sp in result.folds)
    assert len(folds) == 2, [(sp.kind, sp.p) for sp in result.special_points]
    idx = np.flatnonzero(result.branch == 0)
    return idx[idx <= folds[0]], idx[(idx > folds[0]) & (idx <= folds[1])], idx[idx > folds[1]]


# ------------------------------------------------------------------ models
def spur_te():
    """``x'' + 0.1 x' + f(x) = 0.1 + 0.02 Omega^2 cos(Omega t)``, b = 1: the spur1dof
    preset with F_a = 0 plus a transmission-error excitation."""
    one = np.ones(1)
    return System(np.eye(1), [[0.1]], [[0.0]], (Element("deadzone", one, one, gap=1.0),), [0.1],
                  (Harmonic(1, [0.02], [0.0], omega_power=2),), dof_names=("x",),
                  name="spur1dof-te", mesh=MeshInfo(dof=0, b=1.0, f_m=0.1, xi_h=0.05))


EX03_K = np.array([[1.0, -1.0], [-1.0, 2.0]])   # chain springs [0, 1, 1]
EX03_C = 0.03 * EX03_K
EX03_KN, EX03_GAP, EX03_F = 100.0, 1.0, 0.1
EX03_RTOL = 1e-11
EX03_STEP_OVER = 1e-9     # fraction of T integrated past a contact switch before events resume


def ex03():
    """NLvib example 03: two masses, a unilateral spring (k = 100, gap 1) on DOF 1."""
    return System(np.eye(2), EX03_C, EX03_K,
                  (Element("unilateral", [1, 0], [EX03_KN, 0], gap=EX03_GAP),), [0.0, 0.0],
                  (Harmonic(1, [0.0, EX03_F], [0.0, 0.0]),), dof_names=("q1", "q2"), name="nlvib03")


def _ex03_switch(t, y):
    return y[0] - EX03_GAP


_ex03_switch.terminal = True


def ex03_period(y0, omega, t_eval=None):
    """One period of example 03 by solve_ivp (DOP853), restarted at every contact switch.

    Returns the end state and, if ``t_eval`` is given, the states there (shape (4, k)).
    """
    T = 2 * math.pi / omega

    def f(t, y):
        contact = EX03_KN * max(y[0] - EX03_GAP, 0.0)
        force = np.array([-contact, EX03_F * math.cos(omega * t)])
        return np.concatenate([y[2:], force - EX03_C @ y[2:] - EX03_K @ y[:2]])

    t, y, pieces = 0.0, np.asarray(y0, dtype=float), []
    kw = dict(method="DOP853", rtol=EX03_RTOL, atol=EX03_RTOL * 1e-2, dense_output=t_eval is not None)
    while t < T:
        sol = solve_ivp(f, (t, T), y, events=_ex03_switch, **kw)
        pieces.append((t, sol.t[-1], sol.sol))
        t, y = sol.t[-1], sol.y[:, -1]
        if sol.status == 1 and t < T:       # stopped on the switch: step over it
            sol = solve_ivp(f, (t, min(t + EX03_STEP_OVER * T, T)), y, **kw)
            pieces.append((t, sol.t[-1], sol.sol))
            t, y = sol.t[-1], sol.y[:, -1]
    if t_eval is None:
        return y, None
    out = np.empty((4, len(t_eval)))
    for j, te in enumerate(t_eval):
        a, b, s = next(p for p in pieces if p[0] <= te <= p[1])
        out[:, j] = s(te)
    return y, out


def ex03_shoot(y0, omega, tol=1e-10, h=1e-6):
    """Newton on ``P(y) - y`` with the monodromy by central finite differences."""
    y = np.asarray(y0, dtype=float)
    for _ in range(30):
        P = ex03_period(y, omega)[0]
        J = np.empty((4, 4))
        for j in range(4):
            d = np.zeros(4)
            d[j] = h
            J[:, j] = (ex03_period(y + d, omega)[0] - ex03_period(y - d, omega)[0]) / (2 * h)
        G = P - y
        if np.max(np.abs(G)) < tol:
            return y, J
        y = y - np.linalg.solve(J - np.eye(4), G)
    raise AssertionError(f"ex03 shooting did not converge at Omega = {omega}")


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def duffing_frc():
    return frequency_response(preset("duffing"), (0.5, 1.6), method="aft", harmonics=7, samples=29)


@pytest.fixture(scope="module")
def spur():
    m = spur_te()
    return m, {"df": frequency_response(m, (0.7, 1.1), method="df"),
               "aft": frequency_response(m, (0.7, 1.1), method="aft", harmonics=15)}


@pytest.fixture(scope="module")
def ex03_frc():
    return frequency_response(ex03(), (0.5, 0.8), method="aft", harmonics=21, samples=1024)


@pytest.fixture(scope="module")
def ex03_shooting(ex03_frc):
    """Shooting at the upper-branch HB point nearest a target Omega (cached)."""
    cache = {}

    def at(target):
        if target not in cache:
            r = ex03_frc
            amp = r.amplitude[:, 1]
            near = np.flatnonzero(np.abs(r.omega - target) < 2e-3)
            top = near[amp[near] > amp[near].max() - 0.02]     # the upper branch
            i = top[np.argmin(np.abs(r.omega[top] - target))]
            w = float(r.omega[i])
            y, J = ex03_shoot(initial_state(r.X[i], w, 2), w)
            cache[target] = (i, w, y, J)
        return cache[target]
    return at


@pytest.fixture(scope="module")
def gear_frcs():
    out = {}
    for alpha in (0.1, 0.2):
        m = preset("cpnf", alpha=alpha)
        out[alpha] = (m, frequency_response(m, (1.2, 1.7), method="aft", harmonics=15,
                                            samples=GEAR_SAMPLES),
                      frequency_response(m, (1.2, 1.7), method="df"))
    return out


# ------------------------------------------------------------------ Duffing, NLvib example 01
def test_duffing_peak_amplitude(duffing_frc):
    r = duffing_frc
    a = r.amplitude[:, 0]
    i = int(np.argmax(a))
    w3, a3 = r.omega[i - 1:i + 2], a[i - 1:i + 2]
    c2, c1, c0 = np.polyfit(w3, a3, 2)                  # parabola through the 3 largest points
    w_peak = -c1 / (2 * c2)
    a_peak = c0 - c1 ** 2 / (4 * c2)
    assert a_peak >= a[i] - 1e-12
    assert abs(a_peak - 2.830) < 0.002, a_peak
    assert abs(w_peak - 1.269) < 0.002, w_peak


def test_duffing_folds(duffing_frc):
    folds = sorted(sp.p for sp in duffing_frc.folds)
    assert len(folds) == 2, folds
    assert folds[0] == pytest.approx(1.1157, abs=1e-3)
    assert folds[1] == pytest.approx(1.2696, abs=1e-3)
    assert duffing_frc.success and duffing_frc.omega.min() == 0.5 and duffing_frc.omega.max() == 1.6


def test_duffing_middle_branch_unstable_by_hill(duffing_frc):
    r = duffing_frc
    lower_freq, middle, upper_freq = arc_parts(r)
    assert middle.size > 10
    assert not r.stable[middle].any()
    assert r.stable[lower_freq].all() and r.stable[upper_freq].all()
    # a saddle: one real multiplier above 1 on the middle branch
    mu = r.multipliers[middle, 0]
    assert np.all(np.abs(mu.imag) < 1e-8) and np.all(mu.real > 1)


# ------------------------------------------------------------------ linear systems
def linear_frf_error(model, result):
    """Largest difference between the HB vectors and the exact linear FRF of ``model``
    with every dead zone in contact (``f = lam - b``)."""
    K, rhs0 = model.K.copy(), model.mean_force.copy()
    for e in model.elements:
        K = K + e.modulation.mean * np.outer(e.vector, e.direction)
        rhs0 = rhs0 + e.modulation.mean * e.gap * e.vector
    q0 = np.linalg.solve(K, rhs0)
    n, err = model.ndof, 0.0
    for w, X in zip(result.omega, result.X):
        _, _, fc, fs = model.excitation(w)
        Qh = np.linalg.solve(K - w ** 2 * model.M + 1j * w * model.C, (fc - 1j * fs).sum(0))
        Q = X.reshape(-1, n)
        err = max(err, np.max(np.abs(Q[0] - q0)), np.max(np.abs(Q[1] - Qh.real)),
                  np.max(np.abs(Q[2] + Qh.imag)), np.max(np.abs(Q[3:]), initial=0.0))
    return err


LINEAR_CASES = [
    ("duffing gamma=0 aft", lambda: preset("duffing", gamma=0.0), (0.5, 1.6),
     dict(method="aft", harmonics=3)),
    ("duffing gamma=0 df", lambda: preset("duffing", gamma=0.0), (0.5, 1.6), dict(method="df")),
    ("gear alpha=0 df", lambda: preset("cpnf", alpha=0.0, f_e=0.01), (1.2, 1.7), dict(method="df")),
    ("gear alpha=0 aft", lambda: preset("cpnf", alpha=0.0, f_e=0.01), (1.2, 1.7),
     dict(method="aft", harmonics=5)),
]


@pytest.mark.parametrize("name,make,rng,kw", LINEAR_CASES, ids=[c[0] for c in LINEAR_CASES])
def test_linear_system_equals_exact_frf(name, make, rng, kw):
    model = make()
    r = frequency_response(model, rng, options=TIGHT, **kw)
    assert r.success and r.omega.min() == rng[0] and r.omega.max() == rng[1]
    if model.mesh is not None:
        assert r.lam_min.min() > model.mesh.b          # never separates: the system stays linear
        assert np.all(r.impact_state == 0)
    assert linear_frf_error(model, r) < 1e-10


def test_linear_frf_to_1e_10_with_default_options():
    model = preset("duffing", gamma=0.0)
    r = frequency_response(model, (0.5, 1.6), method="aft", harmonics=3)
    assert linear_frf_error(model, r) < 1e-10


# ------------------------------------------------------------------ NLvib example 03
# A peak of DOF 2's fundamental of 0.981 +- 0.002 at Omega = 0.754 for this
# system "agreed by three implementations" is sometimes quoted.  It is not what the stated system gives: the
# independent shooting below (Newton on the period map, solve_ivp DOP853 at rtol 1e-11,
# restarted at every contact switch) gives 0.9363 at Omega = 0.751 and 0.9297 at 0.7540, and
# hbgear's HB (H = 21, N = 1024) 0.9375 at 0.751 -- within the H = 21 truncation, ~1e-3.
# So the peak is checked against the shooting, not against 0.981.
@pytest.mark.parametrize("target", [0.70, 0.74, 0.751])
def test_ex03_upper_branch_amplitude_matches_shooting(ex03_frc, ex03_shooting, target):
    i, w, y, _ = ex03_shooting(target)
    T = 2 * math.pi / w
    ts = T * np.arange(2048) / 2048
    _, Y = ex03_period(y, w, ts)
    a1 = abs(2 * np.fft.rfft(Y[1])[1] / ts.size)     # fundamental of DOF 2
    assert abs(ex03_frc.amplitude[i, 1] - a1) < 2e-3, (w, ex03_frc.amplitude[i, 1], a1)
    assert a1 > 0.75                                  # on the upper (contact) branch


def test_ex03_continuation_reaches_both_ends(ex03_frc):
    r = ex03_frc
    assert r.success, r.message
    assert r.omega.min() == 0.5 and r.omega.max() == 0.8
    # the direction NLvib fails on ("No convergence" at 0.58 in Octave): from 0.8 down to 0.5
    problem = make_problem(ex03(), "aft", 21, 1, 1024)
    br = continuation(problem.residual, problem.linear_solution(0.8), 0.8, 0.5,
                      options=FRCOptions().continuation)
    assert br.stop_reason == "end of range", br.message
    assert br.p[-1] == 0.5 and br.p.max() == pytest.approx(0.8)


EX03_HILL_REASON = (
    "engine: the H = 21 HB orbit of the stiff unilateral contact (k = 100) is off: its contact "
    "lasts 3.58 % of the period against 3.39 % for the time-domain orbit, and the multipliers "
    "of this contact are that sensitive to it. The linearisation about the HB orbit has "
    "max|mu| = 1.581 at Omega = 0.700 (its exact matrix-exponential monodromy; reduced Hill on "
    "the exact contact arcs converges to it: 21 / 42 / 84 / 168 harmonics give 0.86 / 1.54 / "
    "1.576 / 1.580), where shooting (finite-difference monodromy) gives 0.859, stable: the flag "
    "is wrong whatever Hill's truncation. The FRC's default 7-harmonic Hill matrix adds its "
    "own error: max|mu| = 3.59 at 0.700 and 3.78 at 0.752, against the shooting's 0.859 and "
    "1.195 (the period doubling at 0.751-0.752).")


@pytest.mark.parametrize("target", [
    pytest.param(0.70, marks=pytest.mark.xfail(strict=True, reason=EX03_HILL_REASON)),
    0.752])
def test_ex03_hill_flag_matches_shooting(ex03_frc, ex03_shooting, target):
    i, w, _, J = ex03_shooting(target)
    mu = np.linalg.eigvals(J)
    assert bool(ex03_frc.stable[i]) == bool(np.max(np.abs(mu)) < 1), (
        w, np.abs(ex03_frc.multipliers[i]).max(), np.abs(mu).max())


@pytest.mark.parametrize("target", [      # each case evaluated on its own
    pytest.param(0.70, marks=pytest.mark.xfail(strict=True, reason=EX03_HILL_REASON)),
    pytest.param(0.752, marks=pytest.mark.xfail(strict=True, reason=EX03_HILL_REASON))])
def test_ex03_hill_multipliers_match_shooting(ex03_frc, ex03_shooting, target):
    i, w, _, J = ex03_shooting(target)
    mu = np.linalg.eigvals(J)
    assert abs(np.abs(ex03_frc.multipliers[i]).max() - np.abs(mu).max()) < 1e-2, (
        w, np.abs(ex03_frc.multipliers[i]).max(), np.abs(mu).max())


def test_ex03_monodromy_stability_matches_shooting(ex03_frc, ex03_shooting):
    # with the unilateral spring on the time integrator, FRCOptions(stability="monodromy")
    # integrates the variational equations from each HB state: the flags Hill gets wrong
    # at 0.70 (see the xfails above) come out right
    r = frequency_response(ex03(), (0.5, 0.8), method="aft", harmonics=21, samples=1024,
                           options=FRCOptions(stability="monodromy"))
    for target in (0.70, 0.752):
        i, w, _, J = ex03_shooting(target)
        j = int(np.argmin(np.abs(r.omega - w) + 10 * np.abs(r.amplitude[:, 1]
                                                            - ex03_frc.amplitude[i, 1])))
        ref = np.max(np.abs(np.linalg.eigvals(J)))
        assert bool(r.stable[j]) == bool(ref < 1), (w, np.abs(r.multipliers[j]).max(), ref)
        assert abs(np.abs(r.multipliers[j]).max() - ref) < 0.05


def test_ex03_top_is_period_doubled_by_shooting(ex03_shooting):
    # the period-1 orbit at the top of the resonance loses stability by a flip: the
    # time-domain attractor there is of period 2 (see the slow test below)
    _, w, _, J = ex03_shooting(0.752)
    mu = np.linalg.eigvals(J)
    lead = mu[np.argmax(np.abs(mu))]
    assert abs(lead.imag) < 1e-6 and lead.real < -1.05, mu
    _, _, _, J70 = ex03_shooting(0.70)
    assert np.max(np.abs(np.linalg.eigvals(J70))) < 0.95


@pytest.mark.slow
def test_ex03_period_two_attractor_at_0752(ex03_shooting):
    _, w, y, J = ex03_shooting(0.752)
    mu, vec = np.linalg.eig(J)
    k = int(np.argmax(np.abs(mu)))
    x = y + 1e-3 * np.real(vec[:, k])            # leave the unstable period-1 orbit along the flip
    section = []
    for _ in range(400):
        x = ex03_period(x, w)[0]
        section.append(x.copy())
    s = np.array(section[-40:])
    assert np.max(np.abs(s[2:] - s[:-2])) < 1e-6      # period 2 ...
    assert np.max(np.abs(s[1:] - s[:-1])) > 1e-3      # ... and not period 1


# ------------------------------------------------------------------ one-DOF spur gear
def test_spur_df_folds(spur):
    _, r = spur
    folds = sorted(sp.p for sp in r["df"].folds)
    assert len(folds) == 2, folds
    assert folds[0] == pytest.approx(0.8746, abs=1e-3)
    assert folds[1] == pytest.approx(0.9265, abs=1e-3)


def _jump(points):
    """The pair of consecutive sweep frequencies across which lam_max jumps the most."""
    lm = np.array([p.lam_max for p in points])
    k = int(np.argmax(np.abs(np.diff(lm))))
    return sorted((points[k].omega, points[k + 1].omega)), abs(lm[k + 1] - lm[k])


def test_spur_sweeps_jump_where_the_aft_folds_are(spur):
    m, r = spur
    grid = np.round(np.arange(0.85, 0.9501, 0.01), 4)
    up = sweep(m, grid, direction="up").points
    down = sweep(m, grid, direction="down").points
    assert all(p.period == 1 for p in up + down)
    (a, b), size = _jump(up)
    assert (a, b) == (0.92, 0.93) and size > 0.03
    assert up[grid.tolist().index(0.92)].impact_state == 0 and up[grid.tolist().index(0.93)].impact_state == 1
    (c, d), size = _jump(down)
    assert (c, d) == (0.88, 0.89) and size > 0.03
    folds = sorted(sp.p for sp in r["aft"].folds)
    assert len(folds) == 2
    assert c < folds[0] < d, folds
    assert a < folds[1] < b, folds


def test_spur_band_impact_states(spur):
    # A claim to check: "the whole multi-valued band is single-sided impact".  What holds:
    # between the folds, the upper (resonant) branch and the unstable middle branch are
    # single-sided impact (I = 1), while the lower branch there stays in contact (I = 0)
    # until it grazes just below its fold (DF 1.5e-3, AFT 3e-3 below it, in a band 0.05
    # wide), so n/I = 2/1-0 inside the band; no point anywhere is double-sided.
    m, r = spur
    for method in ("df", "aft"):
        res = r[method]
        lo, hi = sorted(sp.p for sp in res.folds)
        before, middle, after = arc_parts(res)
        band = (res.omega > lo) & (res.omega < hi)
        first_fold = min(sp.index for sp in res.folds)
        graze = [sp.p for sp in res.special_points if sp.kind == "grazing" and sp.index < first_fold]
        top = min(graze) if graze else hi
        assert hi - top < 0.1 * (hi - lo), (method, top, hi)
        for part, state in ((before, 0), (middle, 1), (after, 1)):
            sel = part[band[part]]
            if state == 0:
                sel = sel[res.omega[sel] < top]       # the lower branch up to its grazing
            assert sel.size > 0 and np.all(res.impact_state[sel] == state), (method, state)
        assert not np.any(res.impact_state == 2)
        assert not res.stable[middle[1:-1]].any()
        assert res.state_at(0.91) == ("2/1-0", [1, 0])
        assert res.state_at(0.80) == ("1/0", [0]) and res.state_at(1.0) == ("1/1", [1])
    # and the time domain agrees: inside the band the up sweep stays in contact, the down
    # sweep separates once per period
    grid = [0.90, 0.91]
    assert [p.impact_state for p in sweep(m, [0.80] + grid, direction="up").points[1:]] == [0, 0]
    assert [p.impact_state for p in sweep(m, [0.99] + grid, direction="down").points[1:]] == [1, 1]


# ------------------------------------------------------------------ the 7-DOF gear
# five stable period-1 points per curve: (target Omega, impact state), both sides of the band
GEAR_POINTS = [(1.22, 0), (1.32, 0), (1.39, 0), (1.40, 1), (1.60, 1)]
FOLD_CLEARANCE = 0.005    # points this close to a fold are left out (slow transients, basins)


def _gear_points(r):
    fold_w = np.array([sp.p for sp in r.folds])
    ok = r.stable & (np.min(np.abs(r.omega[:, None] - fold_w[None]), axis=1) > FOLD_CLEARANCE)
    chosen = []
    for target, state in GEAR_POINTS:
        cand = np.flatnonzero(ok & (r.impact_state == state))
        chosen.append(int(cand[np.argmin(np.abs(r.omega[cand] - target))]))
    assert len(set(chosen)) == len(chosen), chosen
    return chosen


def _df_at(m, df, omega, lam_min, lam_max):
    """DF solution at exactly ``omega``, from the DF point nearest to (omega, lam_min, lam_max)."""
    d = np.abs(df.omega - omega) + np.abs(df.lam_min - lam_min) + np.abs(df.lam_max - lam_max)
    problem = make_problem(m, "df")
    res = solve(lambda X: problem.residual(X, omega)[:2], df.X[int(np.argmin(d))], jac=True,
                options=SolverOptions(tol=1e-12, max_iter=60))
    assert res.success, res.message
    return problem.extrema(res.x)


def _unstable_points(r):
    """The middle of the fold-to-fold branch and, where there is one, an unstable point
    outside it (alpha = 0.2: the period-doubling window near Omega = 1.25)."""
    _, middle, _ = arc_parts(r)
    out = [int(middle[middle.size // 2])]
    others = np.flatnonzero(~r.stable & (r.branch == 0))
    others = others[~np.isin(others, middle)]
    if others.size:
        out.append(int(others[others.size // 2]))
    return out


@pytest.fixture(scope="module")
def gear_refs(gear_frcs):
    """Time-domain references at the chosen points of each AFT curve: the five stable points
    (a transient from the HB state, then the monodromy from the settled orbit) and the
    unstable ones (Newton on the period map from the HB state)."""
    out = {}
    for alpha, (m, r, _) in gear_frcs.items():
        refs = []
        for i in _gear_points(r):
            w = float(r.omega[i])
            p = sweep(m, [w], x0=initial_state(r.X[i], w, 7)).points[0]
            Phi, closure = monodromy(m, w, p.state)
            refs.append(dict(i=i, omega=w, point=p, Phi=Phi, closure=closure))
        for i in _unstable_points(r):
            w = float(r.omega[i])
            x, Phi = periodic_orbit(m, w, initial_state(r.X[i], w, 7))
            refs.append(dict(i=i, omega=w, point=None, Phi=Phi, closure=0.0))
        out[alpha] = refs
    return out


@pytest.mark.parametrize("alpha", [0.1, 0.2])
def test_gear_aft_extremes_match_time_integration(gear_frcs, gear_refs, alpha):
    m, r, df = gear_frcs[alpha]
    worst_aft, worst_df, n = 0.0, 0.0, 0
    for ref in gear_refs[alpha]:
        p, i, w = ref["point"], ref["i"], ref["omega"]
        if p is None:
            continue
        assert p.period == 1 and p.impact_state == r.impact_state[i], (w, p.period, p.impact_state)
        err = max(abs(p.lam_min - r.lam_min[i]), abs(p.lam_max - r.lam_max[i]))
        assert err < 1e-3, (alpha, w, p.lam_min, r.lam_min[i], p.lam_max, r.lam_max[i])
        lo, hi = _df_at(m, df, w, p.lam_min, p.lam_max)
        err_df = max(abs(p.lam_min - lo), abs(p.lam_max - hi))
        print(f"alpha {alpha} Omega {w:.4f} I {p.impact_state}: AFT error {err:.2e}, DF error {err_df:.2e}")
        worst_aft, worst_df, n = max(worst_aft, err), max(worst_df, err_df), n + 1
    print(f"alpha {alpha}: worst AFT (H = 15, N = {GEAR_SAMPLES}) error {worst_aft:.2e}, "
          f"worst DF error {worst_df:.2e}")
    assert n == len(GEAR_POINTS)
    assert {ref["point"].impact_state for ref in gear_refs[alpha] if ref["point"]} == {0, 1}
    assert worst_df < 0.2          # a one-harmonic approximation: reported, loosely bounded


def _check_multipliers(r, ref, mu_hill, tol_abs):
    mu = np.linalg.eigvals(ref["Phi"])
    w, i = ref["omega"], ref["i"]
    assert ref["closure"] < 1e-8
    assert (np.max(np.abs(mu)) < 1) == bool(r.stable[i]), (w, np.abs(mu).max(), r.stable[i])
    err = np.max(np.abs(np.sort(np.abs(mu)) - np.sort(np.abs(mu_hill))))
    assert err < tol_abs, (w, np.sort(np.abs(mu))[-3:], np.sort(np.abs(mu_hill))[-3:])
    lead, lead_hill = mu[np.argmax(np.abs(mu))], mu_hill[np.argmax(np.abs(mu_hill))]
    if np.max(np.abs(mu)) > 1:     # the same kind of instability (sn: +1, pd: -1)
        assert np.sign(lead.real) == np.sign(lead_hill.real)
    return err




@pytest.mark.parametrize("alpha", [
    0.1, 0.2])
def test_gear_hill_multipliers_match_monodromy(gear_frcs, gear_refs, alpha):
    # the FRC's own multipliers (default FRCOptions), stable and unstable points alike
    _, r, _ = gear_frcs[alpha]
    refs = gear_refs[alpha]
    assert sum(not r.stable[ref["i"]] for ref in refs) >= 1 and len(refs) >= 6
    # measured 2.8e-4 (alpha 0.1) and 1.8e-4 (0.2): Hill at 7 harmonics on the H = 15 orbit
    worst = max(_check_multipliers(r, ref, r.multipliers[ref["i"]], 5e-4) for ref in refs)
    print(f"alpha {alpha}: Hill (FRC default truncation) vs monodromy, worst |mu| error {worst:.1e}")


@pytest.mark.parametrize("alpha", [0.1, 0.2])
def test_gear_full_hill_matrix_matches_monodromy(gear_frcs, gear_refs, alpha):
    # Hill's method itself, on all of the solution's harmonics: the complex multipliers
    m, r, _ = gear_frcs[alpha]
    problem = make_problem(m, "aft", 15, 1, GEAR_SAMPLES)
    for ref in gear_refs[alpha]:
        w, i = ref["omega"], ref["i"]
        h = hill(problem, problem.restrict(r.X[i]), w)
        _check_multipliers(r, ref, h.multipliers, 1e-4)
        mu = np.linalg.eigvals(ref["Phi"])
        dist = np.max(np.min(np.abs(h.multipliers[:, None] - mu[None]), axis=0))
        assert dist < 1e-4, (w, dist)


# ------------------------------------------------------------------ DF -> AFT seeding
def test_df_result_seeds_aft(gear_frcs):
    m, plain, df = gear_frcs[0.2]
    seeded = frequency_response(m, (1.2, 1.7), method="aft", harmonics=15, samples=GEAR_SAMPLES,
                                start=df)
    assert seeded.success and seeded.method == "aft" and seeded.harmonics == 15
    assert seeded.omega.shape == plain.omega.shape
    assert np.max(np.abs(seeded.omega - plain.omega)) < 1e-8
    assert np.max(np.abs(seeded.X - plain.X)) < 1e-7
    assert np.array_equal(seeded.stable, plain.stable)
    assert [sp.kind for sp in seeded.special_points] == [sp.kind for sp in plain.special_points]
    # the seeded curve is the AFT one, not the DF one
    assert np.max(np.abs(np.interp(1.6, seeded.omega[-5:], seeded.lam_min[-5:])
                         - np.interp(1.6, df.omega[-5:], df.lam_min[-5:]))) > 1e-3


def test_df_seed_finds_the_resonant_branch_of_the_spur_gear(spur):
    # over [0.89, 0.95] the start at 0.95 takes the DF point there (on the resonant,
    # separating branch) as its guess: both pieces are found and merged
    m, r = spur
    seeded = frequency_response(m, (0.89, 0.95), method="aft", harmonics=15, start=r["df"])
    assert seeded.success and set(seeded.branch.tolist()) == {0, 1}
    assert seeded.state_at(0.91) == ("2/1-0", [1, 0])
    hi = np.flatnonzero(seeded.branch == 1)
    assert seeded.omega[hi[0]] == 0.95 and seeded.impact_state[hi[0]] == 1
    # and the seeded points solve the AFT equations, not the DF ones
    problem = make_problem(m, "aft", 15)
    R = problem.residual(problem.restrict(seeded.X[hi[0]]), 0.95)[0]
    assert np.max(np.abs(R)) < 1e-8


# ------------------------------------------------------------------ both ends, n/I
def test_both_ends_merge_keeps_both_branches():
    # Duffing over [1.0, 1.2]: the start at 1.0 follows the resonant branch up to 1.2;
    # the start at 1.2 lands on the non-resonant branch, folds at 1.1157 and climbs the
    # unstable middle branch until it leaves the range
    r = frequency_response(preset("duffing"), (1.0, 1.2), method="aft", harmonics=7, samples=29)
    assert set(r.branch.tolist()) == {0, 1}
    up, down = np.flatnonzero(r.branch == 0), np.flatnonzero(r.branch == 1)
    assert r.omega[up[-1]] == 1.2 and r.amplitude[up[-1], 0] > 2.0
    assert r.omega[down[0]] == 1.2 and r.amplitude[down[0], 0] < 0.5
    assert [sp.kind for sp in r.folds] == ["fold"] and r.folds[0].p == pytest.approx(1.1157, abs=1e-3)
    label, states = r.state_at(1.15)
    assert states == [-1, -1] and label.startswith("2/")   # no mesh: impact state -1
    assert r.state_at(1.05)[1] == [-1]


def test_both_ends_spur_gear_inside_the_band():
    r = frequency_response(spur_te(), (0.89, 0.95), method="aft", harmonics=15)
    assert r.state_at(0.9) == ("2/1-0", [1, 0])


# ------------------------------------------------------------------ files and CLI
def test_save_load_round_trip_and_csv(spur, tmp_path):
    r = spur[1]["aft"]
    path = r.save(tmp_path / "frc.json")
    with open(path) as fh:
        assert json.load(fh)["format"] == "hbgear-frc"
    back = FRCResult.load(path)
    for name in ("omega", "X", "lam_min", "lam_max", "stable", "multipliers", "impact_state", "branch"):
        a, b = getattr(r, name), getattr(back, name)
        assert a.shape == b.shape and np.array_equal(a, b), name
    assert [(s.kind, s.p, s.index) for s in back.special_points] == \
        [(s.kind, s.p, s.index) for s in r.special_points]
    assert (back.method, back.harmonics, back.b, back.success) == (r.method, r.harmonics, r.b, r.success)
    assert back.state_at(0.91) == r.state_at(0.91)
    rows = list(csv.reader(open(r.to_csv(tmp_path / "frc.csv"))))
    assert rows[0][:7] == ["omega", "branch", "lam_min", "lam_max", "stable", "impact_state",
                           "max_abs_multiplier"]
    assert len(rows) == r.omega.size + 1
    assert np.array_equal(np.array([float(row[0]) for row in rows[1:]]), r.omega)


def test_cli_frc_json(capsys):
    code = cli.main(["frc", "--preset", "cpnf", "--set", "alpha=0.1", "--omega", "1.2:1.7",
                     "--method", "aft", "--harmonics", "15", "--json"])
    out = capsys.readouterr().out
    obj = json.loads(out)                              # exactly one JSON object on stdout
    assert code == 0 and obj["success"] is True
    m = len(obj["omega"])
    assert m > 10
    for key in ("lam_min", "lam_max", "stable", "impact_state"):
        assert len(obj[key]) == m, key
    assert all(isinstance(v, bool) for v in obj["stable"])
    assert set(obj["impact_state"]) <= {0, 1, 2}
    assert {sp["kind"] for sp in obj["special_points"]} >= {"fold"}
    assert all(set(sp) >= {"kind", "omega"} for sp in obj["special_points"])
    direct = frequency_response(preset("cpnf", alpha=0.1), (1.2, 1.7), method="aft", harmonics=15)
    assert np.allclose(obj["omega"], direct.omega) and np.allclose(obj["lam_max"], direct.lam_max)


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("kwargs,match", [
    (dict(omega=(1.0, 1.0)), "omega"),
    (dict(omega=(1.7, 1.2)), "omega"),
    (dict(omega=(0.0, 1.2)), "omega"),
    (dict(omega=(-1.0, 1.2)), "omega"),
    (dict(omega=(1.2, float("nan"))), "omega"),
    (dict(omega=1.2), "omega"),
    (dict(omega=(1.2, 1.5, 1.7)), "omega"),
    (dict(harmonics=0), "harmonics"),
    (dict(harmonics=-3), "harmonics"),
    (dict(harmonics=2.5), "harmonics"),
    (dict(harmonics=15, samples=60), "4H"),
    (dict(harmonics=5, samples=20), "4H"),
    (dict(method="shooting"), "method"),
    (dict(method="df", subharmonic=2), "subharmonic"),
])
def test_bad_input_is_rejected(kwargs, match):
    args = dict(omega=(1.2, 1.7), method="aft", harmonics=5)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        frequency_response(preset("cpnf"), **args)


def test_verify_by_shooting_reports_agreement():
    # HB (AFT, H = 15) re-solved by shooting from its own states: the same stability and
    # extremes of lam within the HB truncation error
    g = preset("cpnf", alpha=0.1)
    r = frequency_response(g, (1.3, 1.5), method="aft", harmonics=15, verify="shooting",
                           verify_every=4)
    v = r.verification
    assert v["not_converged"] == 0 and len(v["omega"]) == len(range(0, r.omega.size, 4))
    assert v["stability_mismatches"] == 0
    assert v["max_d_lam"] < 1e-3        # measured 5.2e-4 at the default N = 64 (GEAR_SAMPLES)
    with pytest.raises(ValueError, match="verify"):
        frequency_response(g, (1.3, 1.5), verify="hill")


def test_monodromy_stability_agrees_with_hill_on_the_gear():
    g = preset("cpnf", alpha=0.2)
    a = frequency_response(g, (1.2, 1.5), method="aft", harmonics=15)
    b = frequency_response(g, (1.2, 1.5), method="aft", harmonics=15,
                           options=FRCOptions(stability="monodromy"))
    assert np.array_equal(a.omega, b.omega)
    assert np.array_equal(a.stable, b.stable)
    assert np.max(np.abs(np.abs(a.multipliers[:, 0]) - np.abs(b.multipliers[:, 0]))) < 2e-3
    assert [s.kind for s in a.special_points] == [s.kind for s in b.special_points]
    with pytest.raises(ValueError, match="stability"):
        FRCOptions(stability="floquet")


def test_the_monodromy_on_the_observed_system_equals_the_full_systems():
    """The gear's monodromy stability runs on its observed system (4 states of 14) and adds
    the unobservable part's exact multipliers; the full system's monodromy with all 14
    tangent columns, a separate integration of the 7-DOF model, has the same eigenvalues."""
    from hbgear.frc import points
    g = preset("miter7", alpha=0.3)
    r = frequency_response(g, (0.5, 2.0), method="aft", harmonics=9,
                           options=FRCOptions(stability="monodromy", monodromy_rtol=1e-10))
    assert points._observed(g) is not None            # the path under test
    assert points._observed(preset("bevel_dimensional")) is None    # (friction: the full path)
    full = Flow(g, 1.0, IntegratorOptions(rtol=1e-11, atol=1e-13), ncol=2 * g.ndof)
    checked = 0
    for i in range(0, r.omega.size, 5):
        ref = points._monodromy_multipliers(g, r.X[i], float(r.omega[i]), 1, full, None)
        d = np.abs(r.multipliers[i][:, None] - ref[None, :])
        assert max(d.min(axis=0).max(), d.min(axis=1).max()) < 1e-6, r.omega[i]
        assert abs(np.abs(r.multipliers[i][0]) - np.abs(ref[0])) < 1e-7
        checked += 1
    assert checked >= 10


# ----------------------------------------------------------------- n/I rows
def _stable_lam_min(r, w):
    """lam_min of every stable solution of ``r`` at ``w`` (the segments state_at counts)."""
    out = []
    for i in range(r.omega.size - 1):
        a, c = r.omega[i], r.omega[i + 1]
        if r.branch[i] == r.branch[i + 1] and min(a, c) <= w <= max(a, c) and a != c \
                and r.stable[i] and r.stable[i + 1]:
            t = (w - a) / (c - a)
            out.append(r.lam_min[i] + t * (r.lam_min[i + 1] - r.lam_min[i]))
    return out


@pytest.fixture(scope="module")
def gear_frc_04():
    return frequency_response(preset("hb", alpha=0.4), (0.2, 2.5), method="aft", harmonics=9,
                              options=FRCOptions(stability="monodromy"))


def test_states_at_equals_state_at(gear_frc_04):
    r = gear_frc_04
    q = np.concatenate([np.linspace(0.15, 2.55, 1201), r.omega[::2], r.omega[-1:]])
    for tol in (0.0, 1e-3):
        labels, states = r.states_at(q, tol=tol)
        for k, w in enumerate(q):
            assert (labels[k], states[k]) == r.state_at(float(w), tol=tol), (w, tol)
    assert len(set(labels)) >= 5           # folds and stability changes were crossed
    r2 = FRCResult(**{**r.__dict__, "unresolved": [(1.0, 1.1)]})
    labels, states = r2.states_at([0.95, 1.0, 1.05, 1.1, 1.15])
    assert labels[1:4] == ["unknown"] * 3 and states[1:4] == [None] * 3
    assert labels[0] == r.state_at(0.95)[0] and labels[4] == r.state_at(1.15)[0]
    assert r2.state_at(1.05) == ("unknown", None)


def test_unresolved_survives_the_file_format(tmp_path, gear_frc_04):
    r = FRCResult(**{**gear_frc_04.__dict__, "unresolved": [(1.0, 1.1)]})
    back = FRCResult.load(r.save(tmp_path / "r.json"))
    assert back.unresolved == [(1.0, 1.1)]
    assert back.states_at([1.05])[0] == ["unknown"]


def test_locate_stability_places_a_period_doubling_within_tolerance():
    """hb preset, alpha = 0.2: a PD interval begins near Omega = 1.225 (the multipliers'
    pair collides at -1, so max |mu| grows like a square root).  The default steps put
    a point inside it; interpolating across the segment misplaces its start by 0.03.
    Bisection to 2e-3 must agree with a fine FRC (steps 8x finer) to 2e-3 + its step."""
    model = preset("hb", alpha=0.2)
    fine = frequency_response(model, (1.1, 1.35), method="aft", harmonics=9, options=FRCOptions(
        stability="monodromy", continuation=ContinuationOptions(ds=0.002, ds_min=1e-8,
                                                                ds_max=0.01, tol=1e-10)))
    grid = np.linspace(1.15, 1.30, 301)

    def first_unstable(r):
        labels, _ = r.states_at(grid)
        return grid[labels.index("0/-")]
    w_ref = first_unstable(fine)
    assert 1.2 < w_ref < 1.25
    plain = frequency_response(model, (0.2, 2.5), method="aft", harmonics=9,
                               options=FRCOptions(stability="monodromy"))
    located = frequency_response(model, (0.2, 2.5), method="aft", harmonics=9,
                                 options=FRCOptions(stability="monodromy", locate_stability=2e-3))
    assert abs(first_unstable(plain) - w_ref) > 0.01          # what the bisection is for
    step = np.max(np.diff(np.sort(fine.omega[(fine.omega > 1.2) & (fine.omega < 1.25)])))
    assert abs(first_unstable(located) - w_ref) <= 2e-3 + step + 1e-3
    assert located.omega.size > plain.omega.size
    i = np.argsort(np.abs(located.omega - w_ref))[:1]        # inserted points are on the curve
    assert np.all(located.branch[i] == 0)


def test_alpha_06_row_crosses_a_corner_and_stops_unbounded_branches():
    """hb preset, alpha = 0.6: with the sampled AFT the branch from 0.2 turns by 92 degrees
    at Omega = 0.4509 (a corner of the AFT, where samples cross the backlash), and both
    branches climb to infinity at the edges of a T-periodic parametric-instability tongue
    of the full-contact system near 0.57-0.61.  Before: 25-47 s, 4103 points, "step too
    small; max steps".  Now both are reported, the tongue's inside is seeded by a
    transient, and transients agree with the curve.  The exact AFT (the default for
    piecewise-linear elements) has no corner there but a smooth fold at 0.449, where the
    monodromy finds the stability change; shooting from its points near the fold
    converges within 3e-3 in lam, while from the sampled AFT's excursion around the
    corner it fails at 10 points (lam off by 4e-2)."""
    model = preset("hb", alpha=0.6)
    r = frequency_response(model, (0.2, 2.5), method="aft", harmonics=9, throw=False,
                           options=FRCOptions(stability="monodromy", unbounded_ratio=10))
    assert not r.success and "unbounded" in r.message and "seeded" in r.message
    assert r.omega.size < 1000
    near = [(sp.kind, sp.p) for sp in r.special_points if abs(sp.p - 0.4495) < 2e-3]
    assert [k for k, _ in near if k == "corner"] == [] and any(k == "fold" for k, _ in near), near
    sampled = frequency_response(model, (0.2, 2.5), method="aft", harmonics=9, throw=False,
                                 aft="sampled", options=FRCOptions(stability="monodromy",
                                                                   unbounded_ratio=10))
    corners = [sp.p for sp in sampled.special_points if sp.kind == "corner"]
    assert any(abs(p - 0.4509) < 2e-3 for p in corners), corners
    assert r.unresolved and all(c - a < 0.01 for a, c in r.unresolved)
    assert all(0.55 < a < 0.62 for a, _ in r.unresolved)
    # time integration from rest: each attractor is one of the curve's stable solutions
    from hbgear.timedomain import static_state
    for w in (0.45, 0.56, 0.59, 0.60, 0.65):
        flow = Flow(model, w)
        x, _ = flow.advance(static_state(model), 0.0, 600 * flow.period)
        x1, ys = flow.advance(x, 0.0, flow.period, flow.period * np.arange(400) / 400)
        lam_min = float(np.min(ys[:, 6]))
        assert np.max(np.abs(x1 - x)) < 1e-4 * (1 + np.max(np.abs(x)))     # period 1
        cands = _stable_lam_min(r, w)
        assert cands and min(abs(c - lam_min) for c in cands) < 0.02, (w, lam_min, cands)


def test_chord_distance_in_chunks_equals_the_direct_formula(monkeypatch):
    import hbgear.frc.branches as frc
    rng = np.random.default_rng(3)
    U, D = rng.normal(size=(40, 5)), rng.normal(size=(70, 5))
    a, d = U[:-1], U[1:] - U[:-1]
    direct = np.empty(len(D))
    for k, y in enumerate(D):
        t = np.clip(np.einsum("ij,ij->i", y - a, d) / np.einsum("ij,ij->i", d, d), 0, 1)
        direct[k] = np.min(np.linalg.norm(y - (a + t[:, None] * d), axis=1))
    monkeypatch.setattr(frc, "MERGE_CHUNK", 7 * a.size)       # chunks of 7 rows
    np.testing.assert_allclose(frc._chord_distance(U, D), direct, rtol=1e-12, atol=1e-14)
    # within a bound: exact up to it, larger than it beyond (chords far in p not measured)
    for within in (0.05, 0.5, 2.0):
        monkeypatch.setattr(frc, "MERGE_CHUNK", 7 * len(a))
        got = frc._chord_distance(U, D, within=within)
        near = direct <= within
        assert near.any() or within < 0.5
        np.testing.assert_allclose(got[near], direct[near], rtol=1e-12, atol=1e-14)
        assert np.all(got[~near] > within)


def test_merge_recognises_the_same_bent_curve_and_keeps_a_nearby_one():
    """frc.branches._merge: points of another continuation on the same circle, sampled 30
    degrees apart (chord sag 0.034 of the radius, twelve times the duplicate tolerance), are
    on the branch; points on a circle 2 % larger are not."""
    from types import SimpleNamespace
    import hbgear.frc.branches as frc
    def arc(radius, phis):        # (x, p) on a circle, unit tangents in the direction of phi
        return (radius * np.cos(phis)[:, None], radius * np.sin(phis),
                np.column_stack([-np.sin(phis), np.cos(phis)]))
    x, p, t = arc(1.0, np.radians(np.arange(0, 181, 30)))
    up = SimpleNamespace(x=x, p=p, tangent=t, scale=np.ones(1))
    for radius, on in ((1.0, True), (1.02, False)):
        xd, pd, td = arc(radius, np.radians(np.arange(10, 171, 20)))
        keep = frc._merge(up, SimpleNamespace(x=xd, p=pd, tangent=td, scale=np.ones(1)), 2.0)
        assert (keep is None) if on else (keep is not None and keep.all())
    # the chords alone (no tangents) would keep the points in the middle of each chord
    flat = SimpleNamespace(x=x, p=p, tangent=None, scale=np.ones(1))
    xd, pd, td = arc(1.0, np.radians(np.arange(15, 170, 30)))
    assert frc._merge(flat, SimpleNamespace(x=xd, p=pd, tangent=td, scale=np.ones(1)), 2.0).all()


def test_a_gap_is_resolved_only_when_the_seeded_branch_joins_the_stopped_ones():
    """frc.branches._joined: a branch stopped by max steps leaves an arc that continues it;
    a branch seeded in the gap accounts for it only if it passes through the stop point."""
    from hbgear.frc.branches import _joined

    def line(c):
        return lambda x, p: (x - p - c, np.eye(1), -np.ones(1))
    stopped = continuation(line(0.0), [0.0], 0.0, 1.0, options=ContinuationOptions(max_steps=3))
    assert stopped.stop_reason == "max steps"
    same = continuation(line(0.0), [0.5], 0.5, 0.0)
    other = continuation(line(0.3), [0.8], 0.5, 0.0)
    runs = [(stopped, 0.0, 1.0)]
    assert _joined(runs, [same])
    assert not _joined(runs, [other])
    assert not _joined(runs, [])
    assert _joined([(None, 1.0, 0.0)], [continuation(line(0.0), [0.5], 0.5, 1.0)])  # reaches 1.0
    assert not _joined([(None, 1.0, 0.0)], [other])


# --------------------------------------------------------------------------- memory estimate
@pytest.mark.parametrize("harmonics", [100000, 5000])
def test_harmonics_too_large_for_memory_are_refused_up_front(harmonics):
    import time
    from hbgear import frequency_response, preset
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=rf"harmonics={harmonics} asks for about [\d.]+ [GT]iB"):
        frequency_response(preset("miter7"), (1.2, 1.3), harmonics=harmonics)
    assert time.perf_counter() - t0 < 30          # refused before any array is built


def test_samples_and_the_limit_itself(monkeypatch):
    from hbgear import frequency_response, preset
    from hbgear._memory import MEMORY_LIMIT_ENV, memory_limit
    from hbgear.hb import HBProblem
    with pytest.raises(ValueError, match=r"samples=1000000000 asks for about"):
        frequency_response(preset("miter7"), (1.2, 1.3), harmonics=10, samples=10**9)
    with pytest.raises(ValueError, match=r"harmonics=100000 asks for"):
        HBProblem(preset("miter7"), harmonics=100000, condense=True)
    assert memory_limit() > 0
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "1M")            # a tiny budget refuses a usual size
    assert memory_limit() == 1024 ** 2
    with pytest.raises(ValueError, match=r"harmonics=15 asks for .* 1 MiB"):
        frequency_response(preset("miter7"), (1.2, 1.3), harmonics=15)
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "lots")
    with pytest.raises(ValueError, match=MEMORY_LIMIT_ENV):
        memory_limit()


def test_time_domain_and_map_sizes_are_checked_too():
    import numpy as np
    from hbgear import MapOptions, preset, simulate, state_map
    with pytest.raises(ValueError, match=r"periods=1000000 asks for about"):
        simulate(preset("miter7"), 1.5, periods=10**6, samples_per_period=10**4)
    with pytest.raises(ValueError, match=r"samples_per_period=100000000 asks for about"):
        simulate(preset("miter7"), 1.5, periods=10, samples_per_period=10**8)
    with pytest.raises(ValueError, match=r"harmonics=20000 asks for about"):
        state_map(preset("miter7"), x=("omega", np.linspace(1.2, 1.3, 3)), y=("alpha", [0.1, 0.2]),
                  method="harmonic_balance", options=MapOptions(harmonics=20000))
