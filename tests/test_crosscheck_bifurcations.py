"""The gear's bifurcation points by two methods each.

The shooting continuation (:func:`hbgear.continue_orbit`: Newton on the period map, Floquet
multipliers of the monodromy) places the folds, period doublings, Neimark-Sacker points
and grazings of the period-1 branch of the 7-DOF miter gear.  They are checked here

* against the harmonic balance (:func:`hbgear.frequency_response`, AFT with 25
  harmonics, Hill's matrix on all of them, stability changes bisected to 1e-5): a
  frequency-domain solution whose folds are turning points of the algebraic
  continuation and whose PD/NS points are eigenvalue crossings of Hill's matrix.  It
  shares the model with the shooting and nothing else (no time integration, no
  monodromy);
* against brute-force sweeps (:func:`hbgear.sweep`, plain time integration with period
  detection on the Poincaré section): the attractor jumps at a fold, its section
  splits in two at a PD, its minimum crosses ``b`` at a grazing.  Nothing is solved
  for: no Newton, no multipliers, no continuation.

The constants of ``tests/test_bifurcations.py`` are regression values backed by these
comparisons.
"""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from hbgear import FRCOptions, continue_orbit, frequency_response, sweep
from hbgear.model import preset
from hbgear.timedomain import SweepOptions

# HB with 25 harmonics (full Hill matrix, stability changes bisected to 1e-5) against
# shooting, measured: worst 1.7e-5 (the grazing at alpha = 0.1, where the truncated
# series' minimum is 2e-5 off), folds 1.6e-5, PD 2.3e-6, NS 2.1e-6.
HB_SHOOTING_TOL = 5e-5
HB_HARMONICS = 25
# brute-force sweeps: a grid of 1e-3 in Omega; near a PD or a fold the transient decays
# slowly, so the period or the jump may show one step early or late
SWEEP_STEP = 1e-3
SWEEP_TOL = 1e-3     # measured: 5e-4 at worst
PD_STEP = 5e-4

# which special points each alpha has on [1.2, 1.7] (shooting kinds; a fold is an "sn"
# whose multiplier +1 comes with a turning point)
EXPECTED = {0.1: ["grazing", "fold", "fold"],
            0.2: ["pd", "pd", "grazing", "fold", "fold"],
            0.4: ["pd", "grazing", "fold", "fold", "ns", "grazing"]}


def _shooting_points(alpha):
    br = continue_orbit(preset("miter7", alpha=alpha), 1.2, 1.7, period=1)
    out = []
    for sp in br.special_points:
        kind = "fold" if sp.kind == "sn" and sp.data.get("fold") else sp.kind
        out.append((kind, float(sp.p), sp))
    return br, out


def _hb_points(alpha):
    frc = frequency_response(preset("miter7", alpha=alpha), (1.2, 1.7), method="aft",
                             harmonics=HB_HARMONICS,
                             options=FRCOptions(hill_harmonics=None, locate_stability=1e-5))
    assert frc.success
    return frc, [(sp.kind, float(sp.p)) for sp in frc.special_points]


@pytest.fixture(scope="module", params=sorted(EXPECTED))
def both(request):
    alpha = request.param
    return alpha, _shooting_points(alpha), _hb_points(alpha)


@pytest.mark.slow
def test_shooting_and_harmonic_balance_place_the_same_bifurcations(both):
    """Every fold, PD, grazing and stability-changing NS of the shooting branch has an HB
    counterpart of the same kind within HB_SHOOTING_TOL, and every HB one a shooting one.

    Independent: the HB side solves the balance of 25 harmonics by continuation in the
    frequency domain and reads stability off Hill's matrix; no orbit is integrated."""
    alpha, (br, shoot), (frc, hb) = both
    kinds = [k for k, p, sp in shoot if not (k == "ns" and _ns_keeps_stability(br, sp))]
    assert sorted(kinds) == sorted(EXPECTED[alpha]), (alpha, shoot)
    hb_main = [(k, p) for k, p in hb if k != "sn"]
    # HB's "sn" marks a stability change by Hill next to a fold (the same event seen through
    # the multipliers); it must lie near one of the folds
    for k, p in hb:
        if k == "sn":
            assert min(abs(p - q) for kk, q in hb if kk == "fold") < 1e-3, (alpha, p, hb)
    worst = 0.0
    for kind, p, sp in shoot:
        if kind == "ns" and _ns_keeps_stability(br, sp):
            continue
        d = min((abs(p - q) for k, q in hb_main if k == kind), default=math.inf)
        print(f"alpha {alpha}: shooting {kind} {p:.7f}, HB {kind} off by {d:.1e}")
        assert d < HB_SHOOTING_TOL, (alpha, kind, p, hb)
        worst = max(worst, d)
    for kind, q in hb_main:
        d = min((abs(p - q) for k, p, _ in shoot if k == kind), default=math.inf)
        assert d < HB_SHOOTING_TOL, (alpha, kind, q, shoot)
    print(f"alpha {alpha}: worst shooting-HB distance {worst:.1e}")


