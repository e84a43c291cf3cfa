"""Tests of Hill's method (hbgear.hb.hill) against monodromy matrices from solve_ivp,
the Mathieu transition curves and the eigenvalues of linear systems."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, linear_sum_assignment

from hbgear import FRCOptions
from hbgear.hb import DFProblem, HBProblem, hill, hill_matrices
from hbgear.model import preset

LAM = 6
RTOL, ATOL = 1e-12, 1e-13


def newton(problem, X, omega, tol=1e-12, maxiter=50):
    for _ in range(maxiter):
        R, J, _ = problem.residual(X, omega)
        dX = np.linalg.solve(J, -R)
        X = X + dX
        if np.linalg.norm(dX) <= tol * (1.0 + np.linalg.norm(X)):
            return X
    raise AssertionError("Newton did not converge")


def assert_same_multiset(actual, desired, atol):
    """Equal as multisets of complex numbers (an optimal one-to-one matching): sorting
    near-equal values, e.g. repeated bearing exponents, depends on their last bits."""
    cost = np.abs(np.asarray(actual)[:, None] - np.asarray(desired)[None, :])
    rows, cols = linear_sum_assignment(cost)
    assert len(actual) == len(desired) and cost[rows, cols].max() < atol, (actual, desired)


def monodromy(rhs, y0, period, h=None):
    """Monodromy matrix: exact columns for a linear rhs (h=None), else central differences."""
    def flow(y):
        return solve_ivp(rhs, (0.0, period), y, method="DOP853", rtol=RTOL, atol=ATOL).y[:, -1]
    eye = np.eye(len(y0))
    if h is None:
        return np.column_stack([flow(e) for e in eye])
    return np.column_stack([(flow(y0 + h * e) - flow(y0 - h * e)) / (2 * h) for e in eye])


# ------------------------------------------------------------------------------ Mathieu
def mathieu_multipliers(delta, eps, zeta, nu):
    rhs = lambda t, y: [y[1], -2 * zeta * y[1] - (delta + eps * np.cos(t)) * y[0]]
    return np.linalg.eigvals(monodromy(rhs, np.zeros(2), 2 * np.pi * nu))


@pytest.mark.parametrize("nu", [1, 2])
@pytest.mark.parametrize("delta,eps,zeta,unstable", [
    (0.25, 0.1, 0.0, True),     # centre of the first tongue, 1/4 +- eps/2
    (0.22, 0.1, 0.0, True),     # inside, near the lower edge 0.2
    (0.29, 0.1, 0.0, True),     # inside, near the upper edge 0.3 - eps^2/8
    (0.19, 0.1, 0.0, False),    # below the tongue
    (0.32, 0.1, 0.0, False),    # above the tongue
    (0.6, 0.3, 0.0, False),
    (1.0, 0.2, 0.0, True),      # second tongue (delta = 1), positive multipliers
    (0.25, 0.2, 0.02, True),    # damped
    (0.4, 0.2, 0.02, False),
])
def test_mathieu_multipliers_equal_monodromy(delta, eps, zeta, unstable, nu):
    system = preset("mathieu", delta=delta, eps=eps, zeta=zeta)
    p = HBProblem(system, 12, nu=nu)
    result = hill(p, np.zeros(p.size), 1.0)
    ref = mathieu_multipliers(delta, eps, zeta, nu)
    # compare the characteristic polynomials (independent of the order of the multipliers)
    np.testing.assert_allclose(np.poly(result.multipliers), np.poly(ref).real, atol=1e-6)
    assert result.stable == (not unstable)
    assert result.multipliers.shape == (2,) and result.period == pytest.approx(2 * np.pi * nu)
    np.testing.assert_allclose(result.multipliers, np.exp(result.exponents * result.period))


@pytest.mark.parametrize("sign", [+1, -1])
def test_mathieu_transition_curves(sign):
    """Period-doubling boundaries delta = 1/4 +- eps/2 - eps^2/8 + O(eps^3): a multiplier at -1,
    i.e. the sum of the two multipliers (det = 1) crosses -2."""
    eps = 0.1

    def trace_plus_two(delta):
        p = HBProblem(preset("mathieu", delta=delta, eps=eps), 10)
        return float(np.sum(hill(p, np.zeros(p.size), 1.0).multipliers).real) + 2.0

    lo, hi = (0.26, 0.36) if sign > 0 else (0.14, 0.24)
    delta_c = brentq(trace_plus_two, lo, hi, xtol=1e-12)
    expected = 0.25 + sign * eps / 2 - eps**2 / 8
    assert abs(delta_c - expected) < eps**3 / 16


# ------------------------------------------------------------------------------ linear systems
@pytest.mark.parametrize("H,nu", [(1, 1), (5, 1), (6, 2)])
def test_linear_oscillator_exponents_are_eigenvalues(H, nu):
    zeta = 0.025
    p = HBProblem(preset("duffing", gamma=0.0, zeta=zeta), H, nu=nu)
    X = p.linear_solution(1.3)
    result = hill(p, X, 1.3)
    eig = np.array([-zeta + 1j * np.sqrt(1 - zeta**2), -zeta - 1j * np.sqrt(1 - zeta**2)])
    np.testing.assert_allclose(np.sort_complex(result.exponents), np.sort_complex(eig), atol=1e-10)
    assert result.stable and np.all(np.abs(result.kappa) < 1e-10)


@pytest.mark.parametrize("condense", [False, True])
def test_gear_in_permanent_contact_exponents_are_linear_eigenvalues(condense):
    """No stiffness modulation, small excitation: the orbit never separates, the linearised
    system is time-invariant, and its 14 exponents (five near-double bearing pairs) are
    the eigenvalues of the contact system with the non-symmetric M."""
    system = preset("cpnf", alpha=0.0, f_e=0.01)
    p = HBProblem(system, 6, condense=condense)
    X = newton(p, p.linear_solution(1.3), 1.3)
    assert p.lam_min(X) > system.mesh.b
    result = hill(p, X, 1.3)
    assert_same_multiset(result.exponents, system.linear_eigenvalues(contact=True), 1e-8)
    assert result.multipliers.shape == (14,) and result.stable


def test_hill_matrices_form():
    system = preset("cpnf")
    p = HBProblem(system, 3)
    D2, D1, D0 = hill_matrices(p, p.linear_solution(1.4), 1.4)
    fo = p.fourier
    np.testing.assert_allclose(D2, np.kron(np.eye(7), system.M), atol=1e-15)
    np.testing.assert_allclose(D1, np.kron(np.eye(7), system.C) + 2.8 * np.kron(fo.D, system.M),
                               atol=1e-15)
    # in permanent contact the exact-arc and the AFT dead-zone blocks coincide
    assert p.lam_min(p.linear_solution(1.4)) > system.mesh.b
    np.testing.assert_allclose(D0, p.residual(p.linear_solution(1.4), 1.4)[1], atol=1e-12)


# ------------------------------------------------------------------------------ Duffing
def _duffing_points(omega, zeta=0.025, gamma=0.1, F=0.18):
    """First-harmonic amplitudes of q'' + 2 zeta q' + q + gamma q^3 = F cos(W t) (all branches)."""
    k, c, d = 1 - omega**2, 0.75 * gamma, 2 * zeta * omega
    roots = np.roots([c * c, 2 * k * c, k * k + d * d, -F * F])
    A2 = np.sort(roots[np.abs(roots.imag) < 1e-9].real)
    out = []
    for A in np.sqrt(A2[A2 > 0]):
        kk = k + c * A * A
        out.append(np.linalg.solve([[kk, d], [-d, kk]], [F, 0.0]))
    return out


