"""A two-mesh train through every engine of the command line: ``--preset idler`` and a
user's own ``--model FILE.py``; the ``meshes`` lists of the JSON outputs; the errors of
a bad model file."""
import json
import textwrap

import numpy as np
import pytest

import hbgear
from hbgear.cli import main
from hbgear.metrics import MESH_KEYS

USER_MODEL = textwrap.dedent('''
    """A pinion-idler-gear train with a heavier idler, as a user writes it."""
    import sympy as sp
    from hbgear.model import Mesh, build

    t, W = sp.symbols("t Omega")
    u1, u2, u3 = (sp.Function(n)(t) for n in ("u1", "u2", "u3"))
    m2, c, alpha, eps, f_m = sp.symbols("m2 c alpha eps f_m")


    def model(**params):
        k = lambda ph: 1 + alpha * sp.cos(W * t - ph)
        meshes = [Mesh(u1 - u2, stiffness=k(0), damping=c, error=eps * sp.cos(W * t),
                       name="lam1", mean_load=f_m),
                  Mesh(u2 - u3, stiffness=k(sp.pi / 2), damping=c,
                       error=eps * sp.cos(W * t - sp.pi / 2), name="lam2", mean_load=f_m)]
        T = (u1.diff(t) ** 2 + m2 * u2.diff(t) ** 2 + 1.5 * u3.diff(t) ** 2) / 2
        return build([u1, u2, u3], kinetic=T, meshes=meshes, forces={u1: f_m, u3: -f_m},
                     parameters=dict(dict(m2=0.4, c=0.1, alpha=0.2, eps=0.1, f_m=0.1), **params),
                     name="my train")
''')


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("user") / "train.py"
    path.write_text(USER_MODEL)
    return str(path)


@pytest.fixture(params=["preset", "model"])
def source(request, model_file):
    return ["--preset", "idler"] if request.param == "preset" else ["--model", model_file]


def run(argv, capsys):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def check_meshes(records):
    assert len(records) == 2
    for r in records:
        assert set(r) == set(MESH_KEYS)
        assert r["lam_min"] <= r["lam_max"]


def test_the_user_model_is_the_idler_preset(model_file):
    from hbgear.cli.common import user_model
    mine = user_model(model_file, {"alpha": 0.15})
    ref = hbgear.preset("idler", alpha=0.15)
    for name in ("M", "C", "K", "mean_force"):
        np.testing.assert_allclose(getattr(mine, name), getattr(ref, name), rtol=0, atol=1e-15)
    assert mine.meshes == ref.meshes and mine.params.alpha == 0.15


def test_simulate(source, capsys):
    d = run(["simulate", *source, "--set", "omega=1.0", "--set", "alpha=0.15",
             "--transient", "200", "--json"], capsys)
    assert d["period"] == 1
    check_meshes(d["meshes"])
    assert d["meshes"][0]["lam_min"] == d["lam_min"]


def test_sweep(source, capsys):
    rows = run(["sweep", *source, "--omega", "0.9:1.1:2", "--transient", "200",
                "--transient-next", "100", "--json"], capsys)
    assert len(rows) == 2
    for r in rows:
        check_meshes(r["meshes"])


def test_orbit(source, capsys):
    d = run(["orbit", *source, "--set", "omega=1.0", "--period", "1", "--json"], capsys)
    assert d["success"] and d["label"] == "1/1"
    check_meshes(d["meshes"])


def test_frc(source, capsys):
    d = run(["frc", *source, "--omega", "0.9:1.1", "--harmonics", "5", "--json"], capsys)
    m = len(d["omega"])
    assert len(d["meshes"]) == 2
    for rec in d["meshes"]:
        assert set(rec) == set(MESH_KEYS) and all(len(v) == m for v in rec.values())
    assert d["meshes"][0]["lam_min"] == d["lam_min"]


def test_continue(source, capsys):
    d = run(["continue", *source, "--omega", "0.95:1.05", "--period", "1", "--json"], capsys)
    assert d["success"] and d["p"][-1] == pytest.approx(1.05)


def test_map(source, capsys):
    cells = run(["map", *source, "--plane", "omega:alpha", "--grid", "0.9:1.1:2,0.1:0.2:2",
                 "--json"], capsys)
    assert len(cells) == 4 and all(c["label"].endswith("/1") for c in cells)


@pytest.mark.parametrize("text, match", [
    (None, "does not exist"),
    ("x = 1\n", "defines no function model"),
    ("def model(:\n", "failed to load: SyntaxError"),
    ("def model(**p):\n    return 3\n", "must return a System"),
])
def test_a_bad_model_file_is_a_clear_error(text, match, tmp_path, capsys):
    path = tmp_path / "bad.py"
    if text is not None:
        path.write_text(text)
    with pytest.raises(SystemExit) as exc:
        main(["simulate", "--model", str(path), "--set", "omega=1"])
    assert exc.value.code == 2
    assert match in capsys.readouterr().err


def test_set_checks_the_model_parameters(model_file, capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--model", model_file, "--set", "omega=1", "--set", "m9=1"])
    assert "unknown parameter(s) ['m9']" in capsys.readouterr().err


def test_simulate_prints_every_mesh(capsys):
    assert main(["simulate", "--preset", "idler", "--set", "omega=1.0", "--transient", "200"]) == 0
    out = capsys.readouterr().out
    assert "mesh lam1: state 1" in out and "mesh lam2: state 1" in out
