"""The hbgear command line: JSON output, files, errors."""
import csv
import json
import os
import subprocess
import sys

import pytest

from hbgear.cli import main
from hbgear.cli.common import parse_range, parse_sets

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SWEEP_KEYS = {"omega", "period", "impact_state", "lam_min", "lam_max", "poincare"}


def run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_sweep_json_parses_with_the_listed_keys(capsys):
    code, out, _ = run(["sweep", "--preset", "cpnf", "--set", "alpha=0.2", "--omega", "1.45:1.55:3",
                        "--transient", "300", "--transient-next", "100", "--json"], capsys)
    assert code == 0
    rows = json.loads(out)                      # stdout holds the JSON and nothing else
    assert [r["omega"] for r in rows] == pytest.approx([1.45, 1.5, 1.55])
    for r in rows:
        assert SWEEP_KEYS <= set(r)
        assert r["impact_state"] in (0, 1, 2)
        assert isinstance(r["period"], int) and r["period"] >= 0
        assert all(isinstance(v, float) for v in r["poincare"])
        assert r["lam_min"] <= r["lam_max"]


def test_sweep_down_and_both(capsys):
    _, out, _ = run(["sweep", "--omega", "1.4:1.5:2", "--direction", "down", "--transient", "100",
                     "--transient-next", "50", "--pmax", "4", "--json"], capsys)
    assert [r["omega"] for r in json.loads(out)] == pytest.approx([1.5, 1.4])
    _, out, _ = run(["sweep", "--omega", "1.4:1.5:2", "--direction", "both", "--transient", "100",
                     "--transient-next", "50", "--pmax", "4", "--json"], capsys)
    assert [r["direction"] for r in json.loads(out)] == ["up", "up", "down", "down"]


def test_simulate_json(capsys):
    code, out, _ = run(["simulate", "--set", "omega=1.5", "--set", "alpha=0.2", "--transient", "400",
                        "--json"], capsys)
    res = json.loads(out)
    assert code == 0 and res["period"] == 1 and res["label"] == "1/1"
    assert {"nmdc", "bmdc", "dlc", "lam_min", "lam_max", "state"} <= set(res)
    assert len(res["state"]) == 14


def test_simulate_new_preset_name_and_its_aliases(capsys):
    """``--preset miter7`` runs; the old names ``cpnf`` and ``hb`` give the same result."""
    results = {}
    for name in ("miter7", "cpnf", "hb"):
        code, out, _ = run(["simulate", "--preset", name, "--set", "omega=1.5", "--transient", "100",
                            "--json"], capsys)
        assert code == 0
        results[name] = json.loads(out)
        assert results[name].pop("preset") == name
    assert results["miter7"] == results["cpnf"] == results["hb"]
    code, out, _ = run(["simulate", "--set", "omega=1.5", "--transient", "100", "--json"], capsys)
    assert code == 0 and json.loads(out)["preset"] == "miter7"        # the default


def test_help_lists_the_new_preset_names_and_the_aliases():
    out = subprocess.run([sys.executable, "-m", "hbgear", "simulate", "--help"], capture_output=True,
                         text=True, cwd=ROOT, env=dict(os.environ, PYTHONPATH=ROOT)).stdout
    text = " ".join(out.split())
    assert "{miter7,spur1dof,duffing,mathieu,bevel_dimensional,idler}" in text
    assert "default: miter7" in text
    from hbgear.model import PRESET_ALIASES
    assert ", ".join(f"{a} = {n}" for a, n in PRESET_ALIASES.items()) in text
    assert set(PRESET_ALIASES.values()) == {"miter7", "bevel_dimensional"}


def test_out_files(tmp_path, capsys):
    js, cs = tmp_path / "s.json", tmp_path / "s.csv"
    run(["sweep", "--omega", "1.5:1.5:1", "--transient", "100", "--pmax", "4", "--out", str(js)], capsys)
    run(["sweep", "--omega", "1.5:1.5:1", "--transient", "100", "--pmax", "4", "--out", str(cs)], capsys)
    data = json.loads(js.read_text())
    assert data["points"][0]["omega"] == 1.5
    lines = cs.read_text().splitlines()
    assert lines[0].startswith("omega,") and len(lines) == 2
    # a first point with no period has no metrics: the header still holds every row's keys
    mixed = tmp_path / "m.csv"
    run(["sweep", "--omega", "1.45:1.6:2", "--set", "alpha=0.3", "--transient", "100", "--pmax",
         "4", "--out", str(mixed)], capsys)
    rows = list(csv.DictReader(mixed.open()))
    assert [r["period"] for r in rows] == ["0", "1"]
    assert rows[0]["nmdc"] == "" and float(rows[1]["nmdc"]) > 0
    traj = tmp_path / "t.csv"
    run(["simulate", "--set", "omega=1.5", "--transient", "10", "--periods", "2", "--out", str(traj)],
        capsys)
    rows = traj.read_text().splitlines()
    assert rows[0].split(",")[0] == "tau" and "lam'" in rows[0] and len(rows) == 2 * 64 + 2