@pytest.mark.parametrize("omega,branch,stable", [(0.8, 0, True), (1.2, 0, True), (1.2, 1, False),
                                                  (1.2, 2, True)])
def test_duffing_hill_equals_shooting_monodromy(omega, branch, stable):
    p = HBProblem(preset("duffing"), 9)
    c, s = _duffing_points(omega)[branch]
    X0 = np.zeros(p.size)
    X0[1], X0[2] = c, s
    X = newton(p, X0, omega)
    result = hill(p, X, omega)
    q, dq = p.reconstruct(X, [0.0], omega)
    rhs = lambda t, y: [y[1], -0.05 * y[1] - y[0] - 0.1 * y[0] ** 3 + 0.18 * np.cos(omega * t)]
    mu = np.linalg.eigvals(monodromy(rhs, np.array([q[0, 0], dq[0, 0]]), 2 * np.pi / omega, h=1e-6))
    assert abs(result.max_abs - np.abs(mu).max()) < 1e-4
    assert result.stable == stable
    if not stable:       # the middle branch: a real multiplier > 1 (saddle-node type)
        top = result.multipliers[0]
        assert abs(top.imag) < 1e-8 and top.real > 1.05


def test_df_problem_hill_is_the_h1_approximation():
    """For the Duffing, Hill on the DF Jacobian equals Hill on the AFT with H = 1 (the
    DF of a cubic is exact to the first harmonic)."""
    omega = 1.2
    c, s = _duffing_points(omega)[1]
    d = DFProblem(preset("duffing"))
    X = newton(d, np.array([0.0, c, s]), omega)
    a = HBProblem(preset("duffing"), 1)
    np.testing.assert_allclose(hill(d, X, omega).multipliers, hill(a, X, omega).multipliers,
                               atol=1e-10)
    assert not hill(d, X, omega).stable


