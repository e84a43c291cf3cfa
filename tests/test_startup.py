"""A cheap start: ``import hbgear`` and the command line's parser load none of the heavy
dependencies (matplotlib, sympy, numba, ``scipy.integrate``, ``scipy.optimize``), the
public names still import, and what replaced the heavy imports gives the same numbers.

Each check of ``sys.modules`` runs in a fresh interpreter, where nothing else of the
suite was imported before.
"""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import hbgear
from hbgear.model import CPNF, HB, derivation

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEAVY = ("matplotlib", "sympy", "numba", "scipy.integrate", "scipy.optimize")


def loaded_after(code):
    """The heavy modules (:data:`HEAVY`) in ``sys.modules`` after running ``code`` in a
    fresh interpreter."""
    probe = (f"{code}\nimport sys, json\n"
             f"print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r}"
             f" or any(m == h or m.startswith(h + '.') for h in {HEAVY!r}))))")
    env = dict(os.environ, PYTHONPATH=ROOT)
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_loads_no_matplotlib_and_no_engine_dependency():
    assert loaded_after("import hbgear, hbgear.cli, hbgear.plots") == []


def test_building_the_parser_loads_no_matplotlib():
    assert loaded_after("import hbgear.cli\nhbgear.cli.make_parser().parse_args(['frc', '--omega', '1:2'])") == []


def test_building_a_gear_model_needs_no_sympy():
    assert loaded_after("import hbgear\nhbgear.preset('cpnf', alpha=0.3).replace(formulation='consistent')") == []


def test_public_names_import_lazily_and_are_listed():
    for name in hbgear.__all__:
        assert name in dir(hbgear)
        assert getattr(hbgear, name) is not None
    from hbgear import frequency_response, preset, state_map   # noqa: F401
    assert hbgear.model.preset is hbgear.preset                   # subpackages on access
    with pytest.raises(AttributeError):
        hbgear.no_such_name


def test_generated_matrices_are_current_and_equal_the_derivation():
    """``hbgear/model/_matrices.py`` was generated from this derivation (else run
    ``hbgear.model.derivation.write_generated()``) and gives sympy's numbers exactly."""
    from hbgear.model import _matrices

    assert _matrices.DERIVATION_DIGEST == derivation.derivation_digest(), \
        "the derivation changed: run hbgear.model.derivation.write_generated()"
    rng = np.random.default_rng(2026)
    for params in (CPNF, HB, CPNF.replace(formulation="consistent"), HB.replace(alpha=0.3)):
        for omega in (0.0, 1.0, float(rng.uniform(0.2, 2.5))):
            values = derivation.parameter_values(params, omega)
            for fast, slow in zip(derivation._lambdified(params.formulation),
                                  derivation._sympy_lambdified(params.formulation)):
                assert np.array_equal(np.asarray(fast(*values), dtype=float),
                                      np.asarray(slow(*values), dtype=float))


def test_dop853_coefficients_equal_scipys():
    from scipy.integrate._ivp import dop853_coefficients as scipy_coef

    from hbgear.timedomain import _dop853_coefficients as ours

    for name in ("N_STAGES", "N_STAGES_EXTENDED", "INTERPOLATOR_POWER", "A", "B", "C", "D",
                 "E3", "E5"):
        assert np.array_equal(getattr(ours, name), getattr(scipy_coef, name)), name


def test_cli_defaults_are_the_librarys():
    from hbgear.cli import make_parser
    from hbgear.frc import frequency_response
    from hbgear.shooting.orbit import PMAX, TRANSIENT
    from hbgear.timedomain import SweepOptions
    import inspect

    parser = make_parser()
    frc = parser.parse_args(["frc", "--omega", "1:2"])
    sig = inspect.signature(frequency_response).parameters
    assert frc.harmonics == sig["harmonics"].default and frc.subharmonic == sig["subharmonic"].default
    orbit = parser.parse_args(["orbit"])
    assert (orbit.pmax, orbit.transient) == (PMAX, TRANSIENT)
    sweep = parser.parse_args(["sweep", "--omega", "1:2:3"])
    opts = SweepOptions()
    assert (sweep.pmax, sweep.transient, sweep.transient_next) == (opts.pmax, opts.transient,
                                                                   opts.transient_next)
