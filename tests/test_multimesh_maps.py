"""Every mesh of a gear train in the continuation and the state maps: the idler train's
second mesh grazing where the first does not, located by the continuation and checked
against an independent integration of the three-wheel model; the per-mesh map fields
against shooting solves at the cells; stores written before the per-mesh fields; the
JSON of ``hbgear continue`` and ``hbgear map``, and ``hbgear plot --mesh``."""
import json

import numpy as np
import pytest

import hbgear
from hbgear.cli import main
from hbgear.maps import MapOptions, load_map
from hbgear.maps.store import RowStore, read_manifest
from hbgear.metrics import MESH_KEYS
from hbgear.model.idler import IdlerParams
from test_multimesh import _three_wheels

# On 0.72 <= Omega <= 0.738 the period-1 orbit of the idler preset has lam1 > b throughout
# while lam2's minimum falls through +b (near Omega = 0.735; the AFT FRC puts it there too).
LO, HI = 0.72, 0.738
OMEGAS = (0.72, 0.73, 0.74)      # a one-row map across that grazing


@pytest.fixture(scope="module")
def idler():
    return hbgear.preset("idler")


@pytest.fixture(scope="module")
def branch(idler):
    return hbgear.continue_orbit(idler, LO, HI)


@pytest.fixture(scope="module")
def store(idler, tmp_path_factory):
    path = tmp_path_factory.mktemp("idlermap") / "store"
    sm = hbgear.state_map(idler, ("omega", OMEGAS), ("alpha", (0.2,)), store=path)
    return path, sm


# ------------------------------------------------------------------ continuation
def test_the_continuation_locates_the_grazing_of_the_second_mesh(branch):
    assert branch.success
    lam_min = branch.mesh_array("lam_min")
    assert lam_min.shape == (len(branch), 2)
    assert np.all(lam_min[:, 0] > 1.0)                      # the first mesh never grazes
    assert lam_min[0, 1] > 1.0 > lam_min[-1, 1]             # the second one does
    np.testing.assert_array_equal(lam_min[:, 0], branch.lam_min)
    (sp,) = [s for s in branch.special_points if s.kind == "grazing"]
    assert sp.data["mesh"] == 1 and sp.data["extreme"] == "lam_min" and sp.data["boundary"] == "+b"
    assert sp.data["located"] and LO < sp.p < HI


def test_the_located_grazing_against_the_three_wheel_integration(branch):
    """At the located Omega the orbit from the located state, integrated by scipy in the
    three wheels' own coordinates, is periodic and its lam2 touches +b (to 1e-6)."""
    (sp,) = [s for s in branch.special_points if s.kind == "grazing"]
    p, w = IdlerParams(), sp.p
    lam0, dlam0 = sp.x[:2], sp.x[2:]
    e0 = np.array([p.eps, p.eps * np.cos(p.phi)])            # e_j(0), e_j'(0)
    de0 = np.array([0.0, w * p.eps * np.sin(p.phi)])
    u = np.array([lam0[0] + e0[0] + lam0[1] + e0[1], lam0[1] + e0[1], 0.0])
    v = np.array([dlam0[0] + de0[0] + dlam0[1] + de0[1], dlam0[1] + de0[1], 0.0])
    T = 2 * np.pi / w
    tau = np.linspace(0.0, T, 20001)
    lam = _three_wheels(p, w, u, v, T, tau)
    assert np.max(np.abs(lam[:, -1] - lam0)) < 1e-6            # the orbit closes
    assert lam[1].min() == pytest.approx(p.b, abs=1e-6)      # (5.7e-10 measured)
    assert lam[0].min() > p.b + 1e-3


def test_branch_points_carry_every_mesh(idler, branch):
    for i in (0, len(branch) - 1):
        o = hbgear.periodic_orbit(idler, branch.p[i], guess=branch.x[i])
        for rec, m in zip(branch.meshes[i], o.metrics.meshes):
            assert set(rec) == set(MESH_KEYS) and rec["impact_state"] == m.impact_state
            for key in ("lam_min", "lam_max", "nmdc", "bmdc", "dlc"):
                assert rec[key] == pytest.approx(getattr(m, key), rel=1e-6, abs=1e-7)
    d = json.loads(json.dumps(branch.to_dict()))
    assert len(d["meshes"]) == len(branch) and all(len(pt) == 2 for pt in d["meshes"])


def test_single_mesh_branches_keep_their_output(tmp_path):
    br = hbgear.continue_orbit(hbgear.preset("miter7"), 1.40, 1.45)
    assert all(len(pt) == 1 for pt in br.meshes)
    np.testing.assert_array_equal(br.mesh_array("lam_min")[:, 0], br.lam_min)
    np.testing.assert_array_equal(br.mesh_array("nmdc")[:, 0], br.nmdc)
    assert not any("mesh" in sp.data for sp in br.special_points)


