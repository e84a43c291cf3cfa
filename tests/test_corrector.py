"""The continuation step's corrector (``PeriodMap.correct``): the compiled call against its
numpy reference, the linear-model certification against integrated residuals, the
sensitivity's zero-block skips, and the period map moved in place along Omega."""
import numpy as np
import pytest

from hbgear.model import preset
from hbgear.shooting import CPNFOptions, ShootingOptions, continue_orbit, periodic_orbit
from hbgear.shooting.stepping import hermite_extrapolation as _hermite_extrapolation
from hbgear.shooting import corrector
from hbgear.shooting.corrector import inverse_jacobian
from hbgear.shooting.periodmap import PeriodMap
from hbgear import _backend as backend
from hbgear.timedomain import Flow, IntegratorOptions, _dop853, numba_available

SH = ShootingOptions()
needs_numba = pytest.mark.skipif(not numba_available(), reason="numba not installed")


def _norm(v):
    return float(np.max(np.abs(v)))


@pytest.fixture(scope="module")
def gear():
    """The cpnf gear at Omega = 1.5 (an impacting orbit), its map with the Omega
    sensitivity, and the linearisation there."""
    system = preset("cpnf", alpha=0.2)
    x0 = periodic_orbit(system, 1.5, 1, options=SH).x0
    pm = PeriodMap(system, 1.5, 1, SH.integrator, "omega", jacobian=SH.jacobian_integrator())
    v = pm(x0, 2, state=False)
    return system, x0, pm, v, inverse_jacobian(v.monodromy)


def _maps(system, omega, template, param="omega"):
    return [PeriodMap(system, omega, 1, SH.integrator, param, template=template,
                      jacobian=SH.jacobian_integrator()) for _ in range(2)]


def _python(monkeypatch, pm, *args):
    with monkeypatch.context() as m:
        m.setattr(corrector, "_compiled", lambda state, flow: False)
        return pm.correct(*args)


def _same(a, b):
    assert a.nit == b.nit and a.certified == b.certified
    assert _norm(a.x - b.x) <= 1e-13 * (1 + _norm(a.x))
    for f in ("x1", "monodromy", "dphi_dp"):
        u, w = getattr(a.value, f), getattr(b.value, f)
        assert (u is None) == (w is None)
        if u is not None:
            assert _norm(u - w) <= 1e-12 * (1 + _norm(w)), f
    assert _norm(a.H - b.H) <= 1e-11 * _norm(b.H)
    assert a.value.lam_min == pytest.approx(b.value.lam_min, abs=1e-13)
    assert a.value.lam_max == pytest.approx(b.value.lam_max, abs=1e-13)


@needs_numba
@pytest.mark.parametrize("dw,order", [(0.005, 2), (1e-4, 2), (1e-4, 1)])
def test_compiled_corrector_takes_the_python_steps(gear, monkeypatch, dw, order):
    system, x0, pm0, v0, H0 = gear
    # a tangent predictor: several iterations at dw = 0.005, one certified at 1e-4
    x_pred = x0 + H0 @ v0.dphi_dp * dw
    compiled, reference = _maps(system, 1.5 + dw, pm0)
    a = compiled.correct(x_pred, H0, SH.tol, order)
    b = _python(monkeypatch, reference, x_pred, H0, SH.tol, order)
    _same(a, b)
    assert (a.nit > 1) == (dw > 1e-3) and a.certified


@needs_numba
def test_compiled_corrector_in_a_model_parameter(monkeypatch):
    system = preset("cpnf", alpha=0.2)
    x0 = periodic_orbit(system, 1.5, 1, options=SH).x0
    fam = [PeriodMap(system.replace(alpha=a), 1.5, 1, SH.integrator, "alpha",
                     jacobian=SH.jacobian_integrator()) for a in (0.2, 0.201, 0.201)]
    v0 = fam[0](x0, 2, state=False)
    H0 = inverse_jacobian(v0.monodromy)
    x_pred = x0 + H0 @ v0.dphi_dp * 0.001
    a = fam[1].correct(x_pred, H0, SH.tol, 2)
    _same(a, _python(monkeypatch, fam[2], x_pred, H0, SH.tol, 2))
    # the sensitivity there is dPhi/dalpha: finite differences of the map
    h = 1e-6
    ends = [Flow(system.replace(alpha=0.201 + s), 1.5, SH.integrator).advance(
        a.x, 0.0, 2 * np.pi / 1.5)[0] for s in (h, -h)]
    fd = (ends[0] - ends[1]) / (2 * h)
    assert _norm(a.value.dphi_dp - fd) <= 1e-5 * _norm(fd)


