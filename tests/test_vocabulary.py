"""One vocabulary across the package: the error hierarchy, the result fields, the
``throw`` rule, composed options and the HB setting names."""
import dataclasses
import inspect

import numpy as np
import pytest

import hbgear
from hbgear import errors
from hbgear.cli.common import CliError
from hbgear.continuation import Branch, ContinuationOptions
from hbgear.errors import (FRCError, HbgearError, IntegrationError, LyapunovError, ShootingError)
from hbgear.frc import FRCOptions, FRCResult, frequency_response
from hbgear.hb.aft import HBOptions, HBProblem
from hbgear.hb.fourier import Fourier
from hbgear.hb.hill import HillResult
from hbgear.maps import StateMap
from hbgear.shooting import (CPNFOptions, LyapunovOptions, LyapunovResult, OrbitBranch,
                             OrbitResult, ShootingOptions, continue_orbit, lyapunov_exponent,
                             periodic_orbit)
from hbgear.shooting import lyapunov as _lyapunov
from hbgear.solve import SolveResult, SolverOptions
from hbgear.timedomain import IntegratorOptions, PhasePortrait, SweepPoint, SweepResult, Trajectory

RESULTS = [SolveResult, Branch, Trajectory, SweepPoint, SweepResult, PhasePortrait, HillResult,
           OrbitResult, OrbitBranch, LyapunovResult, FRCResult, StateMap]


