"""Bifurcation loci (hbgear.loci): known transition curves, a closed form, two methods
on one locus, and the error paths."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from hbgear.continuation import SpecialPoint
from hbgear.loci import LocusError, LocusOptions, bifurcation_curve
from hbgear.model import preset
from hbgear.model.testbeds import DuffingParams, MathieuParams, duffing, mathieu


# --------------------------------------------------------------------------- Mathieu
# x'' + (delta + eps cos(Omega t)) x = 0 is, in tau = Omega t,
# x'' + (d + e cos tau) x = 0 with d = delta / Omega^2, e = eps / Omega^2, the form of
# the classical expansions of the transition curves (R. H. Rand, "Lecture Notes on
# Nonlinear Vibrations", Cornell, ch. 4; Nayfeh & Mook 1979, "Nonlinear Oscillations",
# section 5.2.1, in the normalization x'' + (d + e cos tau) x = 0):
#   period 2 pi / Omega doubled (multiplier -1): d = 1/4 +- e/2 - e^2/8 -+ e^3/32 + O(e^4)
#   period 2 pi / Omega (multiplier +1):        d = 1 - e^2/12 + 5 e^4/3456 + O(e^6),
#                                               d = 1 + 5 e^2/12 - 763 e^4/3456 + O(e^6)

def _scaled(r, delta):
    return delta / r.omega ** 2, r.value / r.omega ** 2


def _trace(delta, eps, omega):
    """tr M of the Mathieu equation by scipy's solve_ivp (an independent integrator)."""
    T = 2 * np.pi / omega

    def f(t, y):
        x, v, x2, v2 = y
        k = delta + eps * np.cos(omega * t)
        return [v, -k * x, v2, -k * x2]

    y = solve_ivp(f, (0, T), [1, 0, 0, 1], method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
    return y[0] + y[3]


def _floquet_scan(delta, eps, omega, target, half=0.01, n=21):
    """Omega where tr M = target (2: multiplier +1, -2: multiplier -1), from a fine scan
    around ``omega`` and Brent's method on the sign change nearest it."""
    ws = np.linspace(omega - half, omega + half, n)
    fs = np.array([_trace(delta, eps, w) - target for w in ws])
    k = [i for i in range(n - 1) if fs[i] * fs[i + 1] < 0]
    assert k, "no transition in the scan"
    i = min(k, key=lambda i: abs(ws[i] - omega))
    return brentq(lambda w: _trace(delta, eps, w) - target, ws[i], ws[i + 1], xtol=1e-12)


def test_mathieu_pd_locus_first_tongue():
    delta = 0.25
    m = mathieu(MathieuParams(delta=delta, eps=0.1))
    for start, sign in (((1.09, 0.1), -1.0), ((0.9, 0.1), 1.0)):
        r = bifurcation_curve(m, start, second=("eps", (0.02, 0.4)), kind="pd")
        assert r.success and len(r) > 5
        assert r.value[0] == pytest.approx(0.02) and r.value[-1] == pytest.approx(0.4)
        d, e = _scaled(r, delta)
        expansion = 0.25 + sign * e / 2 - e ** 2 / 8 - sign * e ** 3 / 32
        assert np.all(np.abs(d - expansion) <= e ** 4 / 50 + 1e-9), np.max(np.abs(d - expansion))
        assert not r.state.any()               # the trivial orbit
        for k in (0, len(r) // 2, len(r) - 1):   # an independent Floquet computation
            w = _floquet_scan(delta, r.value[k], r.omega[k], -2.0)
            assert w == pytest.approx(r.omega[k], abs=1e-7)
        # harmonic balance: the odd block of the doubled balance, H = 8
        h = bifurcation_curve(m, start, second=("eps", (0.02, 0.4)), kind="pd", method="hb",
                              harmonics=8)
        d, e = _scaled(h, delta)
        expansion = 0.25 + sign * e / 2 - e ** 2 / 8 - sign * e ** 3 / 32
        assert np.all(np.abs(d - expansion) <= e ** 4 / 50 + 1e-9), np.max(np.abs(d - expansion))


def test_mathieu_fold_locus_second_tongue():
    delta = 1.0
    m = mathieu(MathieuParams(delta=delta, eps=0.3))
    seen = set()
    for start in ((1.004, 0.3), (0.98, 0.3)):
        r = bifurcation_curve(m, start, second=("eps", (0.1, 0.5)), kind="fold")
        assert r.success
        d, e = _scaled(r, delta)
        lower = 1 - e ** 2 / 12 + 5 * e ** 4 / 3456
        upper = 1 + 5 * e ** 2 / 12 - 763 * e ** 4 / 3456
        err = np.minimum(np.abs(d - lower), np.abs(d - upper))
        assert np.all(err <= e ** 6), np.max(err / e ** 6)
        seen.add(bool(np.all(np.abs(d - lower) < np.abs(d - upper))))
        k = len(r) // 2
        assert _floquet_scan(delta, r.value[k], r.omega[k], 2.0, half=0.004) == \
            pytest.approx(r.omega[k], abs=1e-7)
    assert seen == {True, False}                  # both transition curves


# --------------------------------------------------------------------------- Duffing
def _duffing_fold(a, zeta, gamma):
    """The folds of the describing-function amplitude equation of
    q'' + 2 zeta q' + q + gamma q^3 = F cos(Omega t), q = a cos(Omega t - phi):

        F^2 = a^2 [(kappa - Omega^2)^2 + (2 zeta Omega)^2],  kappa = 1 + 3 gamma a^2 / 4.

    A fold in Omega at fixed F is dF^2/da = 0 at fixed Omega:
    u^2 + (c - 4 zeta^2) u + 4 zeta^2 kappa = 0 with u = kappa - Omega^2, c = 3 gamma a^2 / 2.
    Returns the two ``(Omega, F)`` of amplitude ``a`` (empty past the cusp)."""
    kappa, c = 1 + 0.75 * gamma * a * a, 1.5 * gamma * a * a
    disc = (c - 4 * zeta ** 2) ** 2 - 16 * zeta ** 2 * kappa
    if disc < -1e-12:
        return []
    us = [(-(c - 4 * zeta ** 2) + s * np.sqrt(max(disc, 0.0))) / 2 for s in (1, -1)]
    return [(np.sqrt(kappa - u), a * np.sqrt(u * u + 4 * zeta ** 2 * (kappa - u))) for u in us]


def _duffing_cusp(zeta, gamma):
    """``(Omega, F)`` of the cusp: the least F at which the closed form has a fold (below
    it the response has no hysteresis), minimised over the amplitude on both fold curves."""
    from scipy.optimize import minimize_scalar

    best = (np.inf, None)
    for k in (0, 1):
        def F(a):
            cf = _duffing_fold(a, zeta, gamma)
            return cf[k][1] if cf else np.inf
        grid = np.linspace(0.3, 3.0, 2701)
        a0 = grid[int(np.argmin([F(a) for a in grid]))]
        res = minimize_scalar(F, bounds=(a0 - 2e-3, a0 + 2e-3), method="bounded",
                              options={"xatol": 1e-10})
        if res.fun < best[0]:
            best = (res.fun, _duffing_fold(res.x, zeta, gamma)[k][0])
    return best[1], best[0]


def test_duffing_df_fold_locus_closed_form():
    p = DuffingParams()
    m = duffing(p)
    r = bifurcation_curve(m, (1.1, p.F), second=("F", (0.01, 0.5)), kind="fold", method="hb",
                          harmonics=1)
    assert r.success
    for w, F, X in zip(r.omega, r.value, r.state):
        a = np.hypot(X[1], X[2])
        cf = _duffing_fold(a, p.zeta, p.gamma)
        assert cf, f"no fold of amplitude {a} in the closed form"
        err = min(abs(w - wc) + abs(F - Fc) for wc, Fc in cf)
        assert err < 1e-6
    cusps = [sp for sp in r.special_points if sp.kind == "cusp"]
    assert len(cusps) == 1
    wc, Fc = _duffing_cusp(p.zeta, p.gamma)
    assert cusps[0].p == pytest.approx(Fc, rel=2e-3)
    assert cusps[0].data["omega"] == pytest.approx(wc, rel=1e-3)
    # both fold curves end at F = 0.5: the curve runs through the cusp
    assert r.value[0] == pytest.approx(0.5) and r.value[-1] == pytest.approx(0.5)


# --------------------------------------------------------------------------- the gear
def test_gear_fold_locus_by_shooting():
    m = preset("cpnf")
    r = bifurcation_curve(m, (1.42, 0.1), second=("alpha", (0.05, 0.55)), kind="fold")
    assert r.success and r.value[0] == pytest.approx(0.05) and r.value[-1] == pytest.approx(0.55)
    # the start lies on the fold the continuation of the branch located at alpha = 0.1
    from hbgear import continue_orbit
    br = continue_orbit(m.replace(alpha=0.3), 1.5, 1.38, throw=False)
    folds = [sp.p for sp in br.special_points if sp.kind == "sn"]
    w = np.interp(0.3, r.value, r.omega)
    assert min(abs(f - w) for f in folds) < 1e-4
    mu = r.multipliers[len(r) // 2]
    assert np.min(np.abs(mu - 1.0)) < 1e-5          # a multiplier at +1 along the curve
    assert [sp.kind for sp in r.special_points].count("end") == 2


def test_gear_ns_locus_against_independent_orbits():
    """At points of the NS curve, periodic_orbit (Newton from the curve's state, its own
    monodromy) has a complex pair on the unit circle at the curve's angle."""
    from hbgear import periodic_orbit

    m = preset("cpnf")
    r = bifurcation_curve(m, (1.46, 0.45), second=("alpha", (0.05, 0.55)), kind="ns")
    assert r.success and len(r) > 10
    assert "turn" in [sp.kind for sp in r.special_points]      # the curve turns in alpha
    for k in range(0, len(r), 4):
        o = periodic_orbit(m.replace(alpha=float(r.value[k])), float(r.omega[k]), 1,
                           guess=r.state[k])
        z = np.exp(1j * r.extra[k, 0])
        j = int(np.argmin(np.abs(o.multipliers - z)))
        assert abs(o.multipliers[j] - z) < 1e-6
        assert abs(o.multipliers[j].imag) > 0.1


def test_start_from_special_points_of_branches():
    """A special point of an orbit branch (shooting) or of an FRC (HB) starts the same curve
    as the ``(Omega, value)`` pair near it."""
    from hbgear import continue_orbit, frequency_response

    m = preset("cpnf").replace(alpha=0.1)
    second = ("alpha", (0.05, 0.2))
    pair = bifurcation_curve(m, (1.42, 0.1), second=second, kind="fold")
    br = continue_orbit(m, 1.6, 1.3, throw=False)
    (sp,) = [s for s in br.special_points if s.kind == "sn" and s.p > 1.4]
    r = bifurcation_curve(m, sp, second=second, kind="fold")
    assert r.omega[0] == pytest.approx(pair.omega[0], abs=1e-8)
    assert r.omega[-1] == pytest.approx(pair.omega[-1], abs=1e-8)
    graze = [s for s in br.special_points if s.kind == "grazing"][0]
    g = bifurcation_curve(m, graze, second=second, kind="grazing")
    assert g.extreme == graze.data["extreme"] and np.allclose(g.lam_min, 1.0, atol=1e-7)
    frc = frequency_response(m, (1.38, 1.5), harmonics=15)
    (fold,) = [s for s in frc.special_points if s.kind == "fold" and s.p > 1.4]
    h = bifurcation_curve(m, fold, second=second, kind="fold", method="hb", harmonics=15)
    assert h.omega[-1] == pytest.approx(pair.omega[-1], abs=1e-6)


def test_spur_gear_fold_meets_grazing():
    """The one-DOF spur gear's fold curve in (Omega, F_a) meets the grazing curve of the back
    flank (lam_min = -b), where the period map is only C1 (its second derivatives, which the
    fold system uses, are unbounded at grazing): the fold curve reports the grazing point
    and ends there; the grazing curve, continued on its own, reports the fold at the same
    point."""
    from hbgear import continue_orbit
    from hbgear.model.testbeds import spur1dof

    m = spur1dof()
    second = ("F_a", (0.005, 0.1))
    br = continue_orbit(m, 1.3, 0.3, throw=False)
    sn = [s for s in br.special_points if s.kind == "sn"][0]
    f = bifurcation_curve(m, sn, second=second, kind="fold", throw=False)
    assert not f.success
    (fg,) = [sp for sp in f.special_points if sp.kind == "grazing"]
    assert fg.data["boundary"] == "-b" and fg.data["extreme"] == "lam_min"
    end = f.special_points[-1]
    assert end.kind == "end" and end.data["reason"] == "the branch stops"
    assert abs(end.p - fg.p) < 1e-3 and abs(end.data["omega"] - fg.data["omega"]) < 1e-3
    with pytest.raises(LocusError, match="F_a"):
        bifurcation_curve(m, sn, second=second, kind="fold")
    m2 = m.replace(F_a=0.07)
    br2 = continue_orbit(m2, 1.3, 0.3, throw=False)
    gsp = [s for s in br2.special_points if s.kind == "grazing" and s.data["boundary"] == "-b"][0]
    g = bifurcation_curve(m2, gsp, second=second, kind="grazing")
    assert np.allclose(g.lam_min, -1.0, atol=1e-7)
    (gf,) = [sp for sp in g.special_points if sp.kind == "fold"]
    # both located by linear interpolation between the curves' points
    assert gf.data["omega"] == pytest.approx(fg.data["omega"], abs=5e-3)
    assert gf.p == pytest.approx(fg.p, abs=2e-3)


@pytest.mark.slow
def test_gear_ns_locus_by_hill_agrees_with_shooting():
    """The NS curve by HB (Hill's quadratic eigenproblem, H = 15, every DOF's harmonics)
    against the shooting one: the same ends, the same turn in alpha, the same angles."""
    m = preset("cpnf")
    curves = [bifurcation_curve(m, (1.46, 0.45), second=("alpha", (0.05, 0.55)), kind="ns",
                                method=method, harmonics=15) for method in ("shooting", "hb")]
    ends = [sorted((r.omega[0], r.omega[-1])) for r in curves]
    assert np.allclose(ends[0], ends[1], atol=1e-4), ends
    tips = [min(r.value) for r in curves]
    assert tips[0] == pytest.approx(tips[1], abs=1e-4)
    for r in curves:
        k = int(np.argmin(r.value))
        for side in (slice(None, k + 1), slice(k, None)):
            alpha = np.linspace(0.32, 0.54, 6)
            w = np.interp(alpha, *_sorted(r.value[side], r.omega[side]))
            other = curves[1] if r is curves[0] else curves[0]
            j = int(np.argmin(other.value))
            ws = [np.interp(alpha, *_sorted(other.value[s], other.omega[s]))
                  for s in (slice(None, j + 1), slice(j, None))]
            assert min(np.max(np.abs(w - x)) for x in ws) < 2e-3
    for end in (0, 1):      # the multipliers' angle at each end of the curve
        angles = [r.extra[0 if abs(r.omega[0] - ends[0][end]) < 1e-3 else -1, 0] for r in curves]
        assert angles[0] == pytest.approx(angles[1], abs=1e-3)


def _on_grid(r, alpha):
    order = np.argsort(r.value)
    return np.interp(alpha, r.value[order], r.omega[order])


@pytest.mark.parametrize("kind,kw", [("fold", {}),
                                     ("grazing", dict(extreme="lam_min", boundary="+b"))])
def test_gear_loci_shooting_and_hb_agree(kind, kw):
    m = preset("cpnf")
    curves = [bifurcation_curve(m, (1.42, 0.1), second=("alpha", (0.05, 0.55)), kind=kind,
                                method=method, harmonics=15, **kw)
              for method in ("shooting", "hb")]
    alpha = np.linspace(0.05, 0.55, 26)
    a, b = (_on_grid(r, alpha) for r in curves)
    assert np.max(np.abs(a - b)) < 2e-3
    if kind == "grazing":
        assert np.allclose(curves[0].lam_min, 1.0, atol=1e-7)
        assert np.allclose(curves[1].lam_min, 1.0, atol=1e-7)


@pytest.mark.slow
def test_gear_cusp_and_the_whole_grazing_boundary():
    """Past alpha 0.55 the gear's two folds of the 1/1 branch meet in a cusp (the hysteresis
    ends), and the grazing curve that bounds the 0/1 region turns back: both methods find
    the same codim-2 points, and both flanks agree."""
    m = preset("cpnf")
    second = ("alpha", (0.05, 0.9))
    cusp, turn, flanks = [], [], []
    for method in ("shooting", "hb"):
        f = bifurcation_curve(m, (1.42, 0.1), second=second, kind="fold", method=method)
        assert f.value[0] == pytest.approx(0.05) and f.value[-1] == pytest.approx(0.05)
        (c,) = [sp for sp in f.special_points if sp.kind == "cusp"]
        cusp.append((c.data["omega"], c.p))
        g = bifurcation_curve(m, (1.42, 0.1), second=second, kind="grazing", extreme="lam_min",
                              boundary="+b", method=method)
        (t,) = [sp for sp in g.special_points if sp.kind == "turn"]
        turn.append((t.data["omega"], t.p))
        k = t.index
        alpha = np.linspace(0.1, 0.6, 11)
        flanks.append([np.interp(alpha, *_sorted(g.value[s], g.omega[s]))
                       for s in (slice(None, k + 1), slice(k, None))])
    assert np.allclose(cusp[0], cusp[1], atol=1e-3), cusp
    assert np.allclose(turn[0], turn[1], atol=1e-3), turn
    for a, b in zip(*flanks):
        assert np.max(np.abs(a - b)) < 2e-3


@pytest.mark.slow
def test_gear_pd_tongue_shooting_and_hb_agree():
    """The PD tongue of the 1/1 branch (the principal parametric resonance of the mesh
    stiffness): shooting (multiplier -1) and HB (the odd block of the doubled balance)."""
    m = preset("cpnf")
    curves = [bifurcation_curve(m, (1.22, 0.2), second=("alpha", (0.05, 0.55)), kind="pd",
                                method=method) for method in ("shooting", "hb")]
    for r in curves:
        assert r.success and r.value[0] == pytest.approx(0.55) and r.value[-1] == pytest.approx(0.55)
        turns = [sp for sp in r.special_points if sp.kind == "turn"]
        assert len(turns) == 1                     # the tongue's tip
    tips = [min(r.value) for r in curves]
    assert tips[0] == pytest.approx(tips[1], abs=1e-5)
    for side in (slice(None, 10), slice(-10, None)):   # each flank: Omega at equal alpha
        a, b = curves[0], curves[1]
        alpha = np.linspace(0.2, 0.5, 7)
        wa = np.interp(alpha, *_sorted(a.value[side], a.omega[side]))
        wb = np.interp(alpha, *_sorted(b.value[side], b.omega[side]))
        assert np.max(np.abs(wa - wb)) < 2e-3
    mu = curves[0].multipliers[3]
    assert np.min(np.abs(mu + 1.0)) < 1e-5


def _sorted(v, w):
    order = np.argsort(v)
    return v[order], w[order]


# --------------------------------------------------------------------------- errors
def test_errors():
    m = mathieu(MathieuParams(delta=0.25, eps=0.1))
    with pytest.raises(ValueError, match="kind"):
        bifurcation_curve(m, (1.0, 0.1), second=("eps", (0, 1)), kind="hopf")
    with pytest.raises(ValueError, match="method"):
        bifurcation_curve(m, (1.0, 0.1), second=("eps", (0, 1)), method="auto")
    with pytest.raises(ValueError, match="parameter of the model"):
        bifurcation_curve(m, (1.0, 0.1), second=("alpha", (0, 1)))
    with pytest.raises(ValueError, match="SpecialPoint"):
        bifurcation_curve(m, "start", second=("eps", (0, 1)), kind="pd")
    sp = SpecialPoint(kind="pd", p=1.0, index=0, x=None, bracket=(1, 1))
    with pytest.raises(ValueError, match="kind"):
        bifurcation_curve(m, sp, second=("eps", (0, 1)), kind="fold")
    with pytest.raises(ValueError, match="ds_min"):
        LocusOptions(ds=1.0)
    with pytest.raises(LocusError, match="no pd point"):
        bifurcation_curve(m, (3.0, 0.1), second=("eps", (0.02, 0.4)), kind="pd")
    r = bifurcation_curve(m, (3.0, 0.1), second=("eps", (0.02, 0.4)), kind="pd", throw=False)
    assert not r.success and r.status < 0 and len(r) == 0


def test_cli_locus_json(capsys):
    import json

    from hbgear.cli import main

    code = main(["locus", "--preset", "cpnf", "--kind", "fold", "--start", "omega=1.42,alpha=0.1",
                 "--param", "alpha:0.05:0.55", "--method", "shooting", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["success"] and out["kind"] == "fold" and out["method"] == "shooting"
    assert {"omega", "alpha"} <= set(out["points"][0])
    assert out["points"][0]["alpha"] == pytest.approx(0.05)
    assert [sp["kind"] for sp in out["special_points"]].count("end") == 2
    with pytest.raises(SystemExit):
        main(["locus", "--start", "omega=1.42", "--param", "alpha:0.05:0.55"])


# --------------------------------------------------------------------------- maps
def test_store_curves_round_trip_and_backward_compatible(tmp_path):
    from hbgear.maps.store import CURVES, RowStore

    st = RowStore(tmp_path / "s", {"format": 1})
    assert st.read_curves() == ([], None)          # a store without curves: none
    curves = [{"kind": "fold", "x": [1.0, 1.1], "y": [0.1, 0.2]}]
    st.write_curves(curves)
    assert st.read_curves() == (curves, None)
    with open(tmp_path / "s" / CURVES, "a") as fh:
        fh.write(" ")
    assert "checksum" in st.read_curves()[1]


def test_curve_disagreement_and_merge():
    from types import SimpleNamespace

    from hbgear.maps.curves import _distance, curve_disagreement

    x = np.linspace(0.0, 1.0, 11)
    y = np.linspace(0.0, 1.0, 3)
    label = np.array([["a"] * 5 + ["b"] * 6] * 3, dtype=object)    # boundary at x = 0.45
    sm = SimpleNamespace(x=x, y=y, label=label)
    assert curve_disagreement(sm, {"x": [0.46, 0.46], "y": [0.0, 1.0]}) == []
    bad = curve_disagreement(sm, {"x": [0.8, 0.8], "y": [0.0, 1.0]})
    assert [b[0] for b in bad] == [0, 1, 2] and bad[0][2] == pytest.approx(3.5)
    assert _distance({"x": [0.5, 0.5], "y": [0.0, 1.0]}, 0.6, 0.5, 0.1, 0.5) == pytest.approx(1.0)


def test_small_map_curves_follow_the_cell_boundaries(tmp_path):
    """A corner of the cpnf plane: the 0/1 - 1/1 boundary is a grazing curve (contact
    loss, lam_min = +b) with the fold of the 1/1 branch just past it; both curves are
    continued from the first row's located points, the later rows' points merge with
    them, and the curves lie within one cell of the label changes in every row."""
    from hbgear.maps import MapOptions, load_map, state_map
    from hbgear.maps.curves import curve_disagreement
    from hbgear.plots import label_map

    m = preset("cpnf")
    sm = state_map(m, ("omega", np.linspace(1.38, 1.45, 15)), ("alpha", np.linspace(0.05, 0.3, 4)),
                   store=tmp_path / "s", curves=True, options=MapOptions(locate=True))
    assert sorted(c["kind"] for c in sm.curves) == ["fold", "grazing"]
    for c in sm.curves:
        assert c["success"] and c["y"][0] == pytest.approx(0.05) and c["y"][-1] == pytest.approx(0.3)
        assert curve_disagreement(sm, c) == []
    assert load_map(tmp_path / "s").curves == sm.curves
    ax = label_map(sm)
    assert {ln.get_gid() for ln in ax.lines} >= {"curve_fold", "curve_grazing"}


def test_hb_map_curves_bound_the_coexistence_region():
    """On an n/I map (harmonic balance, all stable solutions counted) both folds of the
    hysteresis bound the region of two stable solutions, and the grazing curve the 1/0
    region, and the NS curve's tip the region where the HB solutions turn unstable: every
    curve lies within one cell of the label changes."""
    from hbgear.maps import state_map
    from hbgear.maps.curves import curve_disagreement

    m = preset("cpnf")
    sm = state_map(m, ("omega", np.linspace(1.35, 1.47, 13)), ("alpha", np.linspace(0.05, 0.3, 3)),
                   method="harmonic_balance", curves=True)
    # and the tip of the NS curve (by Hill's method) at the top row
    assert sorted(c["kind"] for c in sm.curves) == ["fold", "fold", "grazing", "ns"]
    for c in sm.curves:
        assert c["method"] == "hb" and c["success"]
        assert curve_disagreement(sm, c) == []
    with pytest.raises(ValueError, match="x axis"):
        state_map(m, ("alpha", [0.1, 0.2]), ("omega", [1.4, 1.5]), curves=True)


@pytest.mark.slow
def test_map_curves_separate_cells(tmp_path):
    from hbgear.maps import MapOptions, load_map, state_map
    from hbgear.maps.curves import curve_disagreement

    m = preset("cpnf")
    sm = state_map(m, ("omega", np.linspace(1.3, 1.55, 26)), ("alpha", np.linspace(0.05, 0.55, 11)),
                   store=tmp_path / "s", curves=True, options=MapOptions(locate=True))
    kinds = {c["kind"] for c in sm.curves}
    assert {"fold", "grazing"} <= kinds
    # the cells show one attractor (the sweep's): of the two fold curves of the 1/1
    # branch's hysteresis only the one where the swept branch ends is a cell boundary; the
    # other lies inside a region of one label.  Each kind has a curve on the boundary.
    report = {}
    for c in sm.curves:
        report.setdefault(c["kind"], []).append(len(curve_disagreement(sm, c)))
    print("rows where a curve and the cell boundaries disagree by > 1 cell:", report)
    for kind in ("fold", "grazing"):
        assert min(report[kind]) <= 1, report
    assert load_map(tmp_path / "s").curves == sm.curves