@pytest.mark.parametrize("argv,match", [
    (["sweep", "--omega", "1.7:1.2:5"], "--omega"),
    (["sweep", "--omega", "1.2:1.7"], "lo:hi:n"),
    (["sweep", "--omega", "1.2:1.7:0"], "--omega"),
    (["sweep", "--omega", "0:1:3"], "omega"),
    (["sweep", "--omega", "1:2:3", "--set", "b=-1"], "b"),
    (["sweep", "--omega", "1:2:3", "--set", "bogus=1"], "bogus"),
    (["sweep", "--omega", "1:2:3", "--set", "alpha"], "key=value"),
    (["simulate", "--set", "alpha=0.1"], "omega"),
    (["simulate", "--set", "omega=-2"], "omega"),
    (["simulate", "--set", "omega=1", "--set", "xi_h=nan"], "xi_h"),
])
def test_bad_input_is_a_clear_error(argv, match, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert match in capsys.readouterr().err


def test_parsers():
    assert parse_sets(["alpha=0.3", "formulation=consistent", "b=2"]) == {
        "alpha": 0.3, "formulation": "consistent", "b": 2.0}
    assert list(parse_range("1:2:3")) == [1.0, 1.5, 2.0]
    assert parse_range("1:2", need_count=False) == (1.0, 2.0)


def test_module_entry_point_and_demo(tmp_path):
    env = dict(os.environ, PYTHONPATH=ROOT)
    out = subprocess.run([sys.executable, "-m", "hbgear", "--version"], env=env,
                         capture_output=True, text=True, check=True)
    assert out.stdout.startswith("hbgear ")
    png = tmp_path / "demo.png"
    out = subprocess.run([sys.executable, "-m", "hbgear", "demo", "--points", "3", "--workers",
                          "1", "--out", str(png), "--json"], env=env, capture_output=True,
                         text=True, check=True, cwd=tmp_path)
    summary = json.loads(out.stdout)
    assert summary["figure"] == str(png) and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert summary["cells"] == 9 and sum(summary["labels"].values()) == 9
    # the corner cells of the I/P map plane: non-impacting at low Omega and alpha
    assert summary["max"]["dlc"]["value"] > 1.0


@pytest.mark.slow
def test_demo_without_numba_falls_back_to_an_announced_diagram(tmp_path):
    env = dict(os.environ, PYTHONPATH=ROOT, HBGEAR_NO_NUMBA="1")
    png = tmp_path / "demo.png"
    out = subprocess.run([sys.executable, "-m", "hbgear", "demo", "--points", "2", "--out",
                          str(png), "--json"], env=env, capture_output=True, text=True,
                         check=True, cwd=tmp_path)
    summary = json.loads(out.stdout)
    assert summary["fallback"] and summary["points"] == 2 and png.exists()
    assert "numba is not installed" in out.stderr


def test_frc_with_too_many_harmonics_is_a_clean_error_exit_2():
    proc = subprocess.run([sys.executable, "-m", "hbgear", "frc", "--preset", "miter7", "--omega",
                           "1.2:1.3", "--harmonics", "100000"], capture_output=True, text=True,
                          cwd=ROOT, env=dict(os.environ, PYTHONPATH=ROOT), timeout=300)
    assert proc.returncode == 2
    assert "harmonics=100000 asks for about" in proc.stderr
    assert "Traceback" not in proc.stderr and "MemoryError" not in proc.stderr


def test_frc_aft_choice_reaches_the_problem(capsys, tmp_path):
    # the exact and the sampled AFT of the same curve: both converge, and their lam extremes
    # differ (by the sampling error of the sampled form, far below 1e-2 here) but not by much
    curves = {}
    for aft in ("exact", "sampled"):
        out = tmp_path / f"{aft}.json"
        code, _, _ = run(["frc", "--preset", "miter7", "--set", "alpha=0.2", "--omega", "1.45:1.55",
                          "--harmonics", "9", "--aft", aft, "--out", str(out)], capsys)
        assert code == 0
        curves[aft] = json.loads(out.read_text())
    a, b = curves["exact"], curves["sampled"]
    assert a["lam_max"] != b["lam_max"]
    assert abs(max(a["lam_max"]) - max(b["lam_max"])) < 1e-2
    with pytest.raises(SystemExit) as err:
        main(["frc", "--omega", "1.4:1.5", "--aft", "fourier"])
    assert err.value.code == 2