# ------------------------------------------------------------------------------ gear
def _gear_monodromy(system, y0, omega):
    """Monodromy of the gear from its variational equation, integrated with the state."""
    n = system.ndof
    Minv = np.linalg.inv(system.M)
    MK, MC = Minv @ system.K, Minv @ system.C
    W = np.array([e.direction for e in system.elements])
    MV = np.array([Minv @ e.vector for e in system.elements])

    def rhs(t, y):
        x, v, Phi = y[:n], y[n:2 * n], y[2 * n:].reshape(2 * n, 2 * n)
        u = W @ x
        mod = np.array([e.modulation(t, omega) for e in system.elements])
        g = np.array([e.g(ui) for e, ui in zip(system.elements, u)])
        dg = np.array([e.dg(ui) for e, ui in zip(system.elements, u)])
        acc = Minv @ system.force(t, omega) - MC @ v - MK @ x - MV.T @ (mod * g)
        stiff = MV.T @ ((mod * dg)[:, None] * (W @ Phi[:n]))
        dPhi = np.vstack([Phi[n:], -MK @ Phi[:n] - MC @ Phi[n:] - stiff])
        return np.concatenate([v, acc, dPhi.ravel()])

    y = np.concatenate([y0, np.eye(2 * n).ravel()])
    sol = solve_ivp(rhs, (0.0, 2 * np.pi / omega), y, method="DOP853", rtol=1e-11, atol=1e-12)
    return sol.y[2 * n:, -1].reshape(2 * n, 2 * n)


@pytest.fixture(scope="module")
def gear_orbit():
    """A separating orbit of the 7-DOF gear (alpha = 0.2, f_e = 0.2, Omega = 1.6), H = 15,
    N = 256, and the multipliers of its monodromy matrix."""
    system = preset("cpnf", f_e=0.2)
    cond = HBProblem(system, 15, N=256, condense=True)
    X = cond.linear_solution(1.9)
    for omega in np.arange(1.9, 1.6 - 1e-9, -0.02):
        X = newton(cond, X, omega)
    omega = 1.6
    q, dq = cond.full.reconstruct(cond.expand(X, omega), [0.0], omega)
    mu = np.linalg.eigvals(_gear_monodromy(system, np.concatenate([q[0], dq[0]]), omega))
    return cond, X, omega, mu


@pytest.mark.parametrize("exact_contact,tol", [(True, 1e-4), (False, 1e-2)])
def test_gear_separating_orbit_hill_equals_shooting(gear_orbit, exact_contact, tol):
    """All 14 Hill multipliers against the monodromy matrix. With the AFT-sampled dead-zone
    Jacobian (exact_contact=False) the mesh multipliers are off by about 3e-3 (O(1/N));
    with the located contact arcs by about 2e-5."""
    cond, X, omega, mu = gear_orbit
    assert cond.lam_min(X) < cond.system.mesh.b      # the teeth separate
    result = hill(cond, X, omega, exact_contact=exact_contact)
    cost = np.abs(result.multipliers[:, None] - mu[None, :])
    rows, cols = linear_sum_assignment(cost)
    error = cost[rows, cols].max()
    assert error < tol
    if not exact_contact:
        assert error > 1e-3       # the O(1/N) error that exact_contact removes
    assert result.stable == bool(np.abs(mu).max() < 1)


def test_hill_bad_tolerance():
    p = HBProblem(preset("duffing"), 3)
    with pytest.raises(ValueError, match="tol must be >= 0, got -1"):
        hill(p, np.zeros(p.size), 1.0, tol=-1)


