"""Gear trains with several meshes: the idler preset against its hand-derived
equations and an independent integration of the three-wheel model, the per-mesh
metrics and the train's impact state, the AFT FRC against brute-force sweeps, Hill
against the monodromy, shooting, continuation and the state map on two meshes."""
import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import hbgear
from hbgear import metrics
from hbgear.frc.driver import make_problem
from hbgear.hb.hill import hill
from hbgear.model import MeshInfo, Modulation, System
from hbgear.model.idler import IdlerParams
from hbgear.solve import solve
from hbgear.timedomain import SweepOptions, sweep

# FRC against the sweeps: the issue's acceptance tolerance on both meshes' extremes
ACCEPT = 2e-3


@pytest.fixture(scope="module")
def idler():
    return hbgear.preset("idler")


# ------------------------------------------------------------------ the model
def test_idler_equals_its_hand_derived_equations(idler):
    p = IdlerParams()
    s = idler
    assert s.ndof == 2 and s.dof_names == ("lam1", "lam2")
    assert [m.name for m in s.meshes] == ["lam1", "lam2"] and s.mesh is s.meshes[0]
    assert [m.dof for m in s.meshes] == [0, 1]
    # lam1'' = u1'' - u2'' - e1'', lam2'' = u2'' - u3'' - e2'' with u_i'' from the wheels
    n1 = np.array([1 / p.m1 + 1 / p.m2, -1 / p.m2])
    n2 = np.array([-1 / p.m2, 1 / p.m2 + 1 / p.m3])
    np.testing.assert_allclose(s.M, np.eye(2), atol=1e-14)
    np.testing.assert_allclose(s.K, 0, atol=1e-14)
    np.testing.assert_allclose(s.C, p.c * np.column_stack([n1, n2]), atol=1e-14)
    np.testing.assert_allclose(s.mean_force, [p.f_m / p.m1, p.f_m / p.m3], atol=1e-14)
    w = 1.7
    _, orders, fc, fs = s.excitation(w)
    # -e1'' = eps W^2 cos(W t), -e2'' = eps W^2 cos(W t - phi)
    np.testing.assert_allclose(fc, [[p.eps * w ** 2, p.eps * w ** 2 * np.cos(p.phi)]], atol=1e-14)
    np.testing.assert_allclose(fs, [[0, p.eps * w ** 2 * np.sin(p.phi)]], atol=1e-14)
    q = np.array([[1.3, -1.2], [0.2, 1.6]])
    tau = np.array([0.3, 1.1])
    k1 = 1 + p.alpha * np.cos(w * tau)
    k2 = 1 + p.alpha * np.cos(w * tau - p.phi)
    f = metrics.dead_zone
    want = (k1 * f(q[:, 0], p.b))[:, None] * n1 + (k2 * f(q[:, 1], p.b))[:, None] * n2
    np.testing.assert_allclose(s.nonlinear_force(q, tau, w), want, atol=1e-14)
    for m in s.meshes:
        assert m.b == p.b and m.f_m == p.f_m and m.xi_h == pytest.approx(p.c / 2)
    assert s.meshes[1].stiffness(tau, w) == pytest.approx(k2)


def test_idler_parameters_are_fields(idler):
    s = idler.replace(m2=0.8, phi=0.0)
    assert s.params == IdlerParams(m2=0.8, phi=0.0) and s.builder is hbgear.model.idler
    np.testing.assert_allclose(s.C[0], [0.1 * (1 + 1 / 0.8), -0.1 / 0.8])
    with pytest.raises(ValueError, match="m2 must be > 0"):
        idler.replace(m2=0.0)
    with pytest.raises(ValueError, match="unknown parameter"):
        idler.replace(m4=1.0)
    with pytest.raises(ValueError, match="mesh stiffness goes down"):
        idler.replace(alpha=1.2)


