"""The ``map`` and ``plot`` sub-commands (hbgear.cli.maps) and the map plots of hbgear.plots."""
import json
import sys

import numpy as np
import pytest

pytest.importorskip("matplotlib")

import matplotlib.pyplot as plt  # noqa: E402

from hbgear import plots  # noqa: E402
from hbgear.maps import StateMap  # noqa: E402
from hbgear.cli import main, make_parser  # noqa: E402
from hbgear.cli.maps import add_map_parser, add_plot_parser  # noqa: E402

GRID = "1.3:1.6:3,0.1:0.3:2"          # 3 x 2 cells of the cpnf plane
KEYS = {"omega", "alpha", "label", "period", "impact_state", "nmdc", "bmdc", "dlc"}
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("maps") / "store"
    assert main(["map", "--preset", "cpnf", "--plane", "omega:alpha", "--grid", GRID,
                 "--method", "cpnf", "--workers", "2", "--out", str(path), "--quiet"]) == 0
    return path


def test_parsers_register_on_any_subparsers():
    import argparse
    parser = argparse.ArgumentParser(prog="x")
    sub = parser.add_subparsers(dest="command")
    add_map_parser(sub)
    add_plot_parser(sub)
    args = parser.parse_args(["map", "--grid", GRID, "--out", "S", "--resume"])
    assert args.out == "S" and args.resume and args.plane == "omega:alpha" and args.workers == 1
    args = parser.parse_args(["plot", "S", "--field", "dlc", "--out", "f.png"])
    assert args.store == "S" and args.field == "dlc"


def test_map_json_one_object_per_cell(store, capsys):
    capsys.readouterr()
    assert main(["map", "--grid", GRID, "--out", str(store), "--resume", "--json"]) == 0
    out, err = capsys.readouterr()
    cells = json.loads(out)                  # stdout holds the JSON and nothing else
    assert isinstance(cells, list) and len(cells) == 6
    for c in cells:
        assert set(c) == KEYS | {"meshes"} and len(c["meshes"]) == 1
        assert isinstance(c["label"], str) and isinstance(c["period"], int)
        if c["label"] in ("QP", "C"):
            assert c["period"] == 0
    assert sorted({c["omega"] for c in cells}) == pytest.approx([1.3, 1.45, 1.6])
    assert sorted({c["alpha"] for c in cells}) == pytest.approx([0.1, 0.3])
    assert "rows" in err                     # progress on stderr (the rows from the store)


def test_store_of_the_old_method_name_resumes_and_loads(store, tmp_path, capsys):
    """The fixture's ``--method cpnf`` is stored as ``shooting``; a store whose manifest still
    says ``cpnf`` (written before the rename) resumes under the new name and loads as it."""
    import shutil

    from hbgear.maps import load_map
    from hbgear.maps.store import MANIFEST
    assert json.loads((store / MANIFEST).read_text())["method"] == "shooting"
    old = tmp_path / "old"
    shutil.copytree(store, old)
    manifest = json.loads((old / MANIFEST).read_text())
    (old / MANIFEST).write_text(json.dumps(dict(manifest, method="cpnf")))
    capsys.readouterr()
    assert main(["map", "--preset", "miter7", "--grid", GRID, "--method", "shooting",
                 "--out", str(old), "--resume", "--json", "--quiet"]) == 0
    resumed = json.loads(capsys.readouterr().out)
    assert main(["map", "--grid", GRID, "--out", str(store), "--resume", "--json", "--quiet"]) == 0
    assert resumed == json.loads(capsys.readouterr().out)
    sm = load_map(old)
    assert sm.method == "shooting" and sm.shape == (2, 3)


