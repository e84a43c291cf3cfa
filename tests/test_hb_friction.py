"""Harmonic balance of the dimensional bevel pair (``bevel_dimensional``) with tooth friction.

References: central finite differences of the AFT residual, the friction force of
``System.friction_force`` sampled in time, the shooting orbits and their monodromy
multipliers (``hbgear.periodic_orbit``, which integrates the friction with its
switching instants), and the exact reduction of Hill's eigenproblem.
"""
import dataclasses

import numpy as np
import pytest

import hbgear
from hbgear import frequency_response
from hbgear.frc.driver import _time_domain_guess
from hbgear.hb import HBProblem, hill
from hbgear.hb.aft import cell_averages
from hbgear.hb.hill import hill_matrices
from hbgear.hb.linear import dynamic_stiffness, excitation_vector
from hbgear.model import preset
from hbgear.solve import SolverOptions, solve
from hbgear.timedomain import Flow

LAM = 6
FD_STEP = 1e-6
FD_RTOL = 1e-8          # measured 1e-10 .. 1e-11 on every case below
SOLVER = SolverOptions(tol=1e-10, max_iter=60)


@pytest.fixture(scope="module")
def seed():
    return preset("bevel_dimensional")


@pytest.fixture(scope="module")
def seed_noclear():
    """Friction without bearing clearance: the elements read ``lam`` only, so the
    condensation has DOFs to eliminate."""
    return preset("bevel_dimensional", bearing_clearance=0.0)


def _point(size_h, n=7, seed=0):
    """Harmonic vector with ``lam`` separating from contact, other DOFs random."""
    rng = np.random.default_rng(seed)
    Q = 0.05 * rng.normal(size=(size_h, n)) / np.arange(1, size_h + 1)[:, None]
    Q[0, LAM], Q[1, LAM], Q[2, LAM] = 0.3, 0.3, 0.2
    return Q.ravel()


def fd_errors(problem, X, omega, h=FD_STEP):
    """Relative deviations of dR/dX and dR/dOmega from central differences."""
    R, J, dR = problem.residual(X, omega)
    J_fd = np.column_stack([(problem.residual(X + h * e, omega)[0]
                             - problem.residual(X - h * e, omega)[0]) / (2 * h)
                            for e in np.eye(X.size)])
    dR_fd = (problem.residual(X, omega + h)[0] - problem.residual(X, omega - h)[0]) / (2 * h)
    scale = max(np.abs(dR).max(), np.abs(R).max(), 1.0)
    return np.abs(J - J_fd).max() / np.abs(J).max(), np.abs(dR - dR_fd).max() / scale


def _solve(problem, omega, guess=None):
    if guess is None:
        guess = _time_domain_guess(problem.full, omega)
        guess = problem.restrict(guess) if problem is not problem.full else guess
    res = solve(lambda X: problem.residual(X, omega)[:2], guess, jac=True, options=SOLVER)
    assert res.success, res.message
    return res.x


def _set_distance(a, b):
    """Largest distance of a multiplier of ``b`` to the nearest one of ``a``."""
    return max(float(np.min(np.abs(np.asarray(a) - x))) for x in b)


# ---- the residual ------------------------------------------------------------------------

@pytest.mark.parametrize("clearance", [True, False])
@pytest.mark.parametrize("condense", [False, True])
@pytest.mark.parametrize("H,nu", [(3, 1), (7, 1), (5, 2)])
def test_jacobians_match_finite_differences(seed, seed_noclear, clearance, condense, H, nu):
    system = seed if clearance else seed_noclear
    p = HBProblem(system, H, nu=nu, N=8 * H + 3, condense=condense)
    assert p._fric is not None
    if condense and not clearance:
        assert list(p.dofs) == [LAM]             # the friction reads lam and lam' only
        assert p._kernel is None                 # the compiled kernel has no friction term
    X = _point(p.fourier.size, seed=H + nu)
    X = p.restrict(X) if condense else X
    err_x, err_w = fd_errors(p, X, 0.87)
    assert err_x < FD_RTOL and err_w < FD_RTOL, (err_x, err_w)


