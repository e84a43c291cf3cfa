"""Tests of hbgear.metrics against closed forms and brute-force references."""
import json

import numpy as np
import pytest
from scipy.optimize import brentq

from hbgear.metrics import (GRAZING_TOL, PeriodicMetrics, crossing_times, dead_zone,
                            impact_state, label, periodic_metrics, periodic_metrics_rows,
                            time_below, time_inside)

B = 1.0
TWO_PI = 2 * np.pi


def cos_orbit(m, a, n=400, phase=0.0):
    """lam = m + a cos(tau + phase) on [0, 2 pi], n samples, endpoint included."""
    tau = np.linspace(0.0, TWO_PI, n)
    return tau, m + a * np.cos(tau + phase), -a * np.sin(tau + phase)


def frac_below(m, a, c):
    """Fraction of one period with m + a cos(tau) < c (closed form).

    cos(tau) < u on (arccos u, 2 pi - arccos u), so the fraction is
    1 - arccos(u)/pi = arccos(-u)/pi with u = (c - m)/a, clipped to [-1, 1].
    """
    return np.arccos(np.clip((m - c) / a, -1.0, 1.0)) / np.pi


def brute_time_below(fun, t0, t1, level, n=200_001):
    """Time with fun < level on [t0, t1]: brentq roots between fine-grid sign changes."""
    t = np.linspace(t0, t1, n)
    g = fun(t) - level
    i = np.flatnonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0)
    roots = [brentq(lambda x: fun(x) - level, t[j], t[j + 1], xtol=1e-15, rtol=1e-15)
             for j in i]
    edges = np.concatenate([[t0], roots, [t1]])
    mids = 0.5 * (edges[:-1] + edges[1:])
    return float(np.sum(np.diff(edges)[fun(mids) < level]))


# ------------------------------------------------------------ duty coefficients
@pytest.mark.parametrize("m, a, state", [(2.0, 0.5, "0"), (1.5, 1.2, "1"),
                                         (0.3, 2.5, "2"), (0.0, 3.0, "2")])
def test_cosine_durations_match_arccos(m, a, state):
    tau, lam, dlam = cos_orbit(m, a)
    res = periodic_metrics(tau, lam, dlam, b=B, f_m=1.0, xi_h=0.0, omega=1.0)
    nmdc = frac_below(m, a, B) - frac_below(m, a, -B)
    bmdc = frac_below(m, a, -B)
    assert res.nmdc == pytest.approx(nmdc, abs=1e-9)
    assert res.bmdc == pytest.approx(bmdc, abs=1e-9)
    assert res.impact_state == state and res.label == f"{state}/1"
    assert res.impact == int(state)


def test_no_impact_durations_are_exactly_zero():
    res = periodic_metrics(*cos_orbit(2.0, 0.5), b=B, f_m=1.0, xi_h=0.1)
    assert res.nmdc == 0.0 and res.bmdc == 0.0


def test_durations_on_nonuniform_shifted_grid():
    rng = np.random.default_rng(0)
    m, a, t0 = 0.3, 2.5, 0.7
    u = np.linspace(0, 1, 400)
    u[1:-1] += rng.uniform(-0.3, 0.3, 398) / 399
    tau = t0 + TWO_PI * u
    lam, dlam = m + a * np.cos(tau), -a * np.sin(tau)
    span = tau[-1] - tau[0]
    assert time_inside(tau, lam, dlam, B) / span == pytest.approx(
        frac_below(m, a, B) - frac_below(m, a, -B), abs=1e-9)
    assert time_below(tau, lam, dlam, -B) / span == pytest.approx(
        frac_below(m, a, -B), abs=1e-9)


def test_crossing_times_match_analytic_roots():
    m, a = 0.3, 2.5
    tau, lam, dlam = cos_orbit(m, a)
    for c in (B, -B):
        r = np.arccos((c - m) / a)
        np.testing.assert_allclose(crossing_times(tau, lam, dlam, c),
                                   [r, TWO_PI - r], atol=1e-9, rtol=0)