def _ns_keeps_stability(br, sp):
    """An NS on a branch already unstable (a complex pair leaving the circle next to a real
    multiplier outside it) changes no stability, so the HB's stability test cannot see it."""
    i = sp.index
    return not (br.stable[max(i - 1, 0)] or br.stable[min(i + 1, br.stable.size - 1)])


def _jump(points):
    """Index of the largest change of lam_max between consecutive sweep points."""
    lm = np.array([p.lam_max for p in points])
    k = int(np.argmax(np.abs(np.diff(lm))))
    return k, abs(lm[k + 1] - lm[k])


@pytest.mark.slow
@pytest.mark.parametrize("alpha", [0.1, 0.2, 0.4])
def test_sweeps_jump_at_the_shooting_folds(alpha):
    """The hysteresis loop of a brute-force sweep: up from the non-resonant branch, the
    attractor jumps where its branch folds (the right fold); down from the resonant
    branch it jumps at the left fold.  Both jumps lie within SWEEP_TOL of the shooting
    folds.

    Independent: plain time integration from the previous frequency's end state; the
    jump is read from lam_max, nothing is solved for."""
    _, shoot = _shooting_points(alpha)
    folds = sorted(p for k, p, _ in shoot if k == "fold")
    assert len(folds) == 2
    left, right = folds
    g = preset("miter7", alpha=alpha)
    lo, hi = left - 0.012, right + 0.006
    up_grid = np.arange(lo, hi, SWEEP_STEP)
    # start well below the left fold, where only the non-resonant orbit exists
    up = sweep(g, up_grid, direction="up").points
    k, size = _jump(up)
    assert size > 0.1, (alpha, size)
    w_up = 0.5 * (up[k].omega + up[k + 1].omega)
    down = sweep(g, up_grid[::-1], direction="down", x0=up[-1].state).points
    k, size = _jump(down)
    assert size > 0.1, (alpha, size)
    w_down = 0.5 * (down[k].omega + down[k + 1].omega)
    print(f"alpha {alpha}: sweep jumps up at {w_up:.4f} (fold {right:.5f}), down at "
          f"{w_down:.4f} (fold {left:.5f})")
    assert abs(w_up - right) < SWEEP_TOL and abs(w_down - left) < SWEEP_TOL


@pytest.mark.slow
@pytest.mark.parametrize("alpha,start,stop", [(0.2, 1.22, 1.232), (0.2, 1.304, 1.292),
                                              (0.4, 1.352, 1.34)])
def test_sweeps_double_their_period_at_the_shooting_pd(alpha, start, stop):
    """Coming from the stable period-1 side, the Poincaré section of a brute-force sweep
    (5e-4 steps, 2000 transient periods at each) turns from one point to two between the
    two sweep points that bracket the shooting's period doubling.

    Independent: the period is the repetition of the sampled section; no monodromy.  (With
    the default 300 transient periods a period-1 orbit whose multiplier is near -1 still
    alternates by ~1e-5 and reads as period 2 a step or two early.)"""
    _, shoot = _shooting_points(alpha)
    pds = [p for k, p, _ in shoot if k == "pd" and min(start, stop) < p < max(start, stop)]
    assert len(pds) == 1
    n = int(round(abs(stop - start) / PD_STEP)) + 1
    pts = sweep(preset("miter7", alpha=alpha), np.linspace(start, stop, n),
                direction="up" if stop > start else "down",
                options=SweepOptions(transient=2000, transient_next=2000)).points
    periods = [p.period for p in pts]
    assert periods[0] == 1, periods
    k = next(i for i, P in enumerate(periods) if P != 1)
    assert periods[k] == 2, periods
    lo, hi = sorted((pts[k - 1].omega, pts[k].omega))
    print(f"alpha {alpha}: sweep period 1 at {pts[k - 1].omega:.4f}, 2 at {pts[k].omega:.4f}; "
          f"shooting PD {pds[0]:.6f}")
    assert lo - 1e-4 <= pds[0] <= hi + 1e-4