@pytest.mark.parametrize("nu", [1, 2])
def test_residual_equals_the_sampled_time_domain_force(seed, nu):
    """The AFT residual is A X + E^-1 [nonlinear + friction force at tau_j] - F, the
    friction ``mu (A v_A + beta v_B) F_n`` at ``tau_j = nu theta_j / Omega`` with ``F_n``
    from the time signals; A and beta are the cell averages, equal to the point values of
    ``System.friction_force`` except in the cells that hold a jump."""
    omega, H = 0.87, 6
    fr = seed.friction
    p = HBProblem(seed, H, nu=nu, N=64)
    fo = p.fourier
    X = _point(fo.size, seed=3)
    tau = nu * fo.theta / omega
    q, qd = p.reconstruct(X, tau, omega)
    fn = qd @ fr.damping + sum(seed.elements[i].modulation(tau, omega)
                               * seed.elements[i].g(q @ seed.elements[i].direction)
                               for i in fr.elements)
    A_pt, beta_pt = fr.coefficients(tau, omega)
    f_pt = seed.friction_force(q, qd, tau, omega)
    np.testing.assert_allclose(
        f_pt, fr.mu * fn[:, None] * (A_pt[:, None] * fr.vector_a + beta_pt[:, None] * fr.vector_b),
        rtol=0, atol=1e-15)
    A_c, beta_c = cell_averages(fr, fo)
    f_cell = fr.mu * fn[:, None] * (A_c[:, None] * fr.vector_a + beta_c[:, None] * fr.vector_b)
    differ = np.flatnonzero(np.abs(f_cell - f_pt).max(axis=1) > 1e-15)
    assert differ.size == 3 * nu                 # one cell per jump of A (3 per mesh cycle)
    A, _ = dynamic_stiffness(seed.M, seed.C, seed.K, fo, omega)
    F, _ = excitation_vector(seed, fo, omega)
    R_time = A @ X + (fo.E_inv @ (seed.nonlinear_force(q, tau, omega) + f_cell)).ravel() - F
    assert np.abs(fo.E_inv @ f_cell).max() > 1e-4                 # the friction is there
    np.testing.assert_allclose(p.residual(X, omega)[0], R_time, rtol=0, atol=1e-13)


def test_cell_averages_are_exact_means_and_point_values_off_the_jumps(seed):
    fr = seed.friction
    fo = HBProblem(seed, 5, N=64).fourier
    A, beta = cell_averages(fr, fo)
    # the cells tile the period: their mean is the exact mean of A over the mesh cycle
    widths = np.diff(np.append(fr.phases, 1.0))
    assert A.mean() == pytest.approx(float(np.dot(fr.signs, widths)), abs=1e-14)
    A_pt, beta_pt = fr.coefficients(fo.theta, 1.0)
    jump = np.zeros(fo.N, dtype=bool)
    for ph in fr.phases[1:]:                 # A and beta are continuous at phase 0 here
        jump |= np.abs(((np.arange(fo.N) / fo.N - ph + 0.5) % 1.0) - 0.5) < 0.5 / fo.N
    assert jump.sum() == 3                   # one cell per jump
    np.testing.assert_allclose(A[~jump], A_pt[~jump], atol=1e-15)
    np.testing.assert_allclose(beta[~jump], beta_pt[~jump], atol=1e-14)
    assert np.all(np.abs(A[jump] - A_pt[jump]) > 1e-3)   # a weighted value on them


def test_zero_friction_coefficient_is_the_plain_residual(seed):
    """mu = 0 skips the friction entirely: bit-identical to the model without it."""
    zero = dataclasses.replace(seed, friction=dataclasses.replace(seed.friction, mu=0.0))
    plain = dataclasses.replace(seed, friction=None)
    assert preset("bevel_dimensional", mu=0.0).friction is None
    for condense in (False, True):
        a, b = HBProblem(zero, 7, condense=condense), HBProblem(plain, 7, condense=condense)
        assert a._fric is None and a.options.N == b.options.N
        X = _point(a.fourier.size, seed=1)
        X = a.restrict(X) if condense else X
        for u, v in zip(a.residual(X, 0.9), b.residual(X, 0.9)):
            assert np.array_equal(u, v)
    # and the friction does change the residual (the comparison above can fail)
    X = _point(15, seed=1)
    assert np.abs(HBProblem(seed, 7).residual(X, 0.9)[0]
                  - HBProblem(plain, 7).residual(X, 0.9)[0]).max() > 1e-4


def test_condensed_solution_expands_to_the_full_one(seed_noclear):
    omega = 1.4
    cond = HBProblem(seed_noclear, 15, condense=True)
    full = HBProblem(seed_noclear, 15)
    assert cond.size == 31 and full.size == 217
    Xc = _solve(cond, omega)
    Xf = _solve(full, omega, guess=cond.expand(Xc, omega) + 1e-4)
    np.testing.assert_allclose(cond.expand(Xc, omega), Xf, atol=1e-10)
    assert np.abs(full.residual(cond.expand(Xc, omega), omega)[0]).max() < 1e-11
    assert np.abs(Xf.reshape(31, 7)[:, :LAM]).max() > 1e-3        # the bearings do move


# ---- against shooting --------------------------------------------------------------------

