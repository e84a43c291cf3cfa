"""Execute the derivation notebooks in derivations/ (in a temporary copy).

Every notebook must run without error. The derivation notebook 01 contains its
own ``assert``s against hbgear.model (so a mismatch already fails its
execution); on top of that this test appends one cell that writes the
notebook's symbolic matrices (its ``derived`` dict) to a JSON file with
``sympy.srepr``, reads them back here and compares them with
``hbgear.model.derivation.derive`` and ``numeric_matrices``.
"""
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

nbclient = pytest.importorskip("nbclient")
nbformat = pytest.importorskip("nbformat")
sympy = pytest.importorskip("sympy")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK_DIR = ROOT / "derivations"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
MITER = NOTEBOOK_DIR / "01_miter_gear_equations.ipynb"
NAMES = ("M", "C", "K", "n0", "n1", "F_mean", "F_cos")

EXPORT_CELL = """
import json as _json
import sympy as _sympy
with open("derived_matrices.json", "w") as _fh:
    _json.dump({form: {name: _sympy.srepr(mat) for name, mat in mats.items()}
                for form, mats in derived.items()}, _fh)
"""


@pytest.fixture(scope="module")
def run_notebook(tmp_path_factory):
    """Execute a notebook once per test module; returns (executed notebook, work dir)."""
    cache = {}

    def run(path):
        if path not in cache:
            work = tmp_path_factory.mktemp(path.stem)
            shutil.copy(path, work / path.name)
            nb = nbformat.read(work / path.name, as_version=4)
            if path == MITER:
                nb.cells.append(nbformat.v4.new_code_cell(EXPORT_CELL))
            # the kernel runs in the temporary copy: make the work tree importable
            pythonpath = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
            with pytest.MonkeyPatch.context() as mp:
                mp.setenv("PYTHONPATH", pythonpath)
                client = nbclient.NotebookClient(nb, kernel_name="python3", timeout=300,
                                                 resources={"metadata": {"path": str(work)}})
                client.execute()
            cache[path] = (nb, work)
        return cache[path]

    return run


def test_there_are_notebooks():
    assert MITER in NOTEBOOKS


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_is_saved_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, cell.source[:80]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_executes(path, run_notebook):
    nb, _ = run_notebook(path)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if o.output_type == "error"]
    assert not errors


def _read_back(work):
    namespace = {name: getattr(sympy, name) for name in dir(sympy) if not name.startswith("_")}
    data = json.loads((work / "derived_matrices.json").read_text())
    return {form: {name: eval(text, dict(namespace)) for name, text in mats.items()}  # noqa: S307
            for form, mats in data.items()}


@pytest.mark.parametrize("formulation", ["seed", "consistent"])
def test_miter_notebook_matrices_equal_hbgear_model(formulation, run_notebook):
    from hbgear.model import CPNF
    from hbgear.model.derivation import PARAMETER_SYMBOLS, derive, numeric_matrices, parameter_values

    _, work = run_notebook(MITER)
    mine = _read_back(work)[formulation]
    assert set(mine) == set(NAMES)
    d = derive(formulation)
    by_name = {name: d.symbols[name] for name in PARAMETER_SYMBOLS}
    for name in NAMES:
        theirs = getattr(d, name)
        ours = sympy.Matrix(mine[name]).reshape(*theirs.shape)
        # same names and assumptions; map by name anyway so that a change of assumptions
        # in one of them shows up as a mismatch of values, not of symbol identity
        ours = ours.xreplace({s: by_name.get(s.name, s) for s in ours.free_symbols})
        assert sympy.simplify(ours - theirs) == sympy.zeros(*theirs.shape), name
    # numerically, at the cpnf preset and a non-trivial Omega
    params = CPNF.replace(formulation=formulation, f_v=0.05)
    values = dict(zip([by_name[n] for n in PARAMETER_SYMBOLS], parameter_values(params, omega=1.3)))
    for name, ref in zip(NAMES, numeric_matrices(params, omega=1.3)):
        ours = sympy.Matrix(mine[name]).xreplace({s: by_name.get(s.name, s)
                                                  for s in sympy.Matrix(mine[name]).free_symbols})
        got = np.array(ours.subs(values).evalf(), dtype=float).reshape(ref.shape)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13, err_msg=name)
