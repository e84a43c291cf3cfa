"""The monodromy multipliers from the invariant (controllable) subspace (hbgear.hb.reduction)."""
import numpy as np
import pytest

from hbgear import frc as F
from hbgear.frc.points import _monodromy_multipliers, _state_at_zero
from hbgear.solve import solve
from hbgear.hb import HBProblem
from hbgear.hb.reduction import invariant_split
from hbgear.model import preset
from hbgear.timedomain import Flow, IntegratorOptions

OPTS = IntegratorOptions(rtol=1e-10, atol=1e-12)


def same_spectrum(a, b, tol):
    """Every multiplier of ``a`` has one of ``b`` within ``tol`` (matched one to one)."""
    rest = list(b)
    for z in a:
        j = int(np.argmin(np.abs(np.array(rest) - z)))
        assert abs(rest[j] - z) < tol, (z, rest[j])
        rest.pop(j)


@pytest.mark.parametrize("name,alpha", [("hb", 0.3), ("cpnf", 0.2)])
def test_split_multipliers_equal_the_full_monodromy(name, alpha):
    system = preset(name, alpha=alpha)
    split = invariant_split(system)
    c = split.basis.shape[1]
    assert c == 4 and split.quotient_exponents.size == 10           # the gear: 4 of 14 states
    np.testing.assert_allclose(split.basis.T @ split.basis, np.eye(c), atol=1e-12)
    full, red = Flow(system, 1.0, OPTS, ncol=14), Flow(system, 1.0, OPTS, ncol=c)
    p = HBProblem(system, 9)
    for omega, amp in ((0.5, 1.3), (1.45, 2.0), (2.0, 1.0)):
        X = amp * p.linear_solution(omega)     # an impacting trajectory (amp > 1: lam leaves +-b)
        a = _monodromy_multipliers(system, X, omega, 1, full)
        b = _monodromy_multipliers(system, X, omega, 1, red, split)
        assert np.max(np.abs(a)) == pytest.approx(np.max(np.abs(b)), abs=1e-8)
        same_spectrum(a, b, 1e-6)
        # the subspace is invariant: the propagated columns stay in it
        flow = red.at_omega(omega)
        y0 = np.concatenate([_state_at_zero(system, X, omega, 1), split.basis.T.ravel()])
        cols = flow.advance(y0, 0.0, flow.period)[0][14:].reshape(c, 14).T
        assert np.abs(cols - split.basis @ (split.basis.T @ cols)).max() < 1e-8


def test_split_is_none_where_it_saves_nothing():
    assert invariant_split(preset("bevel_dimensional")) is None               # friction
    assert invariant_split(preset("duffing")) is None               # 1 DOF: all controllable


def test_monodromy_stability_uses_the_split_on_the_gear():
    """The FRC with stability="monodromy" gives the multipliers of the full monodromy."""
    system = preset("hb", alpha=0.2)
    res = F.frequency_response(system, (2.0, 2.3), method="aft", harmonics=7,
                               options=F.FRCOptions(stability="monodromy"))
    prob = F.make_problem(system, "aft", harmonics=7)
    full = Flow(system, 1.0, IntegratorOptions(rtol=F.MONODROMY_RTOL, atol=F.MONODROMY_RTOL * 1e-2),
                ncol=14)
    for i in (0, len(res.omega) // 2, len(res.omega) - 1):
        w = float(res.omega[i])
        sol = solve(lambda x: prob.residual(x, w)[:2], prob.linear_solution(w), jac=True)
        assert sol.success and prob.lam_min(sol.x) == pytest.approx(res.lam_min[i], abs=1e-8)
        mu = _monodromy_multipliers(system, prob.expand(sol.x, w), w, 1, full)
        same_spectrum(res.multipliers[i], mu, 1e-6)


def test_period_map_monodromy_from_the_observed_directions():
    """The shooting map integrates 4 tangent columns on the gear (ObservableSplit) and
    rebuilds the full monodromy and the Omega sensitivity of the 14-column integration."""
    from hbgear.hb.reduction import observable_split
    from hbgear.shooting.periodmap import PeriodMap
    system = preset("cpnf", alpha=0.2)
    split = observable_split(system)
    assert split.basis.shape == (14, 4)
    opts = IntegratorOptions(rtol=1e-11, atol=1e-13, propagator=False)
    pm = PeriodMap(system, 1.5, 2, opts, param="omega")
    assert pm.flow(14).ncol == 4 and pm.flow(15).ncol == 5
    full = PeriodMap(system, 1.5, 2, opts, param="omega")
    full.observable = None
    full._flows = {0: full.flow(0), 14: Flow(system, 1.5, opts, ncol=14),
                   15: Flow(system, 1.5, opts, ncol=15, sensitivity="omega")}
    x0 = np.zeros(14)
    x0[6] = 2.5                                   # an impacting start (|lam| > b = 1)
    a, b = pm(x0, 2), full(x0, 2)
    np.testing.assert_allclose(a.x1, b.x1, atol=1e-10)
    np.testing.assert_allclose(a.monodromy, b.monodromy, atol=1e-8 * np.abs(b.monodromy).max())
    np.testing.assert_allclose(a.dphi_dp, b.dphi_dp, atol=1e-8 * np.abs(b.dphi_dp).max())
    assert np.abs(b.monodromy - b.monodromy @ split.basis @ split.basis.T).max() > 1e-3  # not trivial


def _split_and_first_order_matrix(name):
    """The observable split of preset ``name`` (alpha 0.3) and its first-order matrix
    ``A = [[0, I], [-M^-1 K, -M^-1 C]]``, written out here."""
    from hbgear.hb.reduction import observable_split
    system = preset(name, alpha=0.3)
    n = system.ndof
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(system.M, system.K), -np.linalg.solve(system.M, system.C)]])
    return observable_split(system), A


def test_the_flow_on_the_unobservable_subspace_is_the_matrix_exponential():
    # ObservableSplit.null_part(t) = Qn expm(A_nn t) Qn^T, against scipy's expm of the
    # first-order matrix restricted to the subspace, and null_parts at several instants
    from scipy.linalg import expm
    split, A = _split_and_first_order_matrix("cpnf")
    Qn = split.null_basis
    ts = np.array([0.0, 0.07, 0.3, 2.5])
    parts = split.null_parts(ts)
    for t, part in zip(ts, parts):
        ref = Qn @ expm(Qn.T @ A @ Qn * t) @ Qn.T
        assert np.max(np.abs(part - ref)) < 1e-12
        assert np.max(np.abs(split.null_part(t) - part)) < 1e-14


def test_the_periodic_unobservable_part_is_the_fixed_point_of_its_affine_map():
    # periodic_null(x1, t) is the z on the unobservable subspace with
    # z = e^{A t} z + Pn x1 (Pn the orthogonal projector onto it): against scipy's expm
    # of the first-order matrix, for the diagonalised block and the expm fallback
    import dataclasses
    from scipy.linalg import expm
    split, A = _split_and_first_order_matrix("miter7")
    Qn = split.null_basis
    x1 = np.random.default_rng(3).standard_normal(A.shape[0])
    for t in (0.4, 4.3, 40.0):
        En = expm(A * t)
        for sp in (split, dataclasses.replace(split, _eig=None)):
            z = sp.periodic_null(x1, t)
            assert np.max(np.abs(z - Qn @ (Qn.T @ z))) < 1e-12          # on the subspace
            assert np.max(np.abs(z - (En @ z + Qn @ (Qn.T @ x1)))) < 1e-11 * (1 + np.abs(z).max())