def _three_wheels(p, omega, u0, v0, t_end, t_eval):
    """The pinion-idler-gear train in its own three coordinates (the rigid rotation kept),
    with scipy's DOP853: shares nothing with hbgear but the equations."""
    def f(lam):
        return np.where(lam > p.b, lam - p.b, np.where(lam < -p.b, lam + p.b, 0.0))

    def rhs(t, y):
        u, v = y[:3], y[3:]
        e1, e2 = p.eps * np.cos(omega * t), p.eps * np.cos(omega * t - p.phi)
        de1, de2 = -omega * p.eps * np.sin(omega * t), -omega * p.eps * np.sin(omega * t - p.phi)
        l1, l2 = u[0] - u[1] - e1, u[1] - u[2] - e2
        d1, d2 = v[0] - v[1] - de1, v[1] - v[2] - de2
        F1 = (1 + p.alpha * np.cos(omega * t)) * f(l1) + p.c * d1
        F2 = (1 + p.alpha * np.cos(omega * t - p.phi)) * f(l2) + p.c * d2
        a = [(p.f_m - F1) / p.m1, (F1 - F2) / p.m2, (F2 - p.f_m) / p.m3]
        return np.concatenate([v, a])
    sol = solve_ivp(rhs, (0, t_end), np.concatenate([u0, v0]), method="DOP853", rtol=1e-11,
                    atol=1e-12, t_eval=t_eval, max_step=0.05)
    u = sol.y[:3]
    e1, e2 = p.eps * np.cos(omega * sol.t), p.eps * np.cos(omega * sol.t - p.phi)
    return np.vstack([u[0] - u[1] - e1, u[1] - u[2] - e2])


def test_idler_trajectory_equals_the_three_wheel_integration(idler):
    p, w = IdlerParams(), 1.3
    lam0, dlam0 = np.array([1.2, 0.9]), np.array([0.05, -0.1])
    # a three-wheel state with these mesh coordinates at t = 0 (u3 = 0, e_j(0) known)
    e0 = np.array([p.eps, p.eps * np.cos(p.phi)])
    de0 = np.array([0.0, w * p.eps * np.sin(p.phi)])
    u = np.array([lam0[0] + e0[0] + lam0[1] + e0[1], lam0[1] + e0[1], 0.0])
    v = np.array([dlam0[0] + de0[0] + dlam0[1] + de0[1], dlam0[1] + de0[1], 0.0])
    T = 2 * np.pi / w
    tau = np.linspace(0, 6 * T, 61)
    ref = _three_wheels(p, w, u, v, tau[-1], tau)
    tr = hbgear.simulate(idler, w, np.concatenate([lam0, dlam0]), periods=6, samples_per_period=10)
    np.testing.assert_allclose(tr.tau, tau, atol=1e-12)
    np.testing.assert_allclose(tr.x[:, :2].T, ref, atol=2e-8)


# ------------------------------------------------------------------ the metrics
def test_train_state_is_the_most_severe_mesh():
    assert metrics.train_state(["0", "0"]) == "0"
    assert metrics.train_state(["0", "0*"]) == "0*"
    assert metrics.train_state(["1", "0*"]) == "1"
    assert metrics.train_state(["1*", "1"]) == "1*"
    assert metrics.train_state(["2", "0"]) == "2"
    with pytest.raises(ValueError, match="impact states must be among"):
        metrics.train_state(["3"])
    with pytest.raises(ValueError, match="at least one mesh"):
        metrics.train_state([])


def _two_mesh():
    """A linear 2-DOF model with two meshes (the metrics read only the samples)."""
    meshes = (MeshInfo(0, 1.0, 0.1, 0.0), MeshInfo(1, 1.0, 0.1, 0.0, name="lam2"))
    return System(np.eye(2), np.zeros((2, 2)), np.eye(2), (), [0, 0], meshes=meshes)


@pytest.mark.parametrize("mean2, state2, train", [(1.5, "0", "0"), (0.8, "1", "1"),
                                                   (-1.0, "2", "2")])
