"""The README's examples run as they are written: the Python API blocks (in one process,
in a scratch directory) and every command of the command-line block (slow: together
they compute a 21 x 21 map, FRCs, continuations and sweeps)."""
import json
import os
import re
import shlex
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
README = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()


def _section(title):
    start = README.index(f"\n## {title}\n")
    end = README.find("\n## ", start + 1)
    return README[start:end if end > 0 else None]


def python_blocks():
    return re.findall(r"```python\n(.*?)```", _section("Python API"), re.S)


def cli_commands():
    block = re.findall(r"```\n(.*?)```", _section("Command line"), re.S)[0]
    cmds = [line.split("  #")[0].strip() for line in block.splitlines()]
    return [c for c in cmds if c.startswith("hbgear ") and "..." not in c]


def _env():
    return dict(os.environ, MPLBACKEND="Agg",
                PYTHONPATH=os.pathsep.join([ROOT, os.environ.get("PYTHONPATH", "")]))


def test_the_readme_has_examples_to_run():
    assert len(python_blocks()) >= 2 and "state_map" in python_blocks()[0]
    assert len(cli_commands()) >= 9 and any(c.startswith("hbgear map") for c in cli_commands())


@pytest.mark.slow
def test_the_python_api_examples_run(tmp_path):
    code = "\n".join(python_blocks())
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=_env(),
                         capture_output=True, text=True, timeout=1800)
    assert out.returncode == 0, out.stderr[-3000:]
    assert (tmp_path / "frc.json").exists() and (tmp_path / "alpha_omega_map").is_dir()


@pytest.mark.slow
def test_the_command_line_examples_run(tmp_path):
    for cmd in cli_commands():
        argv = shlex.split(cmd)
        out = subprocess.run([sys.executable, "-m", "hbgear"] + argv[1:], cwd=tmp_path,
                             env=_env(), capture_output=True, text=True, timeout=1800)
        assert out.returncode == 0, f"{cmd}\n{out.stderr[-3000:]}"
    assert (tmp_path / "map.png").exists() and (tmp_path / "bif.json").exists()


@pytest.mark.slow
def test_the_own_model_example_runs(tmp_path):
    blocks = re.findall(r"```python\n(.*?)```", _section("Your own model"), re.S)
    assert len(blocks) == 2 and all("build(" in b for b in blocks)
    code = blocks[0] + "\nassert pair.dof_names == ('x1', 'x2', 'delta') and frc.success\n"
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=_env(),
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    # the user's train file, through the command of the section
    (tmp_path / "train.py").write_text(blocks[1])
    (cmd,) = [line.split("  #")[0].strip() for line in _section("Your own model").splitlines()
              if line.startswith("hbgear ")]
    out = subprocess.run([sys.executable, "-m", "hbgear"] + shlex.split(cmd)[1:], cwd=tmp_path,
                         env=_env(), capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    assert [m["impact_state"] for m in json.loads(out.stdout)["meshes"]] != []