# ------------------------------------------------------------------ state maps
def test_per_mesh_map_fields_equal_shooting_at_the_cells(idler, store):
    _, sm = store
    assert len(sm.meshes) == 2
    for j, w in enumerate(OMEGAS):
        o = hbgear.periodic_orbit(idler, w, guess=sm.state[0, j])
        assert o.label == sm.label[0, j]
        for k, m in enumerate(o.metrics.meshes):
            assert sm.mesh_field("impact_state", k)[0, j] == m.impact_state
            assert sm.mesh_field("impact", k)[0, j] == m.impact
            for key in ("lam_min", "lam_max", "nmdc", "bmdc", "dlc"):
                assert sm.mesh_field(key, k)[0, j] == pytest.approx(getattr(m, key), rel=1e-6,
                                                                    abs=1e-7)
    for key in ("lam_min", "nmdc", "dlc"):       # the map's own arrays are the first mesh's
        np.testing.assert_array_equal(sm.mesh_field(key, 0), getattr(sm, key))
    # the second mesh's impact state changes between the last two cells: a grazing of mesh 1
    (sp,) = sm.special_points[0]
    assert sp["kind"] == "grazing" and sp["mesh"] == 1 and sp["bracket"] == [0.73, 0.74]
    assert load_map(store[0]).meshes[1]["nmdc"].tolist() == sm.meshes[1]["nmdc"].tolist()


def test_located_map_grazing_of_the_second_mesh_matches_the_continuation(idler, branch):
    sm = hbgear.state_map(idler, ("omega", OMEGAS), ("alpha", (0.2,)),
                          options=MapOptions(locate=True))
    (sp,) = sm.special_points[0]
    (ref,) = [s for s in branch.special_points if s.kind == "grazing"]
    assert sp["mesh"] == 1 and sp["omega"] == pytest.approx(ref.p, abs=1e-6)


def test_a_store_without_per_mesh_fields_loads_and_resumes(idler, store, tmp_path):
    path, sm = store
    old = tmp_path / "old"
    m = read_manifest(path)
    m.pop("checksums")
    st = RowStore(old, m)
    for i in range(len(sm.y)):        # the rows as a store written before the fields holds them
        row = RowStore(path, m, resume=True).read(i)
        st.write(i, {k: v for k, v in row.items() if not k.startswith("mesh_") and k != "sp_mesh"})
    back = load_map(old)
    assert back.meshes == [] and back.labels() == sm.labels()
    np.testing.assert_array_equal(back.mesh_field("nmdc", 0), sm.nmdc)
    with pytest.raises(ValueError, match="no per-mesh fields"):
        back.mesh_field("nmdc", 1)
    assert all(c["meshes"] == [] for c in back.to_json_cells())
    assert "mesh" not in back.special_points[0][0]
    again = hbgear.state_map(idler, ("omega", OMEGAS), ("alpha", (0.2,)), store=old, resume=True)
    assert again.recomputed_rows == [] and again.label.tolist() == sm.label.tolist()
    fig = tmp_path / "old.png"
    with pytest.raises(SystemExit):          # no second mesh's fields in that store
        main(["plot", str(old), "--field", "nmdc", "--mesh", "1", "--out", str(fig)])
    assert main(["plot", str(old), "--field", "nmdc", "--mesh", "0", "--out", str(fig)]) == 0


# ------------------------------------------------------------------ command line
def test_continue_json_carries_the_meshes(capsys):
    assert main(["continue", "--preset", "idler", "--omega", f"{LO}:{HI}", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert len(d["meshes"]) == len(d["p"])
    assert all(len(pt) == 2 and set(pt[1]) == set(MESH_KEYS) for pt in d["meshes"])
    assert [sp["mesh"] for sp in d["special_points"] if sp["kind"] == "grazing"] == [1]


def test_map_json_and_plot_of_one_mesh(store, tmp_path, capsys):
    path, sm = store
    capsys.readouterr()
    assert main(["map", "--preset", "idler", "--grid", "0.72:0.74:3,0.2:0.2:1", "--out", str(path),
                 "--resume", "--json"]) == 0
    cells = json.loads(capsys.readouterr().out)
    assert [len(c["meshes"]) for c in cells] == [2, 2, 2]
    assert cells[-1]["meshes"][1]["impact_state"] == sm.mesh_field("impact_state", 1)[0, -1]
    assert cells[-1]["meshes"][1]["nmdc"] == pytest.approx(sm.mesh_field("nmdc", 1)[0, -1])
    fig = tmp_path / "m1.png"
    assert main(["plot", str(path), "--field", "nmdc", "--mesh", "1", "--out", str(fig),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["mesh"] == 1 and fig.exists()
    with pytest.raises(SystemExit):          # the train has two meshes
        main(["plot", str(path), "--field", "nmdc", "--mesh", "2", "--out", str(fig)])


def test_plotted_mesh_metric_is_that_mesh_s(store):
    from hbgear import plots
    _, sm = store
    ax = plots.metric_map(sm, "nmdc", mesh=1)
    (quad,) = [c for c in ax.collections if c.get_gid() == "metric_nmdc"]
    np.testing.assert_array_equal(np.ma.filled(quad.get_array(), np.nan).ravel(),
                                  sm.meshes[1]["nmdc"].ravel())
    assert "mesh 1" in ax.get_title()


def test_the_second_mesh_grazing_starts_no_first_mesh_locus(idler, store):
    """The grazing loci follow the first mesh: a map whose only special point is the second
    mesh's grazing gets no boundary curve from it (it would trace lam1's grazing instead)."""
    from hbgear.maps.curves import map_curves
    _, sm = store
    assert [sp["mesh"] for sp in sm.special_points[0]] == [1]
    assert map_curves(idler, sm) == []