@pytest.mark.slow
def test_sweep_minimum_crosses_b_at_the_shooting_grazing():
    """alpha = 0.2: lam_min of the swept attractor on the non-resonant branch, interpolated
    linearly between sweep points 5e-4 apart, reaches b where the shooting's grazing is
    (1.4189598) to 2e-5 (measured 2e-6).

    Independent: lam_min is the located minimum of a plain transient run."""
    _, shoot = _shooting_points(0.2)
    (graze,) = [p for k, p, _ in shoot if k == "grazing"]
    g = preset("miter7", alpha=0.2)
    grid = np.arange(1.405, 1.4215, 5e-4)
    pts = sweep(g, grid, direction="up").points
    # the sweep from the static state lands on the non-resonant branch at 1.405; check it
    # stays there (no jump) over the grid
    assert _jump(pts)[1] < 0.05
    m = np.array([p.lam_min for p in pts]) - g.params.b
    k = np.flatnonzero(np.sign(m[:-1]) != np.sign(m[1:]))
    assert k.size == 1
    k = int(k[0])
    w = grid[k] - m[k] * (grid[k + 1] - grid[k]) / (m[k + 1] - m[k])
    print(f"sweep lam_min = b at {w:.6f}, shooting grazing {graze:.7f}")
    assert abs(w - graze) < 2e-5


# ------------------------------------------------------- the double-well cascade's first PD
def _double_well_monodromy(F, x0, zeta=0.15, gamma=1.0, omega=1.2):
    """Period-1 orbit of q'' + 2 zeta q' - q + gamma q^3 = F cos(omega t) by a Newton
    shooting written here on scipy's solve_ivp, and its monodromy."""
    T = 2 * math.pi / omega

    def rhs(t, y):
        q, v, a, b, c, d = y
        k = -1.0 + 3 * gamma * q * q
        return [v, -2 * zeta * v + q - gamma * q ** 3 + F * math.cos(omega * t),
                c, d, -k * a - 2 * zeta * c, -k * b - 2 * zeta * d]

    x = np.array(x0, dtype=float)
    for _ in range(30):
        sol = solve_ivp(rhs, (0.0, T), [x[0], x[1], 1.0, 0.0, 0.0, 1.0], method="DOP853",
                        rtol=1e-12, atol=1e-13)
        y = sol.y[:, -1]
        M = np.array([[y[2], y[3]], [y[4], y[5]]])
        r = y[:2] - x
        if np.max(np.abs(r)) < 1e-11:
            return x, M
        x = x - np.linalg.solve(M - np.eye(2), r)
    raise RuntimeError("no convergence")


def test_double_well_first_period_doubling_by_an_independent_shooting():
    """The first PD of the double-well cascade (tests/test_bifurcations.py: 0.26558) where
    the trace of the monodromy reaches -(1 + det M), by a two-dimensional Newton shooting
    on scipy's DOP853 and Brent's method: no hbgear code at all."""
    state = {"x": np.array([1.0, 0.0])}
    x, _ = _double_well_monodromy(0.2, state["x"])       # the right-well orbit at F = 0.2
    for F in np.linspace(0.2, 0.25, 6):                   # followed up to the bracket
        x, _ = _double_well_monodromy(F, x)
    state["x"] = x

    def psi(F):
        state["x"], M = _double_well_monodromy(F, state["x"])
        return np.trace(M) + 1 + np.linalg.det(M)

    F_pd = brentq(psi, 0.25, 0.275, xtol=1e-10)
    print(f"double well: PD at F = {F_pd:.7f} (solve_ivp shooting)")
    assert F_pd == pytest.approx(0.26558, abs=5e-6)     # measured 0.2655818