@pytest.mark.parametrize("nu", [1, 2])
def test_exact_contact_galerkin_equals_finely_sampled_aft(nu):
    """The located-arc Galerkin matrix of m(theta) chi(|u| > b) against the AFT with 2^18
    samples (whose own error is O(2^-18)), for a phase-shifted modulation and u crossing
    both +b and -b."""
    from hbgear.hb import Fourier
    from hbgear.hb.contact import contact_arcs, deadzone_galerkin
    from hbgear.hb.linear import modulation_samples
    from hbgear.model import Element, Modulation

    fo, fine = Fourier(6, nu=nu), Fourier(6, 2**18, nu=nu)
    U = np.zeros(13)
    U[0], U[1], U[2], U[5] = 0.3, 1.4, -0.6, 0.25
    element = Element("deadzone", [1.0], [1.0], gap=1.0,
                      modulation=Modulation(0.8, ((1, 0.3, 0.5), (2, 0.1, -1.2))))
    exact = deadzone_galerkin(U, element.modulation, fo, 1.0)
    slope = modulation_samples(element, fine) * element.dg(fine.E @ U)
    sampled = fine.E_inv @ (slope[:, None] * fine.E)
    np.testing.assert_allclose(exact, sampled, atol=2e-5)
    alpha, beta = contact_arcs(U, fo, 1.0)
    u_edges = fo.basis(np.concatenate([alpha, beta]))[0] @ U
    np.testing.assert_allclose(np.abs(u_edges[(alpha > 0).tolist() + (beta < 2 * np.pi).tolist()]),
                               1.0, atol=1e-12)
    assert np.any(u_edges < 0) and np.any(u_edges > 0)     # both flanks are met


# ------------------------------------------------------------------------------ reduction
def _full_hill_spectrum(problem, X, omega, H):
    """All eigenvalues of the quadratic Hill problem (the companion of hill_matrices)."""
    D2, D1, D0 = hill_matrices(problem, X, omega, harmonics=H)
    size = D0.shape[0]
    Minv = np.linalg.inv(D2)
    comp = np.block([[np.zeros((size, size)), np.eye(size)], [-Minv @ D0, -Minv @ D1]])
    return np.linalg.eigvals(comp)


@pytest.mark.parametrize("nu", [1, 2])
def test_reduced_hill_spectrum_is_the_full_one(gear_orbit, nu):
    """The reduction (hbgear.hb.reduction) is exact: the first-order Hill matrix of the
    coupled block (r = 4 of the gear's 14 states) and the copies lambda + i m w of the
    time-invariant blocks' eigenvalues make up the whole quadratic Hill spectrum."""
    from hbgear.hb.hill import element_galerkin
    from hbgear.hb.reduction import reduce_system, reduced_hill_matrix
    cond, X, omega, _ = gear_orbit
    H = 4
    if nu == 2:      # the same orbit seen as a period-2 solution: harmonics 0, 2, 4, ...
        p2 = HBProblem(cond.system, 2 * cond.fourier.H, nu=2, N=512, condense=True)
        Q = X.reshape(-1, cond.dofs.size)
        Q2 = np.zeros((p2.fourier.size, cond.dofs.size))
        Q2[0], Q2[3::4], Q2[4::4] = Q[0], Q[1::2], Q[2::2]
        cond, X, H = p2, Q2.ravel(), 8
    red = reduce_system(cond.system)
    assert red.r == 4 and red.lti_exponents.size == 10
    w = omega / nu
    k = 2 * H + 1
    block = np.linalg.eigvals(reduced_hill_matrix(red, element_galerkin(cond, X, harmonics=H),
                                                  cond.fourier.D[:k, :k], w))
    copies = (red.lti_exponents[:, None] + 1j * w * np.arange(-H, H + 1)[None, :]).ravel()
    full = _full_hill_spectrum(cond, X, omega, H)
    assert full.size == block.size + copies.size
    # the six bearing modes are a near-double eigenvalue: their copies agree to ~sqrt(eps)
    assert_same_multiset(np.concatenate([block, copies]), full, 1e-6)
    result = hill(cond, X, omega, harmonics=H)
    assert result.multipliers.shape == (14,)
    assert np.all(np.min(np.abs(result.exponents[:, None] - full[None, :]), axis=1) < 1e-6)


@pytest.mark.parametrize("name,kw,r", [("duffing", {}, 2), ("spur1dof", {}, 2), ("cpnf", {}, 4),
                                       ("duffing", dict(gamma=0.0), 0)])
def test_reduction_orders(name, kw, r):
    """gamma = 0: the cubic element feeds back nothing, so nothing is coupled."""
    from hbgear.hb.reduction import reduce_system
    system = preset(name, **kw)
    red = reduce_system(system)
    assert red.r == r and red.lti_exponents.size == 2 * system.ndof - r
    assert red.A0.shape == (r, r) and red.BC.shape == (len(system.elements), r, r)