def test_double_crossing_inside_one_interval():
    # Hermite cubic on [0, 1]: p(s) = 1 - 2 s + 2 s^2, both ends at 1, minimum 0.5
    tau, lam, dlam = np.array([0.0, 1.0, 2.0]), np.ones(3), np.array([-2.0, 2.0, 2.0])
    r = 0.5 + np.array([-1, 1]) * np.sqrt(2) / 4  # roots of 2 s^2 - 2 s + 1/4
    np.testing.assert_allclose(crossing_times(tau, lam, dlam, 0.75), r, atol=1e-14)
    assert time_below(tau, lam, dlam, 0.75) == pytest.approx(r[1] - r[0], abs=1e-14)


@pytest.mark.parametrize("m, a, c, state", [(0.5, 1.5, 1.0, "1"), (0.1, 2.0, 1.0, "2")])
def test_period_two_durations_vs_brentq(m, a, c, state):
    fun = lambda t: m + a * np.cos(t / 2) + c * np.cos(t)  # noqa: E731
    tau = np.linspace(0.0, 2 * TWO_PI, 800)
    dlam = -a / 2 * np.sin(tau / 2) - c * np.sin(tau)
    res = periodic_metrics(tau, fun(tau), dlam, b=B, f_m=1.0, xi_h=0.0,
                           period=2, omega=1.0)
    span = 2 * TWO_PI
    below_p = brute_time_below(fun, 0.0, span, B)
    below_m = brute_time_below(fun, 0.0, span, -B)
    assert res.nmdc == pytest.approx((below_p - below_m) / span, abs=1e-9)
    assert res.bmdc == pytest.approx(below_m / span, abs=1e-9)
    assert res.label == f"{state}/2" and res.period == 2


# ---------------------------------------------------------------- extremes
def test_extremes_refined_on_fine_nonaligned_grid():
    m, a, n = 0.4, 1.3, 1001
    tau, lam, dlam = cos_orbit(m, a, n=n, phase=0.5 * TWO_PI / (n - 1))  # extrema mid-interval
    assert abs(lam.min() - (m - a)) > 1e-6  # sample extremes alone would fail
    res = periodic_metrics(tau, lam, dlam, b=B, f_m=1.0, xi_h=0.0)
    assert res.lam_min == pytest.approx(m - a, abs=1e-10)
    assert res.lam_max == pytest.approx(m + a, abs=1e-10)


def test_extremes_refined_on_coarse_grid_within_hermite_bound():
    # N = 37 cannot reach 1e-10 with a cubic: its error at mid-interval is
    # h^4/384 * |lam''''| = 2.4e-6 a; the sample extremes are off by ~a h^2/8.
    m, a, n = 0.4, 1.3, 37
    tau, lam, dlam = cos_orbit(m, a, n=n, phase=0.5 * TWO_PI / (n - 1))  # worst case
    h = TWO_PI / (n - 1)
    bound = 1.01 * a * h**4 / 384
    res = periodic_metrics(tau, lam, dlam, b=B, f_m=1.0, xi_h=0.0)
    assert abs(res.lam_min - (m - a)) <= bound
    assert abs(res.lam_max - (m + a)) <= bound
    assert abs(lam.min() - (m - a)) > 100 * bound


# ---------------------------------------------------------------- dlc
@pytest.mark.parametrize("m, a, xi_h, f_m", [(1.5, 1.2, 0.05, 0.8), (0.0, 3.0, 0.1, 1.0),
                                             (-0.2, 1.5, 0.4, 1.3),
                                             (-0.5, 3.0, 0.05, 1.0)])
@pytest.mark.parametrize("warp", [0.0, 0.3])
def test_dlc_vs_fine_grid(m, a, xi_h, f_m, warp):
    # uniform samples (the stencils' interpolant from the inverse of one Vandermonde
    # matrix) and samples warped by up to 0.3 of a step (each stencil solved on its own)
    alpha, ph = 0.3, 0.4
    lam_f = lambda t: m + a * np.cos(t + ph) + 0.2 * np.sin(2 * t)  # noqa: E731
    dlam_f = lambda t: -a * np.sin(t + ph) + 0.4 * np.cos(2 * t)  # noqa: E731
    load = lambda t: np.abs((1 + alpha * np.cos(t)) * dead_zone(lam_f(t), B)  # noqa: E731
                            + 2 * xi_h * dlam_f(t)) / f_m
    fine = np.linspace(0.0, TWO_PI, 1_000_001)
    ref = load(fine).max()
    tau = np.linspace(0.0, TWO_PI, 400)
    tau = tau + warp * (tau[1] - tau[0]) * np.sin(3 * tau)
    res = periodic_metrics(tau, lam_f(tau), dlam_f(tau), b=B, f_m=f_m, xi_h=xi_h,
                           k=1 + alpha * np.cos(tau), omega=1.0)
    assert res.dlc == pytest.approx(ref, rel=1e-7)
    assert abs(load(tau).max() - ref) > 1e-7 * ref  # the sample max alone would fail