def test_model_metrics_per_mesh_and_the_train(mean2, state2, train):
    s = _two_mesh()
    w, N = 1.0, 400
    tau = 2 * np.pi * np.arange(N + 1) / N
    lam1, lam2 = 1.5 + 0.3 * np.cos(tau), mean2 + 0.3 * np.cos(tau)
    x = np.column_stack([lam1, lam2, -0.3 * np.sin(tau), -0.3 * np.sin(tau)])
    m = metrics.model_metrics(s.meshes, tau, x, omega=w, period=1)
    assert [r.impact_state for r in m.meshes] == ["0", state2]
    assert m.impact_state == train and m.label == f"{train}/1"
    assert m.lam_min == pytest.approx(1.2, abs=1e-7)                   # the first mesh's
    assert m.meshes[1].lam_min == pytest.approx(mean2 - 0.3, abs=1e-7)
    assert m.meshes[1].lam_max == pytest.approx(mean2 + 0.3, abs=1e-7)
    if mean2 == 0.8:    # 0.8 + 0.3 cos(theta) < b = 1 where cos(theta) < 2/3
        assert m.meshes[1].nmdc == pytest.approx(1 - np.arccos(2 / 3) / np.pi, abs=1e-6)
        assert m.meshes[0].nmdc == 0.0
    recs = m.to_dict()["meshes"]
    assert [sorted(r) for r in recs] == [sorted(metrics.MESH_KEYS)] * 2


def test_system_meshes_and_mesh_agree():
    one = hbgear.preset("spur1dof")
    assert one.meshes == (one.mesh,)
    two = _two_mesh()
    assert two.mesh is two.meshes[0]
    with pytest.raises(ValueError, match="reads DOF 2"):
        System(np.eye(2), np.zeros((2, 2)), np.eye(2), (), [0, 0],
               meshes=(MeshInfo(0, 1.0, 0.1, 0.0), MeshInfo(2, 1.0, 0.1, 0.0)))
    with pytest.raises(ValueError, match="mesh 1 .* stay > 0|stay > 0.*mesh 1"):
        System(np.eye(2), np.zeros((2, 2)), np.eye(2), (), [0, 0],
               meshes=(MeshInfo(0, 1.0, 0.1, 0.0),
                       MeshInfo(1, 1.0, 0.1, 0.0, Modulation(0.5, ((1, 0.7, 0.0),)))))
    with pytest.raises(ValueError, match="first of meshes"):
        System(np.eye(2), np.zeros((2, 2)), np.eye(2), (), [0, 0],
               mesh=MeshInfo(1, 1.0, 0.1, 0.0), meshes=(MeshInfo(0, 1.0, 0.1, 0.0),))


# ------------------------------------------------------------------ the engines
def test_sweep_points_carry_both_meshes(idler):
    r = sweep(idler, [1.0, 2.3], options=SweepOptions(transient=300, transient_next=300))
    p1, p2 = r.points
    assert p1.period == 1 and len(p1.meshes) == 2
    d = json.loads(json.dumps(p1.to_dict()))
    assert d["meshes"][0]["lam_min"] == d["lam_min"] and d["meshes"][0]["nmdc"] == d["nmdc"]
    # the second mesh against the samples of an independent simulation of the orbit
    T = 2 * np.pi
    tr = hbgear.simulate(idler, 1.0, p1.state, periods=1, samples_per_period=2000)
    lam2 = tr.x[:, 1]
    assert d["meshes"][1]["lam_min"] == pytest.approx(lam2.min(), abs=1e-5)
    assert d["meshes"][1]["lam_max"] == pytest.approx(lam2.max(), abs=1e-5)
    assert d["meshes"][1]["nmdc"] == pytest.approx(np.mean(np.abs(lam2[:-1]) < 1.0), abs=2e-3)
    assert tr.tau[-1] == pytest.approx(T)
    states = [m["impact_state"] for m in d["meshes"]]
    assert d["impact_label"] == metrics.train_state(states)
    # not periodic (past the Neimark-Sacker point near Omega = 2.16): extremes, no duty
    assert p2.period == 0 and len(p2.meshes) == 2 and p2.meshes[1]["nmdc"] is None
    assert p2.meshes[0]["lam_min"] == p2.lam_min
    assert p2.impact_state == int(metrics.train_state(m["impact_state"] for m in p2.meshes)[0])


def _hb_at(problem, guess, w):
    """The AFT solution at exactly ``w`` from the full harmonic vector ``guess``."""
    out = solve(lambda X: problem.residual(X, w)[:2], problem.restrict(guess), jac=True)
    assert out.success
    return out.x