def test_reduction_of_a_linear_system_keeps_its_eigenvalues():
    from hbgear.hb.reduction import reduce_system
    from hbgear.model import System
    system = preset("cpnf", alpha=0.0)
    linear = System(M=system.M, C=system.C, K=system.K + np.diag(np.r_[np.zeros(6), 1.0]),
                    elements=(), mean_force=system.mean_force)
    red = reduce_system(linear)
    assert red.r == 0
    n = linear.ndof
    Minv = np.linalg.inv(linear.M)
    A0 = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ linear.K, -Minv @ linear.C]])
    assert_same_multiset(red.lti_exponents, np.linalg.eigvals(A0), 1e-8)


@pytest.mark.parametrize("omega", [0.7, 1.3])
def test_hill_converges_to_the_exact_monodromy_of_a_unilateral_contact(omega):
    """For a piecewise-constant linearisation (a unilateral spring of stiffness 100, NLvib
    example 03's system) the monodromy about a given trajectory is a product of three
    matrix exponentials over the located contact arc.  Hill's multipliers converge to it
    as the truncation grows, about tenfold per doubling of H (the reduced problem keeps
    H = 80 at size 4 x 161)."""
    from scipy.linalg import expm
    from hbgear.hb.contact import contact_arcs
    from hbgear.model import Element, Harmonic, System
    K = np.array([[1.0, -1.0], [-1.0, 2.0]])
    C = 0.03 * K
    system = System(np.eye(2), C, K, (Element("unilateral", [1, 0], [100.0, 0], gap=1.0),),
                    [0.0, 0.0], (Harmonic(1, [0.0, 0.1], [0.0, 0.0]),))
    Ac = np.block([[np.zeros((2, 2)), np.eye(2)], [-(K + np.diag([100.0, 0.0])), -C]])
    Af = np.block([[np.zeros((2, 2)), np.eye(2)], [-K, -C]])
    errors = []
    for H in (20, 40, 80):
        p = HBProblem(system, H, N=4 * H + 1)
        X = np.zeros(p.size)                    # u = 0.3 + 0.8 cos(theta) - 0.1 sin(2 theta)
        X[0], X[2], X[8] = 0.3, 0.8, -0.1
        alpha, beta = contact_arcs(X.reshape(-1, 2)[:, 0], p.fourier, 1.0, one_sided=True)
        assert alpha.size == 1 or (alpha.size == 2 and alpha[0] == 0.0)
        arcs = sorted(zip(alpha / omega, beta / omega))
        Phi, t = np.eye(4), 0.0
        for a, b in arcs:
            Phi = expm(Ac * (b - a)) @ expm(Af * (a - t)) @ Phi
            t = b
        Phi = expm(Af * (2 * np.pi / omega - t)) @ Phi
        exact = np.linalg.eigvals(Phi)
        mu = hill(p, X, omega).multipliers
        cost = np.abs(mu[:, None] - exact[None, :])
        rows, cols = linear_sum_assignment(cost)
        errors.append(cost[rows, cols].max())
    # measured: 0.85, 0.096, 0.0097 at Omega = 0.7 and 0.018, 3.2e-3, 3.0e-4 at 1.3
    assert errors[2] < 0.02 and errors[1] > 4 * errors[2] and errors[0] > errors[1], errors


def test_df_reduced_hill_spectrum_is_the_full_one():
    """The DF's Jacobian has the same element form (its blocks are the derivatives of the
    describing functions), so its reduced Hill spectrum is its companion spectrum too."""
    from hbgear.hb.reduction import reduce_system, reduced_hill_matrix
    from hbgear import frequency_response
    system = preset("hb", alpha=0.2)
    d = DFProblem(system)
    r = frequency_response(system, (1.3, 1.45), method="df", options=FRCOptions(stability=False),
                           throw=False)     # partial (the start at 1.45 fails): enough here
    i = int(np.argmin(r.lam_min))                    # a separating DF orbit
    X, omega = r.X[i], float(r.omega[i])
    assert np.abs(d.residual(X, omega)[0]).max() < 1e-10 and d.lam_min(X) < system.mesh.b
    red = reduce_system(system)
    block = np.linalg.eigvals(reduced_hill_matrix(red, d.element_projections(X)[1], d.fourier.D,
                                                  omega))
    copies = (red.lti_exponents[:, None] + 1j * omega * np.arange(-1, 2)[None, :]).ravel()
    D2, D1, D0 = hill_matrices(d, X, omega)
    Minv = np.linalg.inv(D2)
    size = D0.shape[0]
    full = np.linalg.eigvals(np.block([[np.zeros((size, size)), np.eye(size)],
                                       [-Minv @ D0, -Minv @ D1]]))
    assert_same_multiset(np.concatenate([block, copies]), full, 1e-6)