@pytest.mark.parametrize("omega,contact", [(0.3, True), (1.4, False)])
def test_hb_converges_to_the_shooting_orbit(seed, omega, contact):
    """Stable period-1 orbits: always in contact (0.3) and separating (1.4).  The error
    of lam's extremes decreases with H (Gibbs: the friction force jumps); measured at
    0.3: 8.2e-5 (H=5), 1.4e-5 (10), 4.4e-6 (15), 1.0e-6 (20); at 1.4: 1.2e-4, 9.8e-6,
    1.9e-5, 4.6e-6 at the default N (the dead zone's O(1/N^2) adds to it).  Over the
    period q is within 1.1e-5 of the orbit at H = 20 and q' within 1.2e-4 (the velocity
    has kinks where the friction force jumps)."""
    orb = hbgear.periodic_orbit(seed, omega, period=1)
    assert orb.success and orb.stable
    assert (orb.lam_min > seed.mesh.b) == contact
    errors, X = [], None
    for H in (5, 10, 20):
        p = HBProblem(seed, H)
        if X is not None:
            Q = np.zeros((p.fourier.size, 7))
            Q[:X.size // 7] = X.reshape(-1, 7)
            X = Q.ravel()
        X = _solve(p, omega, X)
        lo, hi = p.extrema(X)
        errors.append(max(abs(lo - orb.lam_min), abs(hi - orb.lam_max)))
    assert errors[0] > 2 * errors[2], errors
    assert errors[1] < 3e-5 and errors[2] < 1e-5, errors
    # the time series too, not only its extremes
    flow = Flow(seed, omega)
    tau = flow.period * np.arange(64) / 64
    _, y = flow.advance(orb.x0, 0.0, flow.period, tau)
    q, qd = p.reconstruct(X, tau, omega)
    assert np.abs(q - y[:, :7]).max() < 3e-5 and np.abs(qd - y[:, 7:]).max() < 3e-4


@pytest.mark.parametrize("omega", [0.3, 1.2, 1.4, 1.6])
def test_hill_multipliers_agree_with_shooting(seed, omega):
    """Hill's method with the friction couplings against the monodromy of the shooting
    orbit (measured set distance 4e-7 .. 5e-4); the frictionless Hill is off by 5e-4 ..
    5e-2 there, so the friction terms are what makes the agreement."""
    p = HBProblem(seed, 20, condense=True)
    X = _solve(p, omega)
    # the shooting orbit of period 1 through the HB state (at 1.6 the attractor a transient
    # reaches has period 2: the HB curve's period-1 orbit is not it); the multipliers come
    # from the monodromy, independently of Hill's method
    q, qd = p.reconstruct(X, np.zeros(1), omega)
    orb = hbgear.periodic_orbit(seed, omega, period=1, guess=np.concatenate([q[0], qd[0]]))
    assert orb.period == 1
    hr = hill(p, X, omega, harmonics=10)
    d = _set_distance(hr.multipliers, orb.multipliers)
    assert d < 6e-4, d
    assert hr.stable == orb.stable
    plain = dataclasses.replace(seed, friction=None)
    X0 = _solve(HBProblem(plain, 20, condense=True), omega, X)
    d0 = _set_distance(hill(HBProblem(plain, 20, condense=True), X0, omega, harmonics=10
                            ).multipliers, orb.multipliers)
    assert d0 > 2 * d, (d, d0)


def test_reduced_hill_spectrum_is_in_the_full_quadratic_one(seed_noclear):
    """The reduction with the friction couplings keeps exact exponents: each one is an
    eigenvalue of the full quadratic Hill problem (Delta_1 holds the viscous friction)."""
    omega = 1.4
    p = HBProblem(seed_noclear, 15, condense=True)
    X = _solve(p, omega)
    hr = hill(p, X, omega, harmonics=5)
    D2, D1, D0 = hill_matrices(p, X, omega, harmonics=5)
    m = D2.shape[0]
    Ai = np.linalg.inv(D2)
    lam = np.linalg.eigvals(np.block([[np.zeros((m, m)), np.eye(m)], [-Ai @ D0, -Ai @ D1]]))
    assert max(np.min(np.abs(lam - x)) for x in hr.exponents) < 1e-9
    # Delta_1 holds the viscous friction: it differs from I (x) C + 2 w D (x) M
    D1_plain = (np.kron(np.eye(11), seed_noclear.C)
                + 2 * omega * np.kron(p.fourier.D[:11, :11], seed_noclear.M))
    assert np.abs(D1 - D1_plain).max() > 1e-3


# ---- frequency_response ------------------------------------------------------------------

def test_frequency_response_with_friction_runs_and_is_confirmed_by_shooting(seed):
    res = frequency_response(seed, omega=(1.35, 1.45), method="aft", harmonics=15,
                             verify="shooting", verify_every=2)
    assert res.success and res.omega.size >= 3
    assert res.omega.min() == pytest.approx(1.35) and res.omega.max() == pytest.approx(1.45)
    v = res.verification
    assert all(v["converged"]) and v["stability_mismatches"] == 0
    assert v["max_d_lam"] < 5e-5, v["max_d_lam"]
    np.testing.assert_allclose(v["max_abs_mu_hb"], v["max_abs_mu_shooting"], atol=5e-5)   # measured 1.4e-5
    assert not res.stable.all() and res.stable.any()        # it crosses a stability change
    i = int(np.argmin(np.abs(res.omega - 1.42)))
    orb = hbgear.periodic_orbit(seed, float(res.omega[i]), period=1)
    assert abs(orb.lam_min - res.lam_min[i]) < 5e-5 and abs(orb.lam_max - res.lam_max[i]) < 5e-5


def test_describing_function_refuses_friction(seed):
    with pytest.raises(ValueError, match="method='aft'"):
        frequency_response(seed, omega=(0.5, 0.6), method="df")