def _near(res, w):
    """The index of the FRC point nearest ``w`` on each segment bracketing it."""
    out = []
    for i in range(res.omega.size - 1):
        a, c = res.omega[i], res.omega[i + 1]
        if res.branch[i] == res.branch[i + 1] and min(a, c) <= w <= max(a, c) \
                and (res.stable[i] or res.stable[i + 1]):
            out.append(i if abs(a - w) <= abs(c - w) else i + 1)
    return out


def _frc_against_sweeps(system, lo, hi, count, transient):
    """Every period-1 point of the sweeps up and down against the stable AFT solutions
    there (each solved at exactly the sweep's Omega from the nearest FRC point): both
    meshes' lam_min and lam_max to ACCEPT."""
    res = hbgear.frequency_response(system, (lo, hi))
    problem = make_problem(system, "aft", res.harmonics)
    grid = np.linspace(lo, hi, count)
    opts = SweepOptions(transient=transient, transient_next=transient)
    checked, worst = 0, 0.0
    for direction in ("up", "down"):
        for p in sweep(system, grid, direction=direction, options=opts).points:
            if p.period != 1:
                continue
            want = np.array([[m["lam_min"], m["lam_max"]] for m in p.meshes])
            errs = []
            for i in _near(res, p.omega):
                X = _hb_at(problem, res.X[i], p.omega)
                if not hill(problem, X, p.omega).stable:
                    continue
                got = np.array([problem.extrema(X, dof=m.dof) for m in system.meshes])
                errs.append(np.max(np.abs(got - want)))
            assert errs, f"no stable FRC solution at Omega = {p.omega} ({direction})"
            assert min(errs) <= ACCEPT, (direction, p.omega, errs)
            checked, worst = checked + 1, max(worst, min(errs))
    return res, checked, worst


def test_idler_aft_frc_matches_the_sweeps_on_both_meshes(idler):
    res, checked, worst = _frc_against_sweeps(idler, 0.8, 1.6, 5, 300)
    assert checked == 10, worst
    assert len(res.meshes) == 2 and all(len(v) == res.omega.size for v in res.meshes[1].values())
    np.testing.assert_array_equal(res.meshes[0]["lam_min"], res.lam_min)


@pytest.mark.slow
def test_idler_aft_frc_matches_the_sweeps_over_the_whole_range(idler):
    res, checked, worst = _frc_against_sweeps(idler, 0.3, 3.0, 55, 600)
    print(f"{checked} sweep points, worst difference {worst:.2e}")
    assert checked >= 60
    ns = [sp for sp in res.special_points if sp.kind == "ns"]
    assert ns and 2.1 < ns[0].p < 2.25        # the sweeps turn quasi-periodic there


@pytest.mark.parametrize("w", [0.6, 1.5])
def test_idler_monodromy_and_hill_multipliers_agree(idler, w):
    problem = make_problem(idler, "aft", 15)
    res = hbgear.frequency_response(idler, (0.5, 1.7))
    X = _hb_at(problem, res.X[int(np.argmin(np.abs(res.omega - w)))], w)
    mh = hill(problem, X, w).multipliers
    q, dq = problem.reconstruct(X, np.array([0.0]), w)
    orbit = hbgear.periodic_orbit(idler, w, guess=np.concatenate([q[0], dq[0]]))
    assert orbit.success and orbit.stable
    np.testing.assert_allclose(np.sort_complex(mh), np.sort_complex(orbit.multipliers), atol=1e-4)
    for mesh, m in zip(idler.meshes, orbit.metrics.meshes):
        np.testing.assert_allclose(problem.extrema(X, dof=mesh.dof), (m.lam_min, m.lam_max),
                                   atol=1e-5)


