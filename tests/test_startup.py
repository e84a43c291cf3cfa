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
from hbgear.model import preset as preset_model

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


def fresh(code, no_numba=False):
    """The standard output of ``code`` run in a fresh interpreter on this tree, with the
    default backend (or ``HBGEAR_NO_NUMBA=1``)."""
    env = dict(os.environ, PYTHONPATH=ROOT)
    env.pop("HBGEAR_NO_NUMBA", None)
    if no_numba:
        env["HBGEAR_NO_NUMBA"] = "1"
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, check=True).stdout


def loaded_modules(code, prefixes):
    """The modules under ``prefixes`` in ``sys.modules`` after ``code`` in a fresh interpreter."""
    probe = (f"{code}\nimport sys, json\n"
             f"print(json.dumps(sorted(m for m in sys.modules "
             f"if any(m == p or m.startswith(p + '.') for p in {tuple(prefixes)!r}))))")
    return json.loads(fresh(probe).strip().splitlines()[-1])


ENGINES = ("hbgear.continuation", "hbgear.frc", "hbgear.hb", "hbgear.loci", "hbgear.maps",
           "hbgear.shooting", "hbgear.timedomain", "numba", "scipy")


def test_the_parser_loads_no_engine_and_no_scipy():
    code = "import hbgear.cli\nhbgear.cli.make_parser().parse_args(['locus', '--start', 'omega=1', '--param', 'alpha:0:1'])"
    assert loaded_modules(code, ENGINES) == []


def test_a_short_hb_frc_runs_in_numpy_without_numba_or_scipy():
    """A fresh process's first FRC starts in numpy (hbgear._backend.use_compiled): no numba,
    no scipy, no time domain is imported for it."""
    code = ("import hbgear\nr = hbgear.frequency_response(hbgear.preset('hb'), (0.2, 2.5), "
            "method='aft', harmonics=15)\nassert r.success and r.omega.size > 50")
    assert loaded_modules(code, ("numba", "scipy", "hbgear.timedomain", "hbgear.shooting")) == []


def test_the_numpy_start_and_the_switch_to_the_kernels_give_the_compiled_curve():
    """The FRC of a fresh process (numpy residuals, then the compiled kernels once they pay:
    here after 300 evaluations, inside the curve) equals the compiled FRC to rounding."""
    from hbgear import _backend
    from hbgear.frc import frequency_response

    if not _backend.numba_available():
        pytest.skip("needs numba")
    code = ("import json, hbgear, hbgear._backend as b\nb.COMPILE_AFTER = {n}\n"
            "r = hbgear.frequency_response(hbgear.preset('hb'), (0.2, 2.5), method='aft', "
            "harmonics=15)\nprint(json.dumps([r.omega.tolist(), r.lam_min.tolist(), "
            "'numba' in __import__('sys').modules]))")
    ref = frequency_response(preset_model("hb"), (0.2, 2.5), method="aft", harmonics=15)
    for n, switched in ((10 ** 9, False), (300, True)):
        omega, lam_min, loaded = json.loads(fresh(code.format(n=n)).strip().splitlines()[-1])
        assert loaded is switched
        assert len(omega) == ref.omega.size
        np.testing.assert_allclose(omega, ref.omega, rtol=0, atol=1e-9)
        np.testing.assert_allclose(lam_min, ref.lam_min, rtol=0, atol=1e-9)


def test_use_compiled_answers_no_until_the_kernels_pay():
    code = ("import sys, hbgear._backend as b\nb.COMPILE_AFTER = 5\n"
            "answers = [b.use_compiled() for _ in range(7)]\n"
            "print(answers == [False] * 5 + [True] * 2 if b.get_backend() == 'numba' "
            "else answers == [False] * 7, 'numba' in sys.modules)")
    assert fresh(code).split() == ["True", "False"]      # (the caller loads numba, not the rule)
    assert fresh(code, no_numba=True).split() == ["True", "False"]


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
