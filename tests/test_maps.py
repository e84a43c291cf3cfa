"""State maps: shooting cells against a brute-force sweep and transients, harmonic-balance cells
against finer FRCs (consistency checks of the same HB machinery; the independent check of the
n/I labels is the time-domain census in test_crosscheck_ni.py), process pool and dask equal
in-process, store and resume, bad input."""
import json
import os

import numpy as np
import pytest

from hbgear import FRCOptions, continue_orbit, frequency_response, periodic_orbit, preset
from hbgear.continuation import ContinuationOptions
from hbgear.maps import MapOptions, StateMap, load_map, state_map
from hbgear.timedomain import Flow, IntegratorOptions
from hbgear.metrics import MESH_KEYS

OMEGA = ("omega", np.linspace(1.40, 1.60, 5))
ALPHA = ("alpha", np.linspace(0.1, 0.3, 3))
TIGHT = IntegratorOptions(rtol=1e-12, atol=1e-14, propagator=False)
FIELDS = ("label", "period", "impact", "n", "nmdc", "bmdc", "dlc", "lam_min", "lam_max", "state")


@pytest.fixture(scope="module")
def cpnf_map():
    return state_map(preset("cpnf"), OMEGA, ALPHA, method="cpnf")


def assert_maps_equal(a, b):
    for key in FIELDS:
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    assert a.special_points == b.special_points
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.y, b.y)


def test_method_names_and_aliases(cpnf_map):
    """``cpnf`` and ``hb`` are the old names of ``shooting`` and ``harmonic_balance``: the same
    rows, stored under the new name."""
    from hbgear.maps import METHOD_ALIASES, METHODS, method_name
    assert METHODS == ("shooting", "harmonic_balance")
    assert METHOD_ALIASES == {"cpnf": "shooting", "hb": "harmonic_balance"}
    assert [method_name(m) for m in ("cpnf", "hb", "shooting", "harmonic_balance")] == \
        ["shooting", "harmonic_balance", "shooting", "harmonic_balance"]
    with pytest.raises(ValueError, match="aliases"):
        method_name("fem")
    assert cpnf_map.method == "shooting"
    row = ("omega", OMEGA[1][:3]), ("alpha", ALPHA[1][:1])
    new = state_map(preset("miter7"), *row, method="shooting")
    old = state_map(preset("cpnf"), *row, method="cpnf")
    assert old.method == new.method == "shooting"
    assert_maps_equal(old, new)
    assert_maps_equal(new, state_map(preset("miter7"), *row))          # the default
    grid = ("omega", np.linspace(1.0, 1.2, 4)), ("alpha", [0.2])
    hb_old = state_map(preset("hb"), *grid, method="hb")
    hb_new = state_map(preset("miter7"), *grid, method="harmonic_balance")
    assert hb_old.method == hb_new.method == "harmonic_balance"
    np.testing.assert_array_equal(hb_old.label, hb_new.label)
    np.testing.assert_array_equal(hb_old.n, hb_new.n)


def test_cpnf_map_shape_and_labels(cpnf_map):
    sm = cpnf_map
    assert isinstance(sm, StateMap) and sm.shape == (3, 5)
    periodic = sm.period > 0
    assert periodic.sum() >= 12                      # this corner is mostly P = 1
    assert np.all(np.isnan(sm.nmdc[~periodic])) and np.all(sm.impact[~periodic] == -1)
    assert set(sm.label[~periodic].tolist()) <= {"QP", "C", "P"}
    # the low-frequency cells sit on the non-impacting branch, the others impact once
    assert sm.label[0, 0] == "0/1" and sm.label[0, -1] == "1/1"
    kinds = {sp["kind"] for row in sm.special_points for sp in row}
    assert "sn" in kinds                             # the jump-up fold of every row
    for row in sm.special_points:
        assert all(1.40 <= sp["omega"] <= 1.60 for sp in row)
    cells = sm.to_json_cells()
    assert len(cells) == 15
    json.dumps(cells)
    assert set(cells[0]) == {"omega", "alpha", "label", "period", "impact_state", "nmdc",
                             "bmdc", "dlc", "meshes"}
    for c in cells:            # the one mesh's record is the cell's own metrics
        (m,) = c["meshes"]
        assert set(m) == set(MESH_KEYS)
        assert [m[k] for k in ("nmdc", "bmdc", "dlc")] == [c[k] for k in ("nmdc", "bmdc", "dlc")]
        assert (m["impact_state"] is None) == (c["impact_state"] == -1)
        if m["impact_state"] is not None:
            assert int(m["impact_state"][0]) == c["impact_state"]