def test_map_help_names_the_methods_and_their_aliases(capsys):
    with pytest.raises(SystemExit):
        main(["map", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "{shooting,harmonic_balance}" in text
    assert "cpnf = shooting, hb = harmonic_balance" in text


def test_map_json_without_store_matches_store(store, capsys):
    capsys.readouterr()
    main(["map", "--grid", GRID, "--out", str(store), "--resume", "--json", "--quiet"])
    resumed = json.loads(capsys.readouterr().out)
    main(["map", "--grid", "1.3:1.6:3,0.1:0.1:1", "--json", "--quiet"])
    fresh = json.loads(capsys.readouterr().out)
    assert fresh == [c for c in resumed if c["alpha"] == pytest.approx(0.1)]


def test_plot_writes_png(store, tmp_path, capsys):
    for field in ("label", "nmdc", "bmdc", "dlc"):
        fig = tmp_path / f"{field}.png"
        assert main(["plot", str(store), "--field", field, "--out", str(fig)]) == 0
        assert fig.read_bytes()[:8] == PNG
    fig = tmp_path / "slice.png"
    assert main(["plot", str(store), "--slice", "0.2", "--out", str(fig)]) == 0
    assert fig.read_bytes()[:8] == PNG
    plt.close("all")


@pytest.mark.parametrize("argv, word", [
    (["map", "--grid", GRID], "--out"),                                 # existing store
    (["map", "--grid", "1.6:1.3:3,0.1:0.3:2"], "--grid"),               # reversed range
    (["map", "--grid", "1.3:1.6:0,0.1:0.3:2"], "--grid"),               # empty grid
    (["map", "--grid", "1.3:1.6:3"], "--grid"),                         # one axis only
    (["map", "--grid", GRID, "--plane", "omega:beta"], "--plane"),      # unknown name
    (["map", "--grid", "1.3:1.6:4000,0.1:0.3:4000"], "--force"),        # > 10^7 cells
    (["map", "--grid", GRID, "--workers", "0"], "--workers"),
    (["map", "--grid", GRID, "--method", "xyz"], "--method"),
    (["map", "--grid", GRID, "--resume", "--overwrite"], "--overwrite"),
])
def test_bad_map_input_exits_2(store, argv, word, capsys):
    if word == "--out":
        argv = argv + ["--out", str(store)]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert word in capsys.readouterr().err


def test_plot_bad_store_exits_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["plot", str(tmp_path / "nothing"), "--out", str(tmp_path / "f.png")])
    assert exc.value.code == 2 and "STORE" in capsys.readouterr().err


def test_scheduler_without_distributed_is_a_clear_error(capsys, monkeypatch):
    # hide dask.distributed whether or not it is installed: its import then fails
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(SystemExit) as exc:
        main(["map", "--grid", GRID, "--scheduler", "tcp://127.0.0.1:8786"])
    assert exc.value.code == 2 and "dask.distributed" in capsys.readouterr().err


def test_scheduler_runs_the_map_on_a_dask_cluster(tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        code = main(["map", "--grid", GRID, "--scheduler", cluster.scheduler_address,
                     "--out", str(tmp_path / "dask_store"), "--json", "--quiet"])
    assert code in (0, None)
    cells = json.loads(capsys.readouterr().out)
    code = main(["map", "--grid", GRID, "--out", str(tmp_path / "local_store"), "--json",
                 "--quiet"])
    local = json.loads(capsys.readouterr().out)
    assert cells == local and len(cells) == 6


def tiny_map():
    """A hand-made 2 x 3 StateMap: three periodic labels, QP and C, special points."""
    label = np.array([["0/1", "1/1", "QP"], ["2/1", "1/1", "C"]], dtype=object)
    period = np.array([[1, 1, 0], [1, 1, 0]])
    impact = np.array([[0, 1, -1], [2, 1, -1]])
    nan = np.nan
    nmdc = np.array([[0.0, 0.5, nan], [0.3, 0.4, nan]])
    bmdc = np.array([[0.0, 0.0, nan], [0.38, 0.0, nan]])
    dlc = np.array([[1.2, 2.0, nan], [2.8, 2.1, nan]])
    sp = [[{"kind": "sn", "omega": 1.35, "period": 1}, {"kind": "grazing", "omega": 1.4, "period": 1}],
          [{"kind": "pd", "omega": 1.55, "period": 1}, {"kind": "ns", "omega": 1.62, "period": 2}]]
    return StateMap("omega", np.array([1.3, 1.5, 1.7]), "alpha", np.array([0.1, 0.3]), "cpnf", "up",
                    label, period, impact, np.ones((2, 3), int), nmdc, bmdc, dlc,
                    np.zeros((2, 3)), np.ones((2, 3)), np.full((2, 3, 2), nan), special_points=sp)


def test_label_map_legend_has_the_labels_present(tmp_path):
    sm = tiny_map()
    ax = plots.label_map(sm)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert set(sm.labels()) <= set(texts)
    assert not {"2/3", "P", "failed"} & set(texts)      # only the labels present
    colors = plots.label_colors(sm)
    import matplotlib.colors as mcolors
    assert len({tuple(np.round(mcolors.to_rgb(c), 3)) for c in colors.values()}) == 5
    assert mcolors.to_hex(colors["C"]) != mcolors.to_hex(colors["QP"])
    gids = {a.get_gid() for a in ax.get_children()}
    assert {"label_map", "special_sn", "special_pd", "special_ns", "special_grazing"} <= gids
    assert plots.save(ax, tmp_path / "lab.png").endswith("lab.png")
    ax = plots.label_map(sm, boundaries=False)
    assert not any(str(a.get_gid()).startswith("special_") for a in ax.get_children())
    plt.close("all")


def test_metric_map_and_slice():
    sm = tiny_map()
    for field in ("nmdc", "bmdc", "dlc"):
        ax = plots.metric_map(sm, field)
        mesh = [a for a in ax.get_children() if a.get_gid() == f"metric_{field}"]
        assert len(mesh) == 1
        assert any(a.get_gid() == f"colorbar_{field}" for a in ax.figure.axes)
        assert np.nanmax(mesh[0].get_array()) == pytest.approx(np.nanmax(getattr(sm, field)))
    with pytest.raises(ValueError, match="field"):
        plots.metric_map(sm, "label")
    ax = plots.map_slice(sm, 0.28)                      # nearest row: alpha = 0.3
    line = [ln for ln in ax.get_lines() if ln.get_gid() == "slice_dlc"][0]
    np.testing.assert_allclose(line.get_ydata(), sm.dlc[1])
    assert "0.3" in ax.get_title()
    plt.close("all")


def test_make_parser_help_lists_commands():
    text = make_parser().format_help()
    assert "map" in text and "plot" in text


@pytest.mark.slow
def test_kill_9_then_resume_loses_nothing(tmp_path):
    """A map killed with SIGKILL mid-run keeps its finished rows; --resume computes only
    the missing ones, and the result equals an uninterrupted run."""
    import os
    import signal
    import subprocess
    import time

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, PYTHONPATH=root)
    grid = "1.3:1.6:6,0.1:0.4:8"        # 8 rows of 6 cells
    store = tmp_path / "killed"
    cmd = [sys.executable, "-m", "hbgear", "map", "--grid", grid, "--out", str(store), "--quiet"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 240
    while time.time() < deadline and proc.poll() is None:
        if len(list(store.glob("row_*.npz"))) >= 1:
            break
        time.sleep(0.01)
    if proc.poll() is None:
        proc.send_signal(signal.SIGKILL)
    proc.wait()
    kept = sorted(p.name for p in store.glob("row_*.npz"))
    assert 1 <= len(kept) < 8          # killed mid-run: some rows are missing
    stamps = {p.name: p.stat().st_mtime_ns for p in store.glob("row_*.npz")}
    out = subprocess.run(cmd + ["--resume", "--json"], env=env, capture_output=True, text=True,
                         check=True)
    resumed = json.loads(out.stdout)
    for p in store.glob("row_*.npz"):            # the finished rows were not recomputed
        if p.name in stamps:
            assert p.stat().st_mtime_ns == stamps[p.name]
    fresh = subprocess.run([sys.executable, "-m", "hbgear", "map", "--grid", grid, "--out",
                            str(tmp_path / "fresh"), "--quiet", "--json"], env=env,
                           capture_output=True, text=True, check=True)
    assert resumed == json.loads(fresh.stdout) and len(resumed) == 48


def test_resume_recomputes_a_truncated_row_and_says_which(store, tmp_path, capsys):
    import shutil
    copy = tmp_path / "damaged"
    shutil.copytree(store, copy)
    capsys.readouterr()
    assert main(["map", "--grid", GRID, "--out", str(store), "--resume", "--json", "--quiet"]) == 0
    clean = json.loads(capsys.readouterr().out)
    row = copy / "row_000001.npz"
    row.write_bytes(row.read_bytes()[:100])              # a truncated row file
    code = main(["map", "--grid", GRID, "--out", str(copy), "--resume", "--json", "--quiet"])
    out, err = capsys.readouterr()
    assert code == 0
    assert "row_000001.npz" in err and "recomputed" in err and "Traceback" not in err
    assert json.loads(out) == clean