@pytest.mark.parametrize("backend_name", ["numba", "scipy"] if numba_available() else ["scipy"])
def test_certified_orbit_has_the_residual_the_model_says(gear, backend_name):
    """After one iteration from a close predictor the linear model at the corrected point
    accepts it; an integration there confirms |G| <= tol (1 + |x|), and the model's
    residual equals the integrated one to the integration's noise."""
    system, x0, pm0, v0, H0 = gear
    options = IntegratorOptions(rtol=SH.integrator.rtol, atol=SH.integrator.atol,
                                propagator=False, backend=backend_name)
    jac = IntegratorOptions(rtol=1e-8, atol=1e-10, propagator=False, backend=backend_name)
    start = PeriodMap(system, 1.5, 1, options, "omega", jacobian=jac)
    single = 0
    for dw in (1e-5, -1e-5, 5e-5, 3e-4, 1e-3):
        pm = PeriodMap(system, 1.5 + dw, 1, options, "omega", template=start, jacobian=jac)
        x_pred = x0 + H0 @ v0.dphi_dp * dw       # tangent predictor: |G| from 5e-10 to 4e-6
        c = pm.correct(x_pred, H0, SH.tol, 2)
        assert c.certified and c.nit <= 2
        G = c.x - pm(c.x, 0).x1
        assert _norm(G) <= SH.tol * (1 + _norm(c.x))
        if c.nit == 1:     # the model's residual from the predictor's, against the integrated
            single += 1
            G0 = x_pred - pm(x_pred, 0).x1
            d = H0 @ G0
            model = G0 - d + c.value.monodromy @ d
            assert _norm(model - G) <= 2e-10       # the integrated G has noise of 1e-10
    assert single >= 2


@needs_numba
def test_failed_certification_goes_on_to_a_converged_orbit(gear, monkeypatch):
    """An inverse Jacobian from far away (Omega = 1.3) makes the first small correction
    fail the linear model; the corrector then restarts from the new inverse and
    converges, and the compiled and the numpy corrector agree."""
    system, x0, pm0, v0, H0 = gear
    far = periodic_orbit(system, 1.3, 1, options=SH).x0
    H_far = inverse_jacobian(PeriodMap(system, 1.3, 1, SH.integrator)(far, 1).monodromy)
    compiled, reference = _maps(system, 1.5, pm0)
    x_pred = x0 + 1e-8
    a = compiled.correct(x_pred, H_far, SH.tol, 2)
    _same(a, _python(monkeypatch, reference, x_pred, H_far, SH.tol, 2))
    assert a.nit >= 2 and not a.certified
    one = PeriodMap(system, 1.5, 1, SH.integrator, "omega", jacobian=SH.jacobian_integrator())
    one(a.x, 2, state=False)
    # two tangent runs: the failed certification's, and the converged orbit's
    assert compiled.flow(15).counters[0] >= 1.5 * one.flow(15).counters[0]
    G = a.x - compiled(a.x, 0).x1
    assert _norm(G) <= SH.tol * (1 + _norm(a.x))
    assert _norm(a.x - x0) <= 1e-9


def test_corrector_arguments(gear):
    system, x0, pm0, v0, H0 = gear
    with pytest.raises(ValueError, match="order"):
        pm0.correct(x0, H0, 1e-10, 3)
    with pytest.raises(ValueError, match="shapes"):
        pm0.correct(x0[:5], H0, 1e-10)
    plain = PeriodMap(system, 1.5, 1, SH.integrator)
    with pytest.raises(ValueError, match="sensitivity"):
        plain.correct(x0, H0, 1e-10, 2)
    assert plain.correct(x0, H0, 1e-10, 1).nit == 1
    # a predictor that runs away stalls (None: the caller falls back to Newton)
    assert pm0.correct(x0 + 5.0, -10 * H0, 1e-10) is None


