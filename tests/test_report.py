"""The explorer page (hbgear.report) without a browser: self-contained, the data it holds
equal to the store's and the files', its orbits solved again equal to the map's cells,
its size, and the refused inputs."""
import dataclasses
import json
import re

import numpy as np
import pytest

from hbgear.cli import main
from hbgear.frc import FRCResult
from hbgear.maps import load_map
from hbgear.maps.store import read_manifest
from hbgear.model import preset
from hbgear.report import ORBIT_SAMPLES, write_report
from hbgear.report.cells import choose_cells, parse_cells
from hbgear.report.sources import model_from_manifest, parse_repr

from report_inputs import close, inputs, page_data


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    return inputs(tmp_path_factory)


@pytest.fixture(scope="module")
def map_page(files, tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "map.html"
    res = write_report(files["map"], out, cells="omega=1.43,alpha=0.28")
    return res, out, page_data(out), load_map(files["map"])


def test_page_is_self_contained(map_page, files, tmp_path):
    res, out, _, _ = map_page
    pages = [out]
    for kind in ("frc", "sweep"):
        pages.append(tmp_path / f"{kind}.html")
        write_report(files[kind], pages[-1])
    for path in pages:
        text = open(path, encoding="utf-8").read()
        assert not re.search(r"https?://", text), path
        assert not re.search(r"<(script|img|iframe|link)[^>]*\s(src|href)\s*=", text, re.I), path
        assert "fetch(" not in text and "XMLHttpRequest" not in text and "import(" not in text
        assert "Content-Security-Policy" in text and "default-src 'none'" in text
        assert text.count("<script") == 3          # the data, the drawing and the pages, inline
    assert res.success and res.kind == "map" and res.bytes == out.stat().st_size


def test_map_data_equals_the_store(map_page):
    _, _, d, sm = map_page
    assert (d["nx"], d["ny"]) == (sm.x.size, sm.y.size)
    assert d["x"] == sm.x.tolist() and d["y"] == sm.y.tolist()
    assert [d["labels"][k] for k in d["label"]] == sm.label.ravel().tolist()
    flat = sm.label.ravel().tolist()              # the legend: most frequent first, counted
    assert d["label_counts"] == [flat.count(lab) for lab in d["labels"]]
    assert d["label_counts"] == sorted(d["label_counts"], reverse=True)
    assert d["period"] == sm.period.ravel().tolist() and d["impact"] == sm.impact.ravel().tolist()
    for key in ("nmdc", "bmdc", "dlc", "lam_min", "lam_max"):
        assert close(d[key], getattr(sm, key)), key
    special = [(sp["kind"], sp["omega"], float(sm.y[i])) for i, row in
               enumerate(sm.special_points) for sp in row]
    assert [(s["kind"], s["x"], s["y"]) for s in d["special"]] == special
    assert d["b"] == preset("miter7").mesh.b


def test_orbits_equal_the_cells(map_page):
    """Each orbit solved again from the stored state is the map's cell: its label,
    period and metrics, its samples cover P periods and its multipliers are 2n."""
    res, _, d, sm = map_page
    assert res.orbits == len(d["orbits"]) > 0
    n2 = sm.state.shape[-1]
    for o in d["orbits"]:
        i, j = o["i"], o["j"]
        assert o["period"] == sm.period[i, j] and o["label"] == sm.label[i, j]
        assert len(o["lam"]) == len(o["dlam"]) == o["period"] * ORBIT_SAMPLES + 1
        assert len(o["mu"]) == n2 and o["stable"] and o["max_mu"] <= 1 + 1e-6
        for key in ("nmdc", "lam_min", "lam_max", "dlc"):
            assert abs(o[key] - getattr(sm, key)[i, j]) <= 1e-5 * (1 + abs(o[key])), key
        # the samples start on the stored state: lam(0) is its mesh coordinate
        assert abs(o["lam"][0] - sm.state[i, j, preset("miter7").mesh.dof]) <= 1e-5
        assert o["lam"][0] == pytest.approx(o["lam"][-1], abs=1e-5)   # periodic
    labels = {o["label"] for o in d["orbits"]}
    periodic = {lab for lab, p in zip(sm.label.ravel(), sm.period.ravel()) if p > 0}
    assert labels == periodic                   # every label has its representative


def test_requested_cells(map_page, files, tmp_path):
    _, _, d, sm = map_page
    i, j = int(np.argmin(np.abs(sm.y - 0.28))), int(np.argmin(np.abs(sm.x - 1.43)))
    rec = [o for o in d["orbits"] if (o["i"], o["j"]) == (i, j)]
    if sm.period[i, j] > 0:
        assert rec and "requested" in rec[0]["reasons"]
    # only the requested ones with orbits=0; a cell without an orbit is listed as failed
    qp = [(a, b) for a, b in zip(*np.nonzero(sm.period == 0))][0]
    text = f"omega={sm.x[qp[1]]},alpha={sm.y[qp[0]]};omega={sm.x[j]},alpha={sm.y[i]}"
    res = write_report(files["map"], tmp_path / "two.html", cells=text, orbits=0)
    d2 = page_data(tmp_path / "two.html")
    assert res.orbits == int(sm.period[i, j] > 0) and res.failed == 1
    assert [(f["i"], f["j"]) for f in d2["failed"]] == [tuple(int(v) for v in qp)]


def test_budget_and_choice(map_page):
    _, _, _, sm = map_page
    for budget in (0, 3, 10, 1000):
        chosen = choose_cells(sm, budget)
        assert len(chosen) <= budget
        assert all(sm.period[c] > 0 for c in chosen)
    chosen = choose_cells(sm, 1000)
    reasons = {r for rs in chosen.values() for r in rs}
    assert {"min nmdc", "max dlc", "sub-grid"} <= reasons
    assert any(r.startswith("next to ") for r in reasons)
    assert len(chosen) == int((sm.period > 0).sum())      # a large budget takes every orbit


def test_cells_and_orbits_refused(files, tmp_path):
    out = tmp_path / "r.html"
    for cells, word in (("omega=9,alpha=0.2", "outside"), ("omega=1.5", "alpha"),
                        ("omega=1.5,zeta=0.1", "alpha"), ("omega=x,alpha=0.2", "not a number"),
                        ("omega 1.5", "name=value")):
        with pytest.raises(ValueError, match="cells") as err:
            write_report(files["map"], out, cells=cells)
        assert word in str(err.value)
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="orbits"):
            write_report(files["map"], out, orbits=bad)
    assert parse_cells([{"omega": 1, "alpha": 0.2}]) == [{"omega": 1.0, "alpha": 0.2}]