def test_dlc_scalar_and_default_stiffness():
    tau, lam, dlam = cos_orbit(0.0, 3.0)
    r1 = periodic_metrics(tau, lam, dlam, b=B, f_m=1.0, xi_h=0.0)
    r2 = periodic_metrics(tau, lam, dlam, b=B, f_m=1.0, xi_h=0.0, k=2.0)
    assert r1.dlc == pytest.approx(2.0, rel=1e-10)  # max |lam - b| = 3 - 1
    assert r2.dlc == pytest.approx(4.0, rel=1e-10)


def test_the_compiled_dlc_is_the_numpy_form_to_rounding():
    # random multi-harmonic orbits through the backlash (kinks of the load in the stencils),
    # uniform and warped samples (the Vandermonde solve), scalar and varying stiffness, a
    # free flight (zero load) and coarse sampling
    from hbgear.metrics import load as L
    kernel = L._kernel()
    if kernel is None:
        pytest.skip("the numba backend is not in use")
    rng = np.random.default_rng(5)
    worst, solved = 0.0, 0
    for trial in range(600):
        N = int(rng.choice([9, 17, 64, 257]))
        u = np.linspace(0.0, 1.0, N)
        warp = 0.05 * np.sin(TWO_PI * u) / TWO_PI if trial % 3 == 1 else 0.0
        tau = rng.uniform(1.0, 10.0) * (u + warp)
        t = TWO_PI * u
        lam = rng.normal() + rng.uniform(0.2, 3.0) * sum(
            rng.normal() * np.cos(h * t + rng.uniform(0.0, TWO_PI)) for h in range(1, 6))
        lam[-1] = lam[0]
        dlam = np.gradient(lam, tau)
        dlam[-1] = dlam[0]
        k = 1.0 + 0.2 * np.cos(t) if trial % 2 else 1.5
        b, xi_h = rng.uniform(0.01, 1.5), rng.uniform(0.0, 0.1)
        numpy_form = L._refined_max(tau, *L._load_samples(lam, dlam, k, b, xi_h))
        kk = np.full(N, float(k)) if np.ndim(k) == 0 else k
        compiled = kernel(tau, lam, dlam, kk, b, xi_h, L._UNIFORM_INVERSE[2],
                          L._UNIFORM_INVERSE[1])
        worst = max(worst, abs(compiled - numpy_form) / numpy_form)
        solved += trial % 3 == 1
    assert worst < 1e-14 and solved > 100
    tau = np.linspace(0.0, 5.0, 257)
    flat = np.full(257, 0.1)
    assert kernel(tau, flat, 0 * flat, 1 + flat, 1.0, 0.05, L._UNIFORM_INVERSE[2],
                  L._UNIFORM_INVERSE[1]) == 0.0
    # and the metrics use it where the backend is compiled
    from hbgear import _backend
    _backend.compile_now()
    orbit = cos_orbit(0.0, 3.0)
    assert L._dlc(*orbit, 1.0, B, 0.0, 1.0) == pytest.approx(2.0, rel=1e-10)


def test_dead_zone():
    np.testing.assert_array_equal(dead_zone([-3.0, -1.0, 0.2, 1.0, 2.5], 1.0),
                                  [-2.0, 0.0, 0.0, 0.0, 1.5])