def _has(cls, name):
    names = {f.name for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else set()
    return name in names or isinstance(inspect.getattr_static(cls, name, None), property)


@pytest.mark.parametrize("cls", RESULTS, ids=lambda c: c.__name__)
def test_every_result_has_success_status_and_message(cls):
    assert [n for n in ("success", "status", "message") if not _has(cls, n)] == []


def test_every_error_class_derives_from_hbgear_error():
    import hbgear.frc.options
    import hbgear.shooting.orbit
    import hbgear.timedomain.integrate
    classes = set(errors.ERRORS) | {CliError, hbgear.frc.options.FRCError,
                                    hbgear.shooting.orbit.ShootingError,
                                    hbgear.timedomain.integrate.IntegrationError}
    assert all(issubclass(c, HbgearError) for c in classes)
    assert issubclass(HbgearError, RuntimeError) and issubclass(CliError, ValueError)
    assert hbgear.HbgearError is HbgearError and "HbgearError" in hbgear.__all__
    # the old import paths name the same classes
    assert hbgear.timedomain.IntegrationError is IntegrationError
    assert hbgear.shooting.ShootingError is ShootingError and hbgear.frc.FRCError is FRCError


def test_status_codes_are_defined_once():
    from hbgear import continuation, solve
    from hbgear.shooting import orbit
    assert solve.CONVERGED == orbit.CONVERGED == continuation.END_OF_RANGE == errors.SUCCESS
    assert orbit.NOT_CONVERGED == solve.MAX_ITER_REACHED == errors.MAX_ITER_REACHED
    codes = [v for k, v in vars(errors).items() if k.isupper() and isinstance(v, int)]
    assert len(codes) == len(set(codes)) == len(errors.STATUS_NAMES)
    assert all((c >= 0) == errors.is_success(c) for c in codes)


def test_shared_defaults_are_defined_once():
    import importlib
    from hbgear import defaults as _defaults, plots
    cpnf = importlib.import_module("hbgear.shooting.cpnf")
    orbit = importlib.import_module("hbgear.shooting.orbit")
    sweep = importlib.import_module("hbgear.timedomain.sweep")
    assert sweep.PMAX is orbit.PMAX is _defaults.PMAX and plots.SECTION_DENSE == _defaults.PMAX
    assert CPNFOptions().pmax == ShootingOptions().pmax == _defaults.PMAX
    assert orbit.TRANSIENT == sweep.TRANSIENT_FIRST == _lyapunov.TRANSIENT == _defaults.TRANSIENT
    assert orbit.SHOOTING_MAX_BACKTRACK != hbgear.solve.MAX_BACKTRACK   # two solvers, two names
    assert not hasattr(orbit, "MAX_BACKTRACK") and cpnf.DEFAULT_DS == CPNFOptions().ds


# ---------------------------------------------------------------- options compose
def test_cpnf_options_hold_a_continuation_options():
    opts = CPNFOptions()
    assert isinstance(opts.continuation, ContinuationOptions)
    assert (opts.ds, opts.ds_min, opts.ds_max, opts.max_steps, opts.target_iter) == \
        (0.01, 1e-5, 0.05, 2000, 3)
    short = CPNFOptions(ds_max=0.005, max_steps=7)
    assert short.continuation.ds_max == short.ds_max == 0.005
    assert short.continuation.ds == short.ds == 0.005          # ds follows a smaller ds_max
    assert short.continuation.max_steps == short.max_steps == 7
    held = CPNFOptions(continuation=ContinuationOptions(ds=0.02, ds_max=0.1, grow=1.5))
    assert (held.ds, held.ds_max, held.continuation.grow) == (0.02, 0.1, 1.5)
    assert CPNFOptions(continuation=held.continuation, ds_max=0.03).continuation.grow == 1.5
    # dataclasses.replace (as the maps do) keeps working
    again = dataclasses.replace(short, max_steps=40, switch=True)
    assert (again.ds_max, again.max_steps, again.switch) == (0.005, 40, True)
    assert CPNFOptions(ds_max=0.02) == CPNFOptions(continuation=dataclasses.replace(
        CPNFOptions().continuation, ds_max=0.02))
    with pytest.raises(ValueError, match="ds"):
        CPNFOptions(ds=1.0, ds_max=0.1)
    with pytest.raises(ValueError, match="continuation"):
        CPNFOptions(continuation=0.1)


def test_lyapunov_options_are_taken_and_the_keywords_are_shorthands():
    system = hbgear.preset("duffing", gamma=0.0)
    a = lyapunov_exponent(system, 1.3, options=LyapunovOptions(transient=10, periods=100,
                                                                blocks=10))
    b = lyapunov_exponent(system, 1.3, transient=10, periods=100, blocks=10)
    c = lyapunov_exponent(system, 1.3, options=LyapunovOptions(transient=5), transient=10,
                          periods=100, blocks=10)
    assert a.success and a.status == errors.SUCCESS and a.exponent == b.exponent == c.exponent
    d = lyapunov_exponent(system, 1.3, options=IntegratorOptions(), transient=10, periods=100,
                          blocks=10)
    assert d.exponent == a.exponent
    with pytest.raises(ValueError, match="blocks"):
        LyapunovOptions(periods=100, blocks=7)
    with pytest.raises(ValueError, match="options"):
        lyapunov_exponent(system, 1.3, options="fast")


# ---------------------------------------------------------------- the throw rule
def test_periodic_orbit_throw():
    system = hbgear.preset("cpnf", alpha=0.2)
    bad = hbgear.timedomain.static_state(system) + 3.0
    opts = ShootingOptions(max_iter=1)
    with pytest.raises(HbgearError) as info:
        periodic_orbit(system, 1.5, 1, bad, options=opts)
    assert isinstance(info.value, ShootingError) and not info.value.result.success
    assert info.value.status == info.value.result.status < 0
    res = periodic_orbit(system, 1.5, 1, bad, options=opts, throw=False)
    assert not res.success and res.status < 0 and res.message


def test_continue_orbit_throw():
    system = hbgear.preset("cpnf", alpha=0.2)
    bad = hbgear.timedomain.static_state(system) + 3.0
    opts = CPNFOptions(shooting=ShootingOptions(max_iter=1))
    with pytest.raises(ShootingError) as info:
        continue_orbit(system, 1.5, 1.6, period=1, guess=bad, options=opts)
    assert not info.value.result.success and info.value.status == errors.INITIAL_FAILED
    br = continue_orbit(system, 1.5, 1.6, period=1, guess=bad, options=opts, throw=False)
    assert not br.success and br.status == errors.INITIAL_FAILED and "not found" in br.message


def test_frequency_response_throw():
    model = hbgear.preset("spur1dof")
    opts = FRCOptions(solver=SolverOptions(tol=1e-300, xtol=0.0, max_iter=1))
    with pytest.raises(FRCError) as info:
        frequency_response(model, (0.5, 1.5), method="df", options=opts)
    assert isinstance(info.value, HbgearError) and info.value.status == errors.INITIAL_FAILED
    res = frequency_response(model, (0.5, 1.5), method="df", options=opts, throw=False)
    assert not res.success and res.status == errors.INITIAL_FAILED and res.message


def test_lyapunov_exponent_throw(monkeypatch):
    def failing(*args, **kwargs):
        raise hbgear.timedomain.integration_error(1, 3.0)      # the kernel's "too many steps"
    monkeypatch.setattr(_lyapunov, "estimate_exponent", failing)
    system = hbgear.preset("duffing", gamma=0.0)
    with pytest.raises(LyapunovError) as info:
        lyapunov_exponent(system, 1.3, transient=0, periods=20, blocks=10)
    assert info.value.status == errors.INTEGRATION_FAILED and not info.value.result.success
    res = lyapunov_exponent(system, 1.3, transient=0, periods=20, blocks=10, throw=False)
    assert not res.success and res.status == errors.INTEGRATION_FAILED
    assert "too many steps" in res.message and np.isnan(res.exponent)


def test_every_throw_defaults_to_true():
    for fn in (periodic_orbit, continue_orbit, frequency_response, lyapunov_exponent):
        assert inspect.signature(fn).parameters["throw"].default is True, fn.__name__


# ---------------------------------------------------------------- HB setting names
def test_hb_keyword_aliases_give_identical_results():
    system = hbgear.preset("hb")
    old = HBProblem(system, 7, nu=2, N=64)
    new = HBProblem(system, harmonics=7, subharmonic=2, samples=64)
    assert (new.fourier.H, new.fourier.nu, new.fourier.N) == (7, 2, 64)
    assert (new.fourier.harmonics, new.fourier.subharmonic, new.fourier.samples) == (7, 2, 64)
    assert (new.options.harmonics, new.options.subharmonic, new.options.samples) == (7, 2, 64)
    X = np.random.default_rng(1).standard_normal(old.size)
    for a, b in zip(old.residual(X, 1.2), new.residual(X, 1.2)):
        assert np.array_equal(a, b)
    assert repr(Fourier(harmonics=3, samples=16, subharmonic=2)) == repr(Fourier(3, 16, 2))
    assert HBOptions(H=3).harmonics == 3
    with pytest.raises(ValueError, match="harmonics and H"):
        HBProblem(system, harmonics=7, H=5)