def _on_orbit(model, omega, x0, period, x, atol=1e-6):
    """Whether ``x`` is one of the ``period`` points at phase 0 of the orbit through ``x0``
    (an orbit of period P may be recorded at any of its P Poincaré points)."""
    flow = Flow(model, omega, TIGHT)
    y = np.asarray(x0, dtype=float)
    for _ in range(period):
        if np.max(np.abs(y - x)) <= atol:
            return True
        y, _ = flow.advance(y, 0.0, flow.period)
    return False


def brute_force_up_sweep_matches(sm, rows):
    """Compare the rows ``rows`` of the shooting map ``sm`` with a brute-force up sweep made
    here: at a row's first cell a transient from the static state, at each next cell a
    transient from the previous cell's result (``periodic_orbit`` without a period: 600
    periods, period detection, Newton at the detected period).  Returns the number of
    periodic cells where both agree (label, period, metrics, state) and the cells where
    they landed on different attractors (``(alpha, Omega, sweep label, map label)``: two
    stable attractors coexist there and each method follows its own; the map's
    non-periodic cells are not checked)."""
    checked, differ = 0, []
    for i in rows:
        a = sm.y[i]
        model = preset("cpnf", alpha=float(a))
        carried = None                      # the row's first transient starts at the static state
        for j, w in enumerate(sm.x):
            ref = periodic_orbit(model, float(w), None, carried, throw=False)
            if ref.success and np.all(np.isfinite(ref.x0)):
                carried = ref.x0
            if sm.period[i, j] == 0:
                continue
            same = (ref.success and ref.period == sm.period[i, j] and ref.label == sm.label[i, j]
                    and _on_orbit(model, float(w), ref.x0, ref.period, sm.state[i, j]))
            if not same:
                differ.append((float(a), float(w), ref.label if ref.success else ref.message,
                               str(sm.label[i, j])))
                continue
            assert ref.stable and ref.impact_state == sm.impact[i, j]
            for key in ("nmdc", "bmdc", "dlc", "lam_min", "lam_max"):
                assert getattr(ref, key) == pytest.approx(getattr(sm, key)[i, j], abs=1e-6), \
                    (a, w, key)
            checked += 1
    return checked, differ


def test_cpnf_cells_equal_independent_shooting(cpnf_map):
    """The shooting map's cells (continuation along the row, transient seeds where it is
    lost) against a brute-force up sweep made here from the static state
    (:func:`brute_force_up_sweep_matches`).  The sweep never sees the map's states, so the
    label, period, metrics and state it reaches are the attractor's, not the map's echoed
    back through Newton."""
    checked, differ = brute_force_up_sweep_matches(cpnf_map, range(cpnf_map.shape[0]))
    assert checked >= 12 and not differ, differ


def test_cpnf_p1_cells_confirmed_by_500_period_transient(cpnf_map):
    sm = cpnf_map
    for i, a in enumerate(sm.y):
        model = preset("cpnf", alpha=float(a))
        for j, w in enumerate(sm.x):
            if sm.period[i, j] != 1:
                continue
            x0 = sm.state[i, j]
            flow = Flow(model, float(w), TIGHT)
            x1, _ = flow.advance(x0, 0.0, 500 * flow.period)
            assert np.max(np.abs(x1 - x0)) <= 1e-6 * (1 + np.max(np.abs(x0))), (a, w)


def test_hb_map_counts_equal_finer_frc():
    """Consistency, not an independent check: the map's n/I at three cells equal those of a
    local FRC with finer steps.  Both sides are the same AFT residual at H = 9, the same HB
    monodromy stability and the same ``state_at`` counting, so this catches the map's row
    plumbing (grid, step sizes, bisection of stability changes), not an HB error; the
    time-domain census of tests/test_crosscheck_ni.py is the independent check."""
    model = preset("hb")
    grid = np.linspace(1.30, 1.50, 5)
    sm = state_map(model, ("omega", grid), ("alpha", [0.1, 0.2]), method="hb")
    assert sm.shape == (2, 5)
    assert np.all(sm.n >= 0) and np.all(sm.nmdc != sm.nmdc)      # hb cells carry no metrics
    assert np.any(sm.n == 2) or np.any(sm.n == 1)
    fine = FRCOptions(stability="monodromy", continuation=ContinuationOptions(
        ds=0.002, ds_min=1e-8, ds_max=0.01, max_steps=8000, tol=1e-10))
    for i, j in ((0, 2), (1, 1), (1, 4)):
        w = float(grid[j])
        ref = frequency_response(preset("hb", alpha=float(sm.y[i])), (w - 0.04, w + 0.04),
                                 method="aft", harmonics=9, options=fine)
        label, states = ref.state_at(w)
        assert len(states) == sm.n[i, j], (i, j, label, sm.label[i, j])
        assert label == sm.label[i, j]