# ---------------------------------------------------------------- states and labels
@pytest.mark.parametrize("lam_min, tol, state", [
    (1.0, 0.0, "0*"), (-1.0, 0.0, "1*"), (1.0 + 1e-12, 0.0, "0"), (1.0 - 1e-12, 0.0, "1"),
    (-1.0 + 1e-12, 0.0, "1"), (-1.0 - 1e-12, 0.0, "2"),
    (1.0 + 0.9e-3, GRAZING_TOL, "0*"), (1.0 - 0.9e-3, GRAZING_TOL, "0*"),
    (1.0 + 1.1e-3, GRAZING_TOL, "0"), (1.0 - 1.1e-3, GRAZING_TOL, "1"),
    (-1.0 + 0.9e-3, GRAZING_TOL, "1*"), (-1.0 - 0.9e-3, GRAZING_TOL, "1*"),
    (-1.0 + 1.1e-3, GRAZING_TOL, "1"), (-1.0 - 1.1e-3, GRAZING_TOL, "2"),
    (2.0, GRAZING_TOL, "0"), (0.0, GRAZING_TOL, "1"), (-5.0, GRAZING_TOL, "2")])
def test_impact_state(lam_min, tol, state):
    assert impact_state(lam_min, 1.0, grazing_tol=tol) == state


def test_grazing_tol_is_relative_to_b():
    assert impact_state(2.0 * (1 + 0.9e-3), 2.0) == "0*"
    assert impact_state(2.0 + 1.1e-3 * 2.0, 2.0) == "0"
    assert impact_state(1.0 + 0.04, 1.0, grazing_tol=0.05) == "0*"


def test_labels():
    assert label("1", 1) == "1/1" and label("0*", 1) == "0*/1" and label("2", 3) == "2/3"


def test_grazing_orbit_and_to_dict():
    tau, lam, dlam = cos_orbit(2.0, 1.0 + 1e-5, phase=0.3)  # lam_min = b - 1e-5
    res = periodic_metrics(tau, lam, dlam, b=B, f_m=1.0, xi_h=0.01)
    assert res.label == "0*/1" and res.impact == 0 and res.nmdc > 0
    d = res.to_dict()
    assert json.loads(json.dumps(d)) == d
    assert all(type(v) in (int, float, str) for k, v in d.items() if k != "meshes")
    assert d["meshes"] == [{k: d[k] for k in ("lam_min", "lam_max", "impact_state", "nmdc",
                                              "bmdc", "dlc")}]
    assert isinstance(res, PeriodicMetrics)


# ---------------------------------------------------------------- validation
def _call(**over):
    tau, lam, dlam = cos_orbit(0.0, 3.0, n=20)
    kw = dict(tau=tau, lam=lam, dlam=dlam, b=B, f_m=1.0, xi_h=0.1)
    kw.update(over)
    return periodic_metrics(kw.pop("tau"), kw.pop("lam"), kw.pop("dlam"), **kw)


@pytest.mark.parametrize("over, name", [
    (dict(b=-0.2), "b"), (dict(b=0.0), "b"), (dict(b=np.inf), "b"), (dict(b=np.nan), "b"),
    (dict(f_m=0.0), "f_m"), (dict(xi_h=-0.1), "xi_h"), (dict(xi_h=np.nan), "xi_h"),
    (dict(period=0), "period"), (dict(period=1.5), "period"), (dict(period=True), "period"),
    (dict(omega=2.0), "omega"), (dict(omega=-1.0), "omega"),
    (dict(grazing_tol=-1e-3), "grazing_tol"), (dict(grazing_tol=1.0), "grazing_tol"),
    (dict(tau=np.linspace(0, 1, 2), lam=[0, 1], dlam=[0, 1]), "tau"),
    (dict(tau=np.zeros((4, 5))), "tau"),
    (dict(tau=np.r_[0.0, 0.0, np.linspace(1, 2, 18)]), "tau"),
    (dict(tau=np.r_[np.nan, np.linspace(1, 2, 19)]), "tau"),
    (dict(lam=np.zeros(19)), "lam"), (dict(lam=np.r_[np.inf, np.zeros(19)]), "lam"),
    (dict(dlam=np.zeros(21)), "dlam"), (dict(dlam=np.r_[np.nan, np.zeros(19)]), "dlam"),
    (dict(k=np.ones(3)), "k"), (dict(k=np.r_[np.nan, np.ones(19)]), "k"),
    (dict(k=np.inf), "k")])
def test_periodic_metrics_errors(over, name):
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        _call(**over)