@pytest.mark.parametrize("param,bits", [("omega", 3), ("f_e", 3), ("alpha", 1), ("b", 1),
                                        ("xi_h", 2)])
def test_sensitivity_skips_exactly_the_zero_blocks(param, bits):
    system = preset("cpnf", alpha=0.2)
    flow = Flow(system, 1.5, SH.integrator, ncol=3, sensitivity=param)
    assert int(flow.I[_dop853.I_DSKIP]) == bits
    x = periodic_orbit(system, 1.5, 1, options=SH).x0
    y = np.concatenate([x, np.eye(14)[:, :2].T.ravel(), np.zeros(14)])
    full = Flow(system, 1.5, SH.integrator, ncol=3, sensitivity=param)
    full.I[_dop853.I_DSKIP] = 0          # every block of F_p, zero or not
    a = flow.advance(y, 0.0, flow.period)[0]
    b = full.advance(y, 0.0, full.period)[0]
    assert _norm(a - b) <= 1e-13 * _norm(b)


def test_period_map_moved_in_place_equals_a_fresh_map(gear):
    system, x0, pm0, v0, H0 = gear
    moving = PeriodMap(system, 1.5, 1, SH.integrator, "omega", template=pm0,
                       jacobian=SH.jacobian_integrator())
    moving(x0, 2, state=False)
    assert moving.retarget(1.43) is moving
    fresh = PeriodMap(system, 1.43, 1, SH.integrator, "omega", jacobian=SH.jacobian_integrator())
    a, b = moving(x0, 2), fresh(x0, 2)
    assert moving.span == fresh.span
    assert _norm(a.x1 - b.x1) <= 1e-9
    assert _norm(a.monodromy - b.monodromy) <= 1e-7 * _norm(b.monodromy)
    assert _norm(a.dphi_dp - b.dphi_dp) <= 1e-7 * _norm(b.dphi_dp)
    with pytest.raises(ValueError, match="omega"):
        PeriodMap(system, 1.5, 1, SH.integrator, "alpha").retarget(1.4)


@pytest.mark.parametrize("backend_name", ["numba", "scipy"] if numba_available() else ["scipy"])
def test_hermite_predictor_on_both_backends(backend_name):
    old = backend.get_backend()
    backend.set_backend(backend_name)
    try:
        X = lambda p: np.array([np.sin(3 * p), p ** 5, np.exp(p)])
        dX = lambda p: np.array([3 * np.cos(3 * p), 5 * p ** 4, np.exp(p)])
        ps = [0.3, 0.34, 0.37]
        got = _hermite_extrapolation(ps, [X(p) for p in ps], [dX(p) for p in ps], 0.4)
        np.testing.assert_allclose(got[1], 0.4 ** 5, rtol=1e-12)     # degree 5: exact
        assert _norm(got - X(0.4)) < 1e-7                            # O(h^6)
    finally:
        backend.set_backend(old)


def test_natural_branch_records_the_multipliers_of_direct_solves():
    """The natural continuation's points and multipliers against direct solves that never see
    the branch: ``periodic_orbit`` at period 1 without a guess (a transient from the static
    state, then Newton from its end).  Omega 1.5-1.6 at alpha = 0.2 has one attractor, the
    impacting period-1 orbit, so both must land on it."""
    system = preset("cpnf", alpha=0.2)
    opts = CPNFOptions(method="natural", ds=0.01, ds_max=0.02, shooting=SH, detect=())
    br = continue_orbit(system, 1.5, 1.6, options=opts)
    assert br.success and len(br) > 4
    for i in (1, len(br) // 2, len(br) - 1):
        direct = periodic_orbit(system, br.p[i], 1, options=SH)
        assert direct.success and not direct.period_mismatch, direct.message
        assert _norm(direct.x0 - br.x[i]) <= 1e-8
        gap = np.abs(direct.multipliers[:, None] - br.multipliers[i][None, :]).min(axis=1)
        assert np.max(gap) <= 1e-6