def test_hb_cells_where_the_curve_is_unresolved_are_unknown(monkeypatch):
    """Cells inside FRCResult.unresolved (a branch that stopped early) say "unknown" with
    n = -1; the others keep the labels of the same curve."""
    import hbgear.maps.rows as rows
    grid = np.linspace(1.30, 1.50, 9)
    plain = state_map(preset("hb"), ("omega", grid), ("alpha", [0.2]), method="hb")
    real = rows.frequency_response

    def partial(*args, **kwargs):
        r = real(*args, **kwargs)
        r.unresolved = [(1.345, 1.405)]
        return r
    monkeypatch.setattr(rows, "frequency_response", partial)
    sm = state_map(preset("hb"), ("omega", grid), ("alpha", [0.2]), method="hb")
    inside = (grid >= 1.345) & (grid <= 1.405)
    assert inside.sum() == 3        # 1.35, 1.375, 1.40
    assert np.all(sm.label[0, inside] == "unknown") and np.all(sm.n[0, inside] == -1)
    np.testing.assert_array_equal(sm.label[0, ~inside], plain.label[0, ~inside])
    np.testing.assert_array_equal(sm.n[0, ~inside], plain.n[0, ~inside])


@pytest.mark.slow
def test_hb_map_rows_at_the_planes_extremes_match_a_fine_h15_frc():
    """Consistency at the four planes' extreme rows (alpha = 0.6 included: unbounded branches,
    a corner): at 10 random cells per row, n equals the number of stable solutions of an FRC
    with H = 15 and steps 8x finer (a local continuation over Omega +- 0.05).  Both sides are
    the same AFT residual, the same HB monodromy stability and the same ``state_at``
    counting; only H and the steps differ, so this bounds the truncation and step errors, not
    the method's.  The independent check is tests/test_crosscheck_ni.py (time domain)."""
    rng = np.random.default_rng(5)
    xg = np.linspace(0.2, 2.5, 231)
    fine = FRCOptions(stability="monodromy", continuation=ContinuationOptions(
        ds=0.002, ds_min=1e-8, ds_max=0.01, max_steps=8000, tol=1e-10))
    mismatches = []
    for name, value in (("alpha", 0.6), ("b", 0.1), ("b", 1.5), ("f_e", 0.5), ("f_m", 0.1),
                        ("f_m", 1.0)):
        sm = state_map(preset("hb"), ("omega", xg), (name, [value]), method="hb")
        for j in rng.choice(xg.size, size=10, replace=False):
            w = float(xg[j])
            if sm.n[0, j] < 0:
                continue            # unknown: no claim to check
            ref = frequency_response(preset("hb", **{name: value}), (max(w - 0.05, 0.05), w + 0.05),
                                     method="aft", harmonics=15, options=fine, throw=False)
            label, states = ref.state_at(w)
            if states is None or len(states) != sm.n[0, j]:
                mismatches.append((name, value, w, label, sm.label[0, j]))
    assert not mismatches, mismatches


def test_process_pool_equals_in_process(cpnf_map):
    pooled = state_map(preset("cpnf"), OMEGA, ALPHA, method="cpnf", workers=2)
    assert_maps_equal(pooled, cpnf_map)