def test_sources_refused(files, tmp_path):
    out = tmp_path / "r.html"
    with pytest.raises(ValueError, match="does not exist"):
        write_report(tmp_path / "nothing.json", out)
    with pytest.raises(ValueError, match="not a map store"):
        write_report(tmp_path, out)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"hello": 1}))
    with pytest.raises(ValueError, match="neither a map store"):
        write_report(other, out)
    other.write_text("{not json")
    with pytest.raises(ValueError, match="not a readable JSON"):
        write_report(other, out)
    import shutil
    part = tmp_path / "part"
    shutil.copytree(files["map"], part)
    (part / "row_000002.npz").unlink()
    with pytest.raises(ValueError, match="misses rows"):
        write_report(part, out)
    csv = tmp_path / "frc.csv"
    FRCResult.load(files["frc"]).to_csv(csv)
    with pytest.raises(ValueError, match="CSV file"):
        write_report(csv, out)
    with pytest.raises(ValueError, match="source must be a path"):
        write_report(3, out)
    with pytest.raises(ValueError, match="out"):
        write_report(files["frc"], tmp_path / "missing" / "r.html")
    with pytest.raises(ValueError, match="out"):
        write_report(files["frc"], tmp_path)
    with pytest.raises(ValueError, match="cells and orbits apply to map stores"):
        write_report(files["frc"], out, orbits=3)


def test_manifest_model_and_safe_repr(files):
    m = read_manifest(files["map"])
    model, options = model_from_manifest(m)
    assert model.params == preset("miter7").params
    assert options.cpnf.shooting.transient == 600
    for text in ("__import__('os').system('true')", "open('x')", "GearParams.__class__",
                 "(lambda: 1)()"):
        with pytest.raises(ValueError):
            parse_repr(text)
    assert np.isnan(parse_repr("nan")) and parse_repr("(1, -2.5, 'a')") == (1, -2.5, "a")


def test_frc_page_equals_the_file(files, tmp_path):
    res = write_report(files["frc"], tmp_path / "frc.html")
    d = page_data(tmp_path / "frc.html")
    f = FRCResult.load(files["frc"])
    assert res.kind == "frc" and res.orbits == 0
    assert close(d["omega"], f.omega, 1e-9) and d["stable"] == f.stable.tolist()
    assert close(d["lam_min"], f.lam_min) and close(d["lam_max"], f.lam_max)
    for k in range(f.n):
        assert close(d["amplitude"][k], f.amplitude[:, k])
    assert close(d["X"], f.X, 1e-7)
    assert [(s["kind"], s["index"]) for s in d["special"]] == \
        [(s.kind, s.index) for s in f.special_points]
    assert d["lam_dof"] == 0 and d["harmonics"] == 5 and d["b"] == f.b


def test_lam_is_found_among_the_dofs(files):
    """Without a DOF named lam, the DOF whose rebuilt extremes match lam_min/lam_max."""
    from hbgear.report.curvedata import lam_dof

    f = FRCResult.load(files["frc"])
    n = f.n
    X = f.X.reshape(f.omega.size, -1, n)
    kept = {k.name: getattr(f, k.name) for k in dataclasses.fields(f) if k.init}
    g = FRCResult(**{**kept, "X": np.concatenate([0.5 * X, X], axis=2).reshape(
        f.omega.size, -1), "dof_names": ("a", "b")})
    assert lam_dof(g) == 1