def test_idler_df_frc_and_the_frc_file_keep_the_meshes(idler, tmp_path):
    res = hbgear.frequency_response(idler, (1.0, 1.4), method="df")
    assert res.success and len(res.meshes) == 2
    lo = np.array(res.meshes[1]["lam_min"])
    assert np.all(lo == res.mesh_lam_min[:, 1])
    combined = [int(metrics.train_state(s)[0]) for s in
                zip(res.meshes[0]["impact_state"], res.meshes[1]["impact_state"])]
    assert res.impact_state.tolist() == combined
    back = hbgear.FRCResult.load(res.save(tmp_path / "idler.json"))
    assert back.meshes == json.loads(json.dumps(res.meshes))


def test_idler_continuation_and_its_grazing(idler):
    br = hbgear.continue_orbit(idler, 0.9, 1.1)
    assert br.success and br.p[-1] == pytest.approx(1.1)
    labels = set(br.label)
    assert labels <= {"0/1", "0*/1", "1*/1", "1/1"}
    # the label is the train's: at least the worse of the two meshes' states
    for i in (0, len(br.p) - 1):
        o = hbgear.periodic_orbit(idler, br.p[i], guess=br.x[i])
        assert br.label[i] == o.label == f"{o.metrics.impact_state}/1"
        assert o.metrics.impact_state == metrics.train_state(
            m.impact_state for m in o.metrics.meshes)


def test_idler_state_maps_label_the_train(idler):
    omega, alpha = (0.9, 1.0, 1.1), (0.1, 0.2)
    sm = hbgear.state_map(idler, ("omega", omega), ("alpha", alpha))
    assert sm.success and sm.label.shape == (2, 3)
    for i, a in enumerate(alpha):
        pts = sweep(idler.replace(alpha=a), omega, options=SweepOptions(transient=400)).points
        assert [p.label for p in pts] == sm.label[i].tolist()
    hb = hbgear.state_map(idler, ("omega", omega), ("alpha", alpha), method="harmonic_balance")
    assert hb.success and all(lab.startswith("1/") for lab in hb.label.ravel())


def test_idler_neimark_sacker_point_by_shooting_and_by_hill(idler):
    from hbgear.frc import FRCOptions
    br = hbgear.continue_orbit(idler, 2.0, 2.3)
    kinds = {sp.kind: sp.p for sp in br.special_points}
    assert set(kinds) == {"grazing", "ns"}, br.special_points
    hb = hbgear.frequency_response(idler, (2.0, 2.3), options=FRCOptions(locate_stability=1e-4))
    hkinds = {sp.kind: sp.p for sp in hb.special_points}
    assert hkinds["ns"] == pytest.approx(kinds["ns"], abs=1e-3)
    # the grazing of the first mesh's lam_min at +b, by both methods
    assert hkinds["grazing"] == pytest.approx(kinds["grazing"], abs=1e-3)


def test_the_frc_marks_the_grazing_of_the_second_mesh(idler):
    res = hbgear.frequency_response(idler, (0.6, 0.8))
    second = [sp for sp in res.special_points if sp.kind == "grazing" and sp.data.get("mesh") == 1]
    assert second
    # on a train every grazing point names its mesh (the first mesh's too), as on a branch
    assert all(sp.data["mesh"] in (0, 1) for sp in res.special_points if sp.kind == "grazing")
    for sp in second:
        i = sp.index
        lo = res.mesh_lam_min[i:i + 2, 1] - 1.0
        assert lo[0] * lo[1] <= 0 and sp.bracket[0] <= sp.p <= sp.bracket[1]


def test_the_frc_duty_coefficients_per_mesh_match_the_reconstructed_signal(idler):
    res = hbgear.frequency_response(idler, (0.9, 1.1))
    problem = make_problem(idler, "aft", res.harmonics)
    for i in (0, res.omega.size // 2, res.omega.size - 1):
        w = res.omega[i]
        tau = np.linspace(0, 2 * np.pi / w, 40001)
        q, _ = problem.reconstruct(problem.restrict(res.X[i]), tau, w)
        for j, mesh in enumerate(idler.meshes):
            inside = np.mean(np.abs(q[:-1, mesh.dof]) < mesh.b)       # the duty by counting
            assert res.meshes[j]["nmdc"][i] == pytest.approx(inside, abs=1e-4)
            assert res.meshes[j]["lam_min"][i] == pytest.approx(q[:, mesh.dof].min(), abs=1e-7)