def test_store_and_resume_recompute_only_missing_rows(tmp_path, cpnf_map):
    store = tmp_path / "map"
    seen = []
    full = state_map(preset("cpnf"), OMEGA, ALPHA, store=store,
                     progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (3, 3)
    assert_maps_equal(full, cpnf_map)
    rows = sorted(p.name for p in store.iterdir() if p.name.startswith("row_"))
    assert rows == ["row_000000.npz", "row_000001.npz", "row_000002.npz"]
    assert not [p for p in store.iterdir() if p.name.startswith(".tmp_")]
    before = {name: os.stat(store / name).st_mtime_ns for name in rows}
    os.remove(store / "row_000001.npz")                  # the interrupted run lost row 1
    with pytest.raises(ValueError, match="exists"):
        state_map(preset("cpnf"), OMEGA, ALPHA, store=store)
    with pytest.raises(ValueError, match="differs"):
        state_map(preset("cpnf"), ("omega", np.linspace(1.4, 1.6, 6)), ALPHA, store=store,
                  resume=True)
    with pytest.raises(ValueError, match="misses rows"):
        load_map(store)
    seen.clear()
    resumed = state_map(preset("cpnf"), OMEGA, ALPHA, store=store, resume=True,
                        progress=lambda d, t: seen.append((d, t)))
    assert seen == [(2, 3), (3, 3)]                      # one row computed
    after = {name: os.stat(store / name).st_mtime_ns for name in rows}
    assert after["row_000000.npz"] == before["row_000000.npz"]
    assert after["row_000002.npz"] == before["row_000002.npz"]
    assert_maps_equal(resumed, full)
    assert_maps_equal(load_map(store), full)
    again = state_map(preset("cpnf"), OMEGA, ALPHA, store=store, overwrite=True,
                      progress=lambda d, t: seen.append((d, t)))
    assert_maps_equal(again, full)


@pytest.mark.parametrize("kwargs, match", [
    (dict(x=("omega", [])), "x grid of 'omega' is empty"),
    (dict(y=("alpha", [0.3, 0.2])), "strictly increasing"),
    (dict(x=("omega", [1.5, 1.5])), "strictly increasing"),
    (dict(y=("alfa", [0.1, 0.2])), "unknown parameter name 'alfa'"),
    (dict(x=("omega", [-1.0, 1.0])), "must be > 0"),
    (dict(x=("omega", np.linspace(1, 2, 4000)), y=("alpha", np.linspace(0.1, 0.5, 3000))),
     "12000000 cells"),
    (dict(method="fem"), "method must be one of"),
    (dict(direction="sideways"), "direction must be one of"),
    (dict(x=("alpha", [0.1, 0.2]), y=("alpha", [0.1, 0.2])), "different parameters"),
    (dict(x=("b", [0.5, 1.0]), y=("alpha", [0.1, 0.2])), "MapOptions\\(omega"),
    (dict(method="hb", x=("b", [0.5, 1.0]), y=("omega", [1.4, 1.5])), "needs x = 'omega'"),
    (dict(workers=0), "workers must be"),
    (dict(resume=True), "need a store"),
    (dict(options={"harmonics": 3}), "options must be a MapOptions"),
])
def test_bad_input(kwargs, match):
    args = dict(x=("omega", [1.4, 1.5]), y=("alpha", [0.1, 0.2]))
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        state_map(preset("cpnf"), **args)


def test_options_validation():
    with pytest.raises(ValueError, match="lyapunov_periods"):
        MapOptions(lyapunov_periods=30)
    with pytest.raises(ValueError, match="harmonics"):
        MapOptions(harmonics=0)
    with pytest.raises(ValueError, match="lyapunov_min_periods must be <="):
        MapOptions(lyapunov_periods=200, lyapunov_min_periods=400)
    with pytest.raises(ValueError, match="carry_transient"):
        MapOptions(carry_transient=-1)
    with pytest.raises(ValueError, match="locate must be a bool"):
        MapOptions(locate="yes")
    with pytest.raises(ValueError, match="observed must be a bool"):
        MapOptions(observed=1)


def test_observed_seeds_give_the_same_labels_away_from_the_thresholds():
    """MapOptions(observed=True): the non-periodic cells' transients and Lyapunov runs on the
    gear's 4 observed states label a row through a period-2, a torus and a period-1 band as
    the full model does (cells next to the torus's edges, where the finite-time exponent
    sits near a threshold, are left out of the grid)."""
    row = ("omega", [1.20, 1.23, 1.25, 1.26, 1.27, 1.28, 1.34, 1.38]), ("alpha", [0.2])
    full = state_map(preset("miter7"), *row, options=MapOptions(observed=False))
    obs = state_map(preset("miter7"), *row)
    assert MapOptions().observed
    assert list(full.label[0]) == ["0/1", "1/2"] + ["QP"] * 4 + ["0/1"] * 2
    np.testing.assert_array_equal(obs.label, full.label)
    orbits = full.period > 0
    np.testing.assert_allclose(obs.state[orbits], full.state[orbits], atol=1e-7)


@pytest.fixture(scope="module")
def hysteresis_rows():
    """alpha = 0.1 across the jump: the non-impacting branch swept up, the impacting one down."""
    grid = ("omega", np.linspace(1.30, 1.60, 13))
    plain = state_map(preset("cpnf"), grid, ("alpha", [0.1]), direction="both")
    located = state_map(preset("cpnf"), grid, ("alpha", [0.1]), direction="both",
                        options=MapOptions(locate=True))
    return plain, located


def test_both_directions_record_coexisting_attractors(hysteresis_rows):
    sm, _ = hysteresis_rows
    up = state_map(preset("cpnf"), ("omega", sm.x), ("alpha", [0.1]), direction="up")
    down = state_map(preset("cpnf"), ("omega", sm.x), ("alpha", [0.1]), direction="down")
    both = sm.label[0]
    differ = up.label[0] != down.label[0]
    assert differ.sum() >= 2                         # the hysteresis band
    for j in range(sm.x.size):
        if differ[j]:
            assert both[j] == f"{up.label[0, j]}|{down.label[0, j]}" and sm.n[0, j] == 2
        else:
            assert both[j] == up.label[0, j] and sm.n[0, j] == 1
    assert set(both[differ]) == {"0/1|1/1"}
    # each sweep's jump is a fold between two cells, with its bracket
    folds = [sp for sp in sm.special_points[0] if sp["kind"] == "sn"]
    assert len(folds) == 2
    for sp in folds:
        lo, hi = sp["bracket"]
        assert lo <= sp["omega"] <= hi and hi - lo == pytest.approx(0.025)


def test_located_folds_equal_those_of_a_continuation(hysteresis_rows):
    _, sm = hysteresis_rows
    folds = sorted(sp["omega"] for sp in sm.special_points[0] if sp["kind"] == "sn")
    model = preset("cpnf", alpha=0.1)
    br = continue_orbit(model, 1.30, 1.60, period=1)
    ref = sorted(sp.p for sp in br.special_points if sp.kind == "sn")
    assert len(ref) == 2
    np.testing.assert_allclose(folds, ref, atol=1e-6)


def test_parameter_axis_other_than_omega():
    """x = b (half-backlash) at a fixed omega: continuation along b."""
    sm = state_map(preset("cpnf"), ("b", [0.9, 1.0, 1.1]), ("alpha", [0.2]),
                   options=MapOptions(omega=1.55))
    ref = periodic_orbit(preset("cpnf", alpha=0.2, b=1.0), 1.55, None, sm.state[0, 1])
    assert sm.period[0, 1] == ref.period
    assert sm.nmdc[0, 1] == pytest.approx(ref.nmdc, abs=1e-6)


def test_dask_local_cluster_equals_process_pool(cpnf_map):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster, \
            distributed.Client(cluster) as client:
        sm = state_map(preset("cpnf"), OMEGA, ALPHA, executor=client)
    assert_maps_equal(sm, cpnf_map)


@pytest.mark.slow
def test_cpnf_21_by_21_cells_equal_independent_shooting():
    """A 21 x 21 shooting map over Omega 1.2-1.7, alpha 0.05-0.55: three of its rows against
    a brute-force up sweep from the static state (independent of the map's states), and every
    period-1 cell's state closing after a 500-period transient (the integrator alone, no
    Newton)."""
    grid_w, grid_a = np.linspace(1.2, 1.7, 21), np.linspace(0.05, 0.55, 21)
    sm = state_map(preset("cpnf"), ("omega", grid_w), ("alpha", grid_a), workers=2)
    # three rows against a brute-force up sweep from the static state (not the map's states)
    # (where two stable attractors coexist the sweeps may part: at most 1 cell in 10)
    checked, differ = brute_force_up_sweep_matches(sm, (0, 10, 20))
    assert checked >= 30 and len(differ) <= 0.1 * (checked + len(differ)), differ
    for i, a in enumerate(grid_a):
        model = preset("cpnf", alpha=float(a))
        for j, w in enumerate(grid_w):
            if sm.period[i, j] != 1:
                continue
            # every period-1 cell's state closes after a 500-period transient of the integrator
            flow = Flow(model, float(w), TIGHT)
            x1, _ = flow.advance(sm.state[i, j], 0.0, 500 * flow.period)
            assert np.max(np.abs(x1 - sm.state[i, j])) <= 1e-6 * (1 + np.max(np.abs(x1)))


@pytest.mark.slow
def test_hb_map_at_20_random_cells_matches_independent_fine_frcs():
    """Consistency: on a harmonic-balance map, at 20 random cells, n equals the number of
    stable solutions of a fine FRC at that parameter value (a local continuation around the
    cell's Omega with steps five times finer than the map's).  The same AFT residual at the
    same H, the same HB monodromy stability and the same ``state_at`` counting on both sides:
    it checks the map's rows against a standalone FRC, not HB against the dynamics (that is
    tests/test_crosscheck_ni.py)."""
    model = preset("hb")
    xg = np.linspace(0.8, 1.7, 19)
    yg = np.linspace(0.0, 0.4, 5)
    sm = state_map(model, ("omega", xg), ("alpha", yg), method="hb")
    rng = np.random.default_rng(2026)
    cells = rng.choice(sm.n.size, size=20, replace=False)
    fine = FRCOptions(stability="monodromy", continuation=ContinuationOptions(
        ds=0.002, ds_min=1e-8, ds_max=0.01, max_steps=8000, tol=1e-10))
    mismatches = []
    for c in cells:
        i, j = divmod(int(c), xg.size)
        w = float(xg[j])
        ref = frequency_response(preset("hb", alpha=float(yg[i])), (w - 0.05, w + 0.05),
                                 method="aft", harmonics=9, options=fine)
        label, states = ref.state_at(w)
        if len(states) != sm.n[i, j]:
            mismatches.append((float(yg[i]), w, label, sm.label[i, j]))
    assert not mismatches, mismatches


def test_hb_row_counts_each_solution_once():
    """A 69-degree turn of the tangent in one step at a fold once made the branch of this
    row retrace itself, so the map counted the one stable solution near Omega = 0.384
    twice (2/0-0); a fine FRC (H = 15, the same AFT, stability and counting: a consistency
    check) finds one (continuation angle control)."""
    alpha, omega = float(np.linspace(0.0, 0.6, 24)[12]), 0.384
    sm = state_map(preset("hb"), ("omega", np.linspace(0.2, 2.5, 501)), ("alpha", [alpha]),
                   method="hb")
    j = int(np.argmin(np.abs(np.linspace(0.2, 2.5, 501) - omega)))
    fine = frequency_response(preset("hb", alpha=alpha), (omega - 0.05, omega + 0.05),
                              harmonics=15, throw=False,
                              options=FRCOptions(stability="monodromy", continuation=ContinuationOptions(
                                  ds=0.002, ds_min=1e-8, ds_max=0.01, max_steps=20000, tol=1e-10)))
    assert fine.state_at(float(np.linspace(0.2, 2.5, 501)[j]))[0] == "1/0"
    assert sm.label[0, j] == "1/0" and sm.n[0, j] == 1


def test_a_manifest_with_the_old_names_reads_as_the_new_ones():
    from hbgear.maps.store import _current_names
    old = {"method": "hb", "model": {"builder": "hbgear.model.seed003.seed003_system", "params": "p"}}
    assert _current_names(old) == {"method": "harmonic_balance",
                                   "model": {"builder": "hbgear.model.bevel.bevel_system",
                                             "params": "p"}}
    assert _current_names({"method": "shooting"}) == {"method": "shooting"}


def test_a_store_written_before_the_observed_option_resumes(tmp_path):
    from hbgear.maps import MapOptions
    from hbgear.maps.store import _current_names
    # a store written before the field was computed on the full model: it reads as
    # observed=False (which a resume must then pass), not as today's default
    full = repr(MapOptions(observed=False))
    old = full.replace(", observed=False", "")
    assert old != full and _current_names({"options": old})["options"] == full
    on = repr(MapOptions())
    assert "observed=True" in on
    assert _current_names({"options": on})["options"] == on     # a stored value is kept


def _truncate(path, keep=0.5):
    data = path.read_bytes()
    path.write_bytes(data[:int(len(data) * keep)])


def test_resume_recomputes_a_damaged_row_and_names_it(tmp_path, cpnf_map):
    store = tmp_path / "map"
    state_map(preset("cpnf"), OMEGA, ALPHA, store=store)
    sums = json.loads((store / "manifest.json").read_text())["checksums"]
    assert sorted(sums) == ["0", "1", "2"] and all(len(v) == 64 for v in sums.values())
    _truncate(store / "row_000001.npz")                 # a damaged row file
    with pytest.raises(ValueError, match="damaged rows.*row 1"):
        load_map(store)
    seen = []
    resumed = state_map(preset("cpnf"), OMEGA, ALPHA, store=store, resume=True,
                        progress=lambda d, t: seen.append((d, t)))
    assert seen == [(2, 3), (3, 3)]                      # only row 1 computed again
    assert resumed.recomputed_rows == [1]
    assert "row_000001.npz" in resumed.message and "row 1" in resumed.message
    assert_maps_equal(resumed, cpnf_map)
    assert_maps_equal(load_map(store), cpnf_map)
    again = state_map(preset("cpnf"), OMEGA, ALPHA, store=store, resume=True)
    assert again.recomputed_rows == [] and again.message == ""
    # a row file that loads but is not the one written: only the checksum sees it
    (store / "row_000002.npz").write_bytes((store / "row_000000.npz").read_bytes())
    resumed = state_map(preset("cpnf"), OMEGA, ALPHA, store=store, resume=True)
    assert resumed.recomputed_rows == [2] and "checksum mismatch" in resumed.message
    assert_maps_equal(resumed, cpnf_map)


def test_resume_of_a_store_without_checksums_recomputes_a_row_that_does_not_load(tmp_path,
                                                                                 cpnf_map):
    store = tmp_path / "map"
    state_map(preset("cpnf"), OMEGA, ALPHA, store=store)
    mpath = store / "manifest.json"
    m = json.loads(mpath.read_text())
    del m["checksums"]                                   # as written before the checksums
    mpath.write_text(json.dumps(m))
    _truncate(store / "row_000000.npz", keep=0.3)
    resumed = state_map(preset("cpnf"), OMEGA, ALPHA, store=store, resume=True)
    assert resumed.recomputed_rows == [0]
    assert "row_000000.npz" in resumed.message and "does not load" in resumed.message
    assert_maps_equal(resumed, cpnf_map)
    assert sorted(json.loads(mpath.read_text())["checksums"]) == ["0"]   # the rewritten row


def test_a_long_period_track_steps_on_the_grid_and_matches_a_brute_force_sweep():
    # the 1/10 region at alpha = 0.355 (Omega 1.25-1.27): the track of period 10 steps
    # without the parameter sensitivity (its tangent run on the grid propagators, the
    # polynomial predictor), and every periodic cell equals an up sweep of transients
    sm = state_map(preset("cpnf"), ("omega", np.linspace(1.25, 1.27, 5)), ("alpha", [0.355]),
                   method="shooting")
    assert sm.label[0].tolist() == ["1/10"] * 5
    assert int(sm.counts["steps"][0]) == 4 and int(sm.counts["transients"][0]) == 1
    checked, differ = brute_force_up_sweep_matches(sm, [0])
    assert checked == 5 and not differ, differ


def test_a_period_doubling_at_a_cell_switches_to_the_doubled_orbit():
    # alpha = 0.2: the 0/1 orbit swept up from Omega = 1.2 doubles between 1.225 and 1.23
    # (its 1/2 successor turns quasi-periodic at 1.2355); the cell past it climbs the
    # switching ladder along the -1 eigenvector (each rung screened on the observed system)
    # and follows the 1/2 orbit, which a long transient from the last 0/1 cell's state
    # approaches (600 periods are too few for the brute-force sweep's period detection here:
    # the multipliers are close to the unit circle between the PD and the NS)
    sm = state_map(preset("cpnf"), ("omega", np.linspace(1.20, 1.235, 8)), ("alpha", [0.2]),
                   method="shooting")
    assert sm.label[0].tolist() == ["0/1"] * 6 + ["1/2"] * 2
    assert int(sm.counts["switches"][0]) == 1 and int(sm.counts["transients"][0]) == 1
    pd, = [p for p in sm.special_points[0] if p["kind"] == "pd"]
    assert pd["bracket"] == pytest.approx([1.225, 1.23]) and pd["period"] == 1
    checked, differ = brute_force_up_sweep_matches(sm, [0])
    assert checked == 6 and len(differ) == 2          # the 0/1 cells; the 1/2 ones below
    w = float(sm.x[6])
    flow = Flow(preset("cpnf", alpha=0.2), w, TIGHT)
    T = flow.period
    _, phases = flow.advance(sm.state[0, 6], 0.0, 2 * T, np.array([0.0, T]))
    y, d = np.array(sm.state[0, 5]), []
    for _ in range(6):
        y, _ = flow.advance(y, 0.0, 1000 * T)
        d.append(float(np.min(np.max(np.abs(phases - y), axis=1))))
    assert d[-1] < 1e-3 * d[0] and d[-1] < 1e-6, d


def test_cells_solved_on_the_observed_system_hold_the_models_orbits():
    """With ``observed=True`` (the default) the cells' orbits are solved on the observed
    system and completed to the model's state (``hbgear.maps.cells._recorded``).  Each stored
    state is held to the model's own shooting from it (the switching kernel on the full
    model): a fixed point to the solve's tolerance (the shooting moves it by less than
    1e-9), with the same stability, label and metrics; and the row matches the one solved
    on the model (``observed=False``)."""
    from hbgear.shooting import periodic_orbit
    model = preset("miter7")
    row = ("omega", np.linspace(1.2, 1.7, 11)), ("alpha", [0.35])
    sm = state_map(model, *row)
    full = state_map(model, *row, options=MapOptions(observed=False))
    assert sm.label.tolist() == full.label.tolist()
    system = model.builder(model.params.replace(alpha=0.35))
    periods = set()
    for j, omega in enumerate(sm.x):
        P = int(sm.period[0, j])
        if P == 0:
            continue
        periods.add(P)
        x0 = sm.state[0, j]
        orbit = periodic_orbit(system, float(omega), P, x0, throw=False)
        assert orbit.success and orbit.nit <= 1, (omega, orbit.message)
        assert orbit.stable and orbit.label == sm.label[0, j]
        assert np.max(np.abs(orbit.x0 - x0)) <= 1e-9 * (1 + np.max(np.abs(x0)))
        for key in ("nmdc", "bmdc", "dlc", "lam_min", "lam_max"):
            assert getattr(orbit, key) == pytest.approx(getattr(sm, key)[0, j], rel=1e-7,
                                                        abs=1e-9), (omega, key)
        # against the row solved on the model: the same orbit (a long period's may be
        # another of its phases)
        if P <= 2:
            assert np.max(np.abs(full.state[0, j] - x0)) <= 1e-8
    assert {1, 2} <= periods and max(periods) >= 10


def test_a_parametrically_unstable_corner_is_labelled_unbounded():
    """At alpha = 0.55, Omega 1.18-1.2 the stiffness modulation drives the motion from rest
    without bound (the mesh stays in contact once the amplitude dwarfs the backlash): the
    map labels those cells ``unbounded`` (not ``C``, though the exponent is positive) and
    goes on from rest, to the 1/2 orbit the motion from rest reaches above; the
    brute-force sweep says so too.  Held to Floquet theory: the
    growth rate of the motion is the exponent ``ln |mu| / T`` of the model without
    backlash (b = 1e-6: the linear, always-meshing system), whose largest multiplier is
    outside the unit circle there."""
    from hbgear.errors import UNBOUNDED
    from hbgear.shooting import periodic_orbit
    from hbgear.timedomain import Flow, IntegratorOptions, static_state, sweep, unbounded
    model = preset("miter7")
    sm = state_map(model, ("omega", [1.18, 1.2, 1.21, 1.22]), ("alpha", [0.55]))
    assert sm.label[0].tolist() == ["unbounded", "unbounded", "1/2", "1/2"]
    system = model.builder(model.params.replace(alpha=0.55))
    pt = sweep(system, [1.2]).points[0]
    assert not pt.bounded and pt.status == UNBOUNDED and pt.label == "unbounded"
    assert "grows without bound" in pt.message
    # the growth between 300 and 500 periods from rest, against the linear system's exponent
    flow = Flow(system, 1.2, IntegratorOptions(propagator=False))
    T = flow.period
    x, _ = flow.advance(static_state(system), 0.0, 300 * T)
    y, _ = flow.advance(x, 0.0, 200 * T)
    assert unbounded(system, y) and not unbounded(system, static_state(system))
    rate = np.log(np.max(np.abs(y)) / np.max(np.abs(x))) / (200 * T)
    linear = model.builder(model.params.replace(alpha=0.55, b=1e-6))   # (b > 0 is required)
    orbit = periodic_orbit(linear, 1.2, 1, throw=False)
    assert orbit.success and not orbit.stable
    assert rate == pytest.approx(np.log(np.max(np.abs(orbit.multipliers))) / T, rel=0.02)


def test_a_cell_whose_model_period_fails_keeps_its_label(monkeypatch):
    """Where the model's period that completes an observed orbit fails to integrate, the
    cell keeps its label and metrics, its state is NaN (not known), and the row goes on."""
    import hbgear.maps.cells as cells
    from hbgear.timedomain import IntegrationError
    model = preset("miter7")
    row = ("omega", np.linspace(1.4, 1.5, 5)), ("alpha", [0.2])
    ref = state_map(model, *row)

    class Failing(cells.Flow):
        def advance(self, *args, **kwargs):
            if self.system.ndof == model.ndof and self.ncol == 0 and self.omega > 1.42:
                raise IntegrationError(1, 0.0, "forced failure")
            return super().advance(*args, **kwargs)
    monkeypatch.setattr(cells, "Flow", Failing)
    sm = state_map(model, *row)
    assert sm.label.tolist() == ref.label.tolist()
    np.testing.assert_allclose(sm.dlc, ref.dlc, rtol=1e-9)
    assert np.all(np.isfinite(sm.state[0, :1])) and np.all(np.isnan(sm.state[0, 1:]))


def test_a_sweep_goes_on_from_rest_after_an_unbounded_point():
    """After the unbounded point at alpha = 0.55, Omega = 1.2 the brute-force sweep starts
    the next frequency from rest with the full transient, as a sweep from rest there does."""
    from hbgear.timedomain import sweep
    system = preset("miter7", alpha=0.55)
    pts = sweep(system, [1.2, 1.21]).points
    alone = sweep(system, [1.21]).points[0]
    assert pts[0].label == "unbounded" and pts[1].label == alone.label == "1/2"
    np.testing.assert_allclose(pts[1].state, alone.state, rtol=0, atol=1e-12)