def test_sweep_page_equals_the_file(files, tmp_path):
    write_report(files["sweep"], tmp_path / "sweep.html")
    d = page_data(tmp_path / "sweep.html")
    rows = json.load(open(files["sweep"]))["points"]
    assert [p["omega"] for p in d["points"]] == [r["omega"] for r in rows]
    assert [p["label"] for p in d["points"]] == [r["label"] for r in rows]
    assert all(close(p["poincare"], r["poincare"]) for p, r in zip(d["points"], rows))


def test_cli_report(files, tmp_path, capsys):
    out = tmp_path / "cli.html"
    assert main(["report", str(files["map"]), "--out", str(out), "--orbits", "4", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["kind"] == "map" and summary["orbits"] <= 4 and summary["bytes"] > 0
    assert main(["report", str(files["frc"]), "--out", str(out)]) == 0
    assert "frc report" in capsys.readouterr().out
    with pytest.raises(SystemExit) as err:
        main(["report", str(files["map"]), "--out", str(out), "--cells", "omega=9,alpha=0.2"])
    assert err.value.code == 2
    assert "--cells" in capsys.readouterr().err


def test_page_size_stays_bounded(map_page):
    res, _, d, sm = map_page
    per_orbit = max(len(json.dumps(o)) for o in d["orbits"])
    assert res.bytes < 1e6 and per_orbit < 4e4 * max(1, int(sm.period.max()))


def test_harmonic_balance_and_parameter_planes(tmp_path):
    """An n/I map (no stored state: orbits from a transient) and a plane without omega."""
    hb, ab = tmp_path / "hb", tmp_path / "ab"
    assert main(["map", "--preset", "miter7", "--method", "harmonic_balance", "--plane",
                 "omega:alpha", "--grid", "1.3:1.6:4,0.1:0.2:2", "--out", str(hb),
                 "--quiet"]) == 0
    assert main(["map", "--preset", "miter7", "--plane", "alpha:b", "--set", "omega=1.5",
                 "--grid", "0.1:0.3:3,0.8:1.0:2", "--out", str(ab), "--quiet"]) == 0
    res = write_report(hb, tmp_path / "hb.html")
    d, sm = page_data(tmp_path / "hb.html"), load_map(hb)
    assert d["method"] == "harmonic_balance" and d["n"] == sm.n.ravel().tolist()
    assert res.orbits == len(d["orbits"]) == int((sm.n > 0).sum())
    assert any("transient from rest" in note for note in d["notes"])
    assert all(o["started"] == "transient from rest" and o["stable"] for o in d["orbits"])
    res = write_report(ab, tmp_path / "ab.html")
    d, sm = page_data(tmp_path / "ab.html"), load_map(ab)
    assert (d["x_name"], d["y_name"]) == ("alpha", "b") and res.orbits == sm.label.size
    for o in d["orbits"]:          # solved at omega = 1.5, with the cell's alpha and b
        assert o["omega"] == 1.5 and o["label"] == sm.label[o["i"], o["j"]]
        assert abs(o["lam_min"] - sm.lam_min[o["i"], o["j"]]) < 1e-5


def test_a_model_that_cannot_be_rebuilt(files, tmp_path):
    """A store whose builder is not the package's: the page holds the cells, no orbits,
    and says why; passing the model gives the orbits back."""
    import shutil

    store = tmp_path / "store"
    shutil.copytree(files["map"], store)
    m = json.loads((store / "manifest.json").read_text())
    m["model"]["builder"] = "mypackage.my_gear"
    (store / "manifest.json").write_text(json.dumps(m))
    res = write_report(store, tmp_path / "r.html")
    d = page_data(tmp_path / "r.html")
    assert res.orbits == 0 and d["orbits"] == [] and len(d["label"]) == 30
    assert any("not one of the package's" in note for note in res.notes)
    res = write_report(store, tmp_path / "r.html", model=preset("miter7"), orbits=3)
    assert res.orbits == 3


def test_bifurcation_curves_are_passed_on(map_page):
    """Continued bifurcation curves, where a map holds them, become the page's polylines."""
    from types import SimpleNamespace

    from hbgear.report.mapdata import cell_data

    _, _, _, sm = map_page
    assert cell_data(sm)["curves"] == []
    curve = {"kind": "pd", "omega": [1.3, 1.35, 1.4], "alpha": [0.1, 0.2, 0.3]}
    other = SimpleNamespace(kind="sn", x=np.array([1.5, 1.6]), y=np.array([0.4, 0.45]))
    got = cell_data(sm, [curve, other, {"kind": "ns", "omega": [1.3]}])["curves"]
    assert got == [dict(kind="pd", x=[1.3, 1.35, 1.4], y=[0.1, 0.2, 0.3]),
                   dict(kind="sn", x=[1.5, 1.6], y=[0.4, 0.45])]