def test_function_level_errors():
    tau, lam, dlam = cos_orbit(0.0, 3.0, n=20)
    with pytest.raises(ValueError, match="level"):
        crossing_times(tau, lam, dlam, np.nan)
    with pytest.raises(ValueError, match="level"):
        time_below(tau, lam, dlam, np.inf)
    with pytest.raises(ValueError, match=r"\bb\b"):
        time_inside(tau, lam, dlam, -1.0)
    with pytest.raises(ValueError, match=r"\bb\b"):
        dead_zone(lam, 0.0)
    with pytest.raises(ValueError, match=r"\bb\b"):
        impact_state(0.0, -0.2)
    with pytest.raises(ValueError, match="lam_min"):
        impact_state(np.nan, 1.0)
    with pytest.raises(ValueError, match="grazing_tol"):
        impact_state(0.0, 1.0, grazing_tol=2.0)
    with pytest.raises(ValueError, match="impact_state"):
        label("3", 1)
    with pytest.raises(ValueError, match="period"):
        label("1", 0)


def test_stencil_polynomial_maximum_equals_the_eigenvalue_roots():
    # the DLC peak refinement: stationary points by scalar Newton + deflation (with an
    # eigenvalue fallback) against numpy's companion-matrix roots, on random quartics
    from hbgear.metrics.load import _polynomial_max
    rng = np.random.default_rng(7)
    for deg in (2, 4):
        for _ in range(3000):
            coef = rng.standard_normal(deg + 1)
            r = np.roots(np.polyder(coef))
            r = r[np.abs(r.imag) < 1e-12].real
            r = r[(r > -0.5) & (r < 0.5)]
            ref = max(np.polyval(coef, r)) if r.size else -np.inf
            got = _polynomial_max(coef.tolist(), -0.5, 0.5)
            assert (got == ref == -np.inf) or abs(got - ref) < 1e-10


def test_periodic_metrics_rows_equal_each_rows_periodic_metrics():
    """The batched form (an FRC's per-mesh records) gives every row's metrics exactly as
    periodic_metrics does for that row: orbits in contact, losing it, on the back flank,
    with a stiffness modulation, with and without given extremes."""
    rng = np.random.default_rng(5)
    N, b = 257, 0.5
    theta = 2 * np.pi * np.arange(N) / (N - 1)
    rows = []
    for mean, amp in [(1.2, 0.3), (0.9, 0.6), (0.2, 1.1), (0.0, 0.2), (1.0, 0.5)]:
        ph = rng.uniform(0, 2 * np.pi, 3)
        lam = mean + amp * (np.cos(theta + ph[0]) + 0.3 * np.cos(3 * theta + ph[1]))
        dlam = amp * (-np.sin(theta + ph[0]) - 0.9 * np.sin(3 * theta + ph[1]))
        rows.append((lam, dlam))
    lam = np.array([r[0] for r in rows])
    dlam = np.array([r[1] for r in rows])
    tau = np.tile(theta, (len(rows), 1)) * np.linspace(1.0, 2.0, len(rows))[:, None]
    k = 1.0 + 0.2 * np.cos(2 * tau)
    ext = np.column_stack([lam.min(axis=1), lam.max(axis=1)])
    for kk, given in [(k, ext), (None, None), (2.0, ext)]:
        got = periodic_metrics_rows(tau, lam, dlam, b=b, f_m=1.0, xi_h=0.05, k=kk,
                                    extremes=given)
        for r in range(len(rows)):
            one = periodic_metrics(tau[r], lam[r], dlam[r], b=b, f_m=1.0, xi_h=0.05,
                                   k=kk[r] if isinstance(kk, np.ndarray) else kk,
                                   extremes=None if given is None else given[r])
            assert got[r] == one
    states = {m.impact_state for m in got}
    assert {"0", "1", "2"} <= states                 # every regime was exercised
    with pytest.raises(ValueError, match="tau"):
        periodic_metrics_rows(tau[:, ::-1], lam, dlam, b=b, f_m=1.0, xi_h=0.05)
    with pytest.raises(ValueError, match="extremes"):
        periodic_metrics_rows(tau, lam, dlam, b=b, f_m=1.0, xi_h=0.05, extremes=ext[:2])
    with pytest.raises(ValueError, match="lam"):
        periodic_metrics_rows(tau, lam[:, :-1], dlam, b=b, f_m=1.0, xi_h=0.05)
