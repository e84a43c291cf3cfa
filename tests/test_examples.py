"""The example scripts run as a user runs them (``python examples/X.py``), at tiny sizes,
and write their figures; the charts' numbers are tested where their engines are."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def run(script, *args, tmp):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    out = subprocess.run([sys.executable, str(EXAMPLES / script), *args, "--out", str(tmp)],
                         env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


def pngs(tmp):
    return sorted(p.name for p in Path(tmp).glob("*.png"))


def test_alpha_omega_map_example(tmp_path):
    out = run("fig_alpha_omega_map.py", "--points", "3", "--workers", "1", tmp=tmp_path)
    assert "3 x 3 cells" in out and "max DLC" in out
    assert {"alpha_omega_label.png", "alpha_omega_dlc.png"} <= set(pngs(tmp_path))


def test_ni_planes_example(tmp_path):
    out = run("fig_ni_planes.py", "--omega-points", "12", "--points", "1", "--workers", "1",
              "--planes", "b", tmp=tmp_path)
    assert "Omega x b: 12 x 1 cells" in out
    assert pngs(tmp_path) == ["ni_b.png"]


def test_ni_planes_example_rejects_an_unknown_plane(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, str(EXAMPLES / "fig_ni_planes.py"), "--planes", "kappa",
                          "--out", str(tmp_path)], env=env, capture_output=True, text=True)
    assert out.returncode == 2 and "unknown ['kappa']" in out.stderr


@pytest.mark.slow
def test_bifurcation_example(tmp_path):
    run("fig_bifurcation_alpha.py", "--points", "3", tmp=tmp_path)
    assert {"bifurcation_alpha_0.2.png", "bifurcation_alpha_0.4.png"} <= set(pngs(tmp_path))


def test_idler_train_example(tmp_path):
    out = run("idler_train.py", "--points", "2", tmp=tmp_path)
    assert "FRC:" in out and "ns 2.1" in out and "I/P map: 2 x 2 cells" in out
    assert pngs(tmp_path) == ["idler_frc.png", "idler_map.png"]
