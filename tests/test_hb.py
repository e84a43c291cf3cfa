"""Tests of hbgear.hb: Fourier basis, AFT and describing-function HB.

References: numerical quadrature of the dead zone, the exact linear FRF, central
finite differences of every residual, and a time integration by scipy's DOP853.
"""
import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from hbgear.hb import DFProblem, Fourier, HBOptions, HBProblem, deadzone_df, default_samples
from hbgear.hb import describing as dfm
from hbgear.model import Element, Harmonic, Modulation, System, preset

LAM = 6
FD_STEP = 1e-6
FD_RTOL = 1e-6


def newton(problem, X, omega, tol=1e-12, maxiter=50):
    """Plain Newton on problem.residual; returns (X, converged)."""
    for _ in range(maxiter):
        R, J, _ = problem.residual(X, omega)
        dX = np.linalg.solve(J, -R)
        X = X + dX
        if np.linalg.norm(dX) <= tol * (1.0 + np.linalg.norm(X)):
            return X, True
    return X, False


def sweep(problem, omegas):
    """Natural-parameter sweep from the linear solution at omegas[0]; returns X at omegas[-1]."""
    X = problem.linear_solution(omegas[0])
    for om in omegas:
        X, ok = newton(problem, X, om)
        assert ok, om
    return X


def fd_errors(problem, X, omega, h=FD_STEP):
    """Relative deviations of dR/dX and dR/dOmega from central differences."""
    R, J, dR = problem.residual(X, omega)
    cols = [(problem.residual(X + h * e, omega)[0] - problem.residual(X - h * e, omega)[0]) / (2 * h)
            for e in np.eye(X.size)]
    J_fd = np.column_stack(cols)
    dR_fd = (problem.residual(X, omega + h)[0] - problem.residual(X, omega - h)[0]) / (2 * h)
    scale = max(np.abs(dR).max(), np.abs(R).max(), 1.0)
    return np.abs(J - J_fd).max() / np.abs(J).max(), np.abs(dR - dR_fd).max() / scale


# ------------------------------------------------------------------------------ fourier
def test_fourier_round_trip():
    fo = Fourier(4, 32)
    th = fo.theta
    expect = np.zeros(9)
    expect[1] = 1.0
    np.testing.assert_allclose(fo.coefficients(np.cos(th)), expect, atol=1e-14)
    expect = np.zeros(9)
    expect[fo.index(3, "sin")] = 1.0
    np.testing.assert_allclose(fo.coefficients(np.sin(3 * th)), expect, atol=1e-14)
    np.testing.assert_allclose(fo.coefficients(np.full(32, 2.5))[0], 2.5)
    np.testing.assert_allclose(fo.E_inv @ fo.E, np.eye(9), atol=1e-14)
    # derivative operator: d/dtheta cos 2 theta = -2 sin 2 theta
    U = np.zeros(9)
    U[fo.index(2, "cos")] = 1.0
    dU = np.zeros(9)
    dU[fo.index(2, "sin")] = -2.0
    np.testing.assert_allclose(fo.D @ U, dU)
    rng = np.random.default_rng(0)
    U = rng.normal(size=9)
    _, du = fo.synthesize(U, th)
    np.testing.assert_allclose(du, fo.E @ (fo.D @ U), atol=1e-12)
    assert list(fo.orders) == [0, 1, 1, 2, 2, 3, 3, 4, 4]


def test_fourier_validation_and_defaults():
    # the power of two at or above 8H (kinks need ~8 samples per harmonic), at least 16
    assert default_samples(7) == 64 and default_samples(1) == 16 and default_samples(8) == 64
    assert default_samples(15) == 128 and default_samples(21) == 256
    assert Fourier(7, 29).N == 29   # 4H + 1 is allowed
    with pytest.raises(ValueError, match=r"N \(time samples\) must be >= 4H\+1 = 29.*got 28"):
        Fourier(7, 28)
    with pytest.raises(ValueError, match="H .* must be an integer >= 1, got 0"):
        Fourier(0)
    with pytest.raises(ValueError, match="nu .* must be an integer >= 1, got 0"):
        Fourier(3, nu=0)
    with pytest.raises(ValueError, match="nu"):
        HBOptions(H=3, nu=1.5)


def test_extrema_and_reconstruct():
    fo = Fourier(3)
    U = np.zeros(7)
    U[0], U[fo.index(3, "cos")], U[fo.index(1, "sin")] = 0.5, 2.0, 1e-3
    th = np.linspace(0, 2 * np.pi, 200001)
    u = fo.basis(th)[0] @ U
    lo, hi = fo.extrema(U)
    assert abs(lo - u.min()) < 1e-9 and abs(hi - u.max()) < 1e-9
    assert lo <= u.min() + 1e-15 and hi >= u.max() - 1e-15
    # reconstruct: q' from the problem equals the finite difference of q in tau, with nu = 2
    p = HBProblem(preset("spur1dof"), 4, nu=2)
    X = np.random.default_rng(1).normal(size=p.size)
    tau = np.linspace(0.0, 3.0, 7)
    q, dq = p.reconstruct(X, tau, 1.3)
    h = 1e-6
    fd = (p.reconstruct(X, tau + h, 1.3)[0] - p.reconstruct(X, tau - h, 1.3)[0]) / (2 * h)
    np.testing.assert_allclose(dq, fd, atol=1e-8)
    # period nu T = 2 * 2 pi / Omega
    np.testing.assert_allclose(p.reconstruct(X, tau + 4 * np.pi / 1.3, 1.3)[0], q, atol=1e-12)


# ------------------------------------------------------------------------------ jacobians
def _gear_point(kind, size_h, n=7, seed=0):
    """Harmonic vector with lam in contact, separating or double-sided, other DOFs random."""
    rng = np.random.default_rng(seed)
    Q = 0.05 * rng.normal(size=(size_h, n)) / np.arange(1, size_h + 1)[:, None]
    mean, c1, s1 = {"contact": (1.6, 0.2, 0.1), "separating": (0.9, 0.5, 0.4),
                    "double": (0.2, 1.5, 1.2)}[kind]
    Q[0, LAM], Q[1, LAM], Q[2, LAM] = mean, c1, s1
    return Q.ravel()


MODELS = {
    "cpnf": lambda: preset("cpnf", alpha=0.2),
    "cpnf2": lambda: preset("cpnf", alpha=0.2, f_v=0.05, stiffness_harmonics=((2, 0.07, 0.4),)),
    "duffing": lambda: preset("duffing"),
    "spur1dof": lambda: preset("spur1dof"),
    "mathieu": lambda: preset("mathieu", delta=0.3, eps=0.2, zeta=0.02),
}


def _point(name, problem, kind, seed=0):
    fo = problem.fourier
    if name.startswith("cpnf"):
        X = _gear_point(kind, fo.size, seed=seed)
        condensed = getattr(problem, "options", None) is not None and problem.options.condense
        return problem.restrict(X) if condensed else X
    rng = np.random.default_rng(seed)
    Q = 0.1 * rng.normal(size=fo.size) / np.arange(1, fo.size + 1)
    mean, c1, s1 = {"contact": (1.6, 0.2, 0.1), "separating": (0.9, 0.5, 0.4),
                    "double": (0.2, 1.5, 1.2)}[kind]
    Q[0], Q[1], Q[2] = mean, c1, s1
    return Q


CASES = [(m, k) for m in ("cpnf", "cpnf2", "spur1dof") for k in ("contact", "separating", "double")]
CASES += [("duffing", "separating"), ("mathieu", "separating")]


@pytest.mark.parametrize("H,nu", [(1, 1), (3, 1), (7, 1), (3, 2), (7, 2)])
@pytest.mark.parametrize("name,kind", CASES)
def test_aft_jacobians_match_finite_differences(name, kind, H, nu):
    system = MODELS[name]()
    if system.harmonics and H < nu:
        with pytest.raises(ValueError, match=r"H \(number of harmonics\) must be >= 2"):
            HBProblem(system, H, nu=nu)
        return
    for condense in ((False, True) if name.startswith("cpnf") else (False,)):
        p = HBProblem(system, H, nu=nu, N=4 * H + 3, condense=condense)
        X = _point(name, p, kind, seed=H + nu)
        err_x, err_w = fd_errors(p, X, 1.37)
        assert err_x < FD_RTOL and err_w < FD_RTOL, (condense, err_x, err_w)


@pytest.mark.parametrize("name,kind", CASES + [("cpnf", "grazing")])
def test_df_jacobians_match_finite_differences(name, kind):
    p = DFProblem(MODELS[name]())
    if kind == "grazing":        # lam = b with zero amplitude: the guarded a -> 0 limit
        X = _gear_point("contact", 3)
        X[LAM], X[7 + LAM], X[14 + LAM] = 1.0, 0.0, 0.0
    else:
        X = _point(name, p, kind)
    err_x, err_w = fd_errors(p, X, 1.37)
    assert err_x < FD_RTOL and err_w < FD_RTOL, (err_x, err_w)
    R, J, dR = p.residual(X, 1.37)
    assert np.all(np.isfinite(J))


# ------------------------------------------------------------------------------ DF vs quadrature
B = 1.0
M_GRID = [0.0, 0.3, -0.7, 1.0, -1.0, 1.5, -2.5, 4.0]
A_GRID = [0.0, 1e-8, 1e-3, 0.4, 1.0, 2.0, 3.5, 8.0]


def _deadzone(u):
    return np.where(u > B, u - B, np.where(u < -B, u + B, 0.0))


def _quad_harmonic(m, a, k):
    """(c_k / pi) int_0^pi f(m + a cos phi) cos(k phi), split at the kinks acos(mu+-)."""
    kinks = [np.arccos(x) for x in ((B - m) / a, (-B - m) / a) if abs(x) < 1] if a > 0 else []
    edges = sorted({0.0, np.pi, *kinks})
    f = lambda p: float(_deadzone(m + a * np.cos(p))) * np.cos(k * p)
    total = sum(quad(f, lo, hi, epsabs=1e-13, epsrel=1e-12, limit=200)[0]
                for lo, hi in zip(edges[:-1], edges[1:]))
    return (1 if k == 0 else 2) * total / np.pi


def test_deadzone_df_equals_quadrature():
    worst = 0.0
    for m in M_GRID:
        for a in A_GRID:
            ours = np.array(deadzone_df(m, a, B))
            ref = np.array([_quad_harmonic(m, a, k) for k in range(3)])
            worst = max(worst, np.abs(ours - ref).max())
    assert worst < 1e-10
    # the grid does reach |mu| > 1 on both sides, m = 0 and a -> 0
    assert deadzone_df(0.0, 1e-8, B) == (0.0, 0.0, 0.0)
    np.testing.assert_allclose(deadzone_df(2.5, 1e-8, B)[:2], (1.5, 1e-8), rtol=1e-12)


def test_deadzone_df_derivatives():
    m, a = np.meshgrid([0.0, 0.4, -1.25, 2.2], [0.3, 1.1, 2.7])   # no |mu| = 1 exactly
    _, _, _, dF = deadzone_df(m, a, B, derivatives=True)
    h = 1e-6
    for var, (dm, da) in enumerate(((h, 0), (0, h))):
        plus = np.array(deadzone_df(m + dm, a + da, B))
        minus = np.array(deadzone_df(m - dm, a - da, B))
        np.testing.assert_allclose(dF[:, var], (plus - minus) / (2 * h), atol=1e-8)
    # the DF's derivatives: G' = (2/pi) asin mu, H' = (4/pi) sqrt(1 - mu^2), clipped outside
    mu = np.array([-2.0, -0.6, 0.0, 0.3, 0.99, 3.0])
    fd = lambda f: (f(mu + h) - f(mu - h)) / (2 * h)
    np.testing.assert_allclose(fd(dfm.G), 2 / np.pi * np.arcsin(np.clip(mu, -1, 1)), atol=1e-7)
    np.testing.assert_allclose(fd(dfm.H), 4 / np.pi * np.sqrt(np.clip(1 - mu**2, 0, None)), atol=1e-7)


def _projected_quadrature(kind, mod, m, c, s, b=B):
    element = Element(kind, [1.0], [1.0], gap=b if kind == "deadzone" else 0.0)

    def g(t, w):
        return float(mod(t, 1.0) * element.g(m + c * np.cos(t) + s * np.sin(t))) * w(t)

    weights = (lambda t: 1.0, np.cos, np.sin)
    vals = [quad(g, 0, 2 * np.pi, args=(w,), epsabs=1e-13, epsrel=1e-12, limit=400)[0]
            for w in weights]
    return np.array(vals) / np.pi * np.array([0.5, 1.0, 1.0])


@pytest.mark.parametrize("kind", ["deadzone", "cubic", "linear"])
def test_df_element_projection_with_modulation_is_exact(kind):
    """With first-order modulation the mean and first harmonic of m(theta) g(u) need g's
    harmonics 0..2 only: the DF keeps them all (alpha F_c / 2 in the mean, the feed-through
    of the second harmonic into the first), so it equals quadrature."""
    cases = [(Modulation(1.0, ((1, 0.3, 0.4),)), 0.5, 0.9, -0.6),
             (Modulation(0.0, ((1, 0.2, 0.0),)), 1.2, 0.5, 0.7),
             (Modulation(1.0, ((1, 0.25, -1.0),)), 0.0, 1.8, 1.1),
             (Modulation(0.7, ((1, 0.1, 2.0),)), 2.0, 1e-8, 0.0)]
    for mod, m, c, s in cases:
        f, df = dfm.element_harmonics(kind, m, c, s, B)
        P, _ = dfm.project_product(dfm.modulation_coefficients(mod), f, df)
        np.testing.assert_allclose(P, _projected_quadrature(kind, mod, m, c, s), atol=1e-10)


def test_df_second_harmonic_feeds_the_first():
    """Dropping the second harmonic would change the first by alpha F2 / 2 (not small)."""
    mod = dfm.modulation_coefficients(Modulation(0.0, ((1, 0.4, 0.0),)))
    f, df = dfm.element_harmonics("deadzone", 0.2, 1.5, 0.0, B)
    P, _ = dfm.project_product(mod, f, df)
    F0, F1, F2 = deadzone_df(0.2, 1.5, B)
    np.testing.assert_allclose(P, [0.4 * F1 / 2, 0.4 * (F0 + F2 / 2), 0.0], atol=1e-14)
    assert abs(F2) > 0.05


# ------------------------------------------------------------------------------ linear FRF
def _linear_two_dof():
    M = np.array([[1.0, 0.0], [0.4, 1.2]])            # not symmetric
    C = np.array([[0.05, -0.01], [0.02, 0.08]])
    K = np.array([[2.0, -0.5], [-0.3, 1.0]])
    el = Element("linear", [0.3, -1.0], [1.0, 0.5], modulation=Modulation(0.6, ()))
    harmonics = (Harmonic(1, [0.3, -0.1], [0.05, 0.2]),
                 Harmonic(2, [0.0, 0.1], [0.07, 0.0], omega_power=1))
    return System(M, C, K, (el,), [0.2, -0.4], harmonics, name="linear2")


def _exact_frf(system, omega, fourier):
    n = system.ndof
    K = system.K + sum(e.modulation.mean * np.outer(e.vector, e.direction) for e in system.elements)
    Q = np.zeros((fourier.size, n))
    Q[0] = np.linalg.solve(K, system.mean_force)
    for h in system.harmonics:
        w = h.order * omega
        Z = np.linalg.solve(K - w * w * system.M + 1j * w * system.C,
                            omega ** h.omega_power * (h.cos - 1j * h.sin))
        k = h.order * fourier.nu
        Q[fourier.index(k, "cos")] += Z.real
        Q[fourier.index(k, "sin")] += -Z.imag
    return Q.ravel()


@pytest.mark.parametrize("nu", [1, 2])
@pytest.mark.parametrize("system", [preset("duffing", gamma=0.0), _linear_two_dof()],
                         ids=["duffing0", "linear2"])
def test_hb_of_linear_system_equals_frf(system, nu):
    for omega in (0.6, 1.0, 1.7):
        p = HBProblem(system, 2 * nu + 1, nu=nu)
        R, J, _ = p.residual(np.zeros(p.size), omega)
        X = np.linalg.solve(J, -R)
        np.testing.assert_allclose(X, _exact_frf(system, omega, p.fourier), atol=1e-10)
        np.testing.assert_allclose(p.linear_solution(omega), X, atol=1e-12)


def test_df_of_linear_system_equals_frf():
    system = preset("duffing", gamma=0.0, zeta=0.03)
    p = DFProblem(system)
    for omega in (0.5, 1.0, 1.4):
        R, J, _ = p.residual(np.zeros(3), omega)
        np.testing.assert_allclose(np.linalg.solve(J, -R), _exact_frf(system, omega, p.fourier),
                                   atol=1e-10)
    with pytest.raises(ValueError, match="H .* must be >= 2"):
        DFProblem(_linear_two_dof())


# ------------------------------------------------------------------------------ Duffing vs time
@pytest.mark.parametrize("omega", [0.8, 1.5])
def test_duffing_hb_equals_time_integration(omega):
    """NLvib example 01: q'' + 0.05 q' + q + 0.1 q^3 = 0.18 cos(Omega t), H = 7, N = 29."""
    p = HBProblem(preset("duffing"), 7, N=29)
    X, ok = newton(p, p.linear_solution(omega), omega)
    assert ok
    T = 2 * np.pi / omega
    rhs = lambda t, y: [y[1], -0.05 * y[1] - y[0] - 0.1 * y[0] ** 3 + 0.18 * np.cos(omega * t)]
    sol = solve_ivp(rhs, (0, 200 * T), [0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-12,
                    dense_output=True)
    t = 199 * T + np.linspace(0, T, 2001)
    q_time = sol.sol(t)[0]
    q_hb = p.reconstruct(X, t, omega)[0][:, 0]
    assert np.abs(q_time - q_hb).max() < 1e-5
    lo, hi = p.extrema(X)
    assert abs(hi - np.abs(q_time).max()) < 1e-5 and abs(lo + hi) < 1e-12  # odd symmetry


def test_duffing_df_is_first_harmonic_balance():
    """DF of the Duffing: [(1 - W^2 + 3/4 gamma A^2)^2 + (2 zeta W)^2] A^2 = F^2."""
    p = DFProblem(preset("duffing"))
    for omega in (0.8, 1.5):
        X, ok = newton(p, p.linear_solution(omega), omega)
        A = np.hypot(X[1], X[2])
        assert ok and abs(X[0]) < 1e-14
        assert abs(((1 - omega**2 + 0.075 * A * A) ** 2 + (0.05 * omega) ** 2) * A * A - 0.18**2) < 1e-12


# ------------------------------------------------------------------------------ condensation
@pytest.mark.parametrize("f_e,omega_end,kind", [(0.2, 1.5, "separating"), (0.7, 1.35, "double")])
def test_condensation_equals_full_system(f_e, omega_end, kind):
    system = preset("cpnf", f_e=f_e)
    omegas = np.arange(1.9, omega_end - 1e-9, -0.01)
    cond = HBProblem(system, 7, N=64, condense=True)
    full = HBProblem(system, 7, N=64)
    assert cond.size == 15 and full.size == 105 and list(cond.dofs) == [LAM]
    Xc = sweep(cond, omegas)
    Xf = sweep(full, omegas)
    omega = omegas[-1]
    X_expanded = cond.expand(Xc, omega)
    np.testing.assert_allclose(X_expanded, Xf, atol=1e-10)
    assert np.abs(full.residual(X_expanded, omega)[0]).max() < 1e-12
    lo = cond.lam_min(Xc)
    assert (lo < -1.0) if kind == "double" else (-1.0 < lo < 1.0)
    assert abs(lo - full.lam_min(Xf)) < 1e-10
    assert np.abs(X_expanded.reshape(15, 7)[:, :LAM]).max() > 1e-2   # bearings do move


# ------------------------------------------------------------------------------ errors
def test_bad_input_raises():
    with pytest.raises(ValueError, match=r"N \(time samples\) must be >= 4H\+1 = 13"):
        HBProblem(preset("duffing"), 3, N=12)
    with pytest.raises(ValueError, match="condense=True needs at least one nonlinear element"):
        HBProblem(preset("duffing", gamma=0.0), 3, condense=True)
    p = HBProblem(preset("duffing"), 3)
    with pytest.raises(ValueError, match=r"X must have shape \(7,\), got \(6,\)"):
        p.residual(np.zeros(6), 1.0)
    with pytest.raises(ValueError, match="dof must be one of"):
        p.extrema(np.zeros(7), dof=3)
    with pytest.raises(ValueError, match=r"b \(half-gap\) must be > 0, got -0.2"):
        deadzone_df(0.0, 1.0, -0.2)
    with pytest.raises(ValueError, match=r"a \(amplitude\) must be >= 0"):
        deadzone_df(0.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="kind must be"):
        dfm.element_harmonics("quadratic", 0.0, 1.0, 0.0)


# ------------------------------------------------------------------------------ fast paths
@pytest.mark.parametrize("H,N,nu", [(1, 16, 1), (7, 29, 1), (15, 128, 2), (5, 21, 3)])
def test_galerkin_from_dft_sums_equals_aft_product(H, N, nu):
    fo = Fourier(H, N, nu)
    s = np.random.default_rng(H).normal(size=(N, 3))
    direct = np.array([fo.E_inv @ (s[:, i, None] * fo.E) for i in range(3)])
    np.testing.assert_allclose(fo.galerkin(s), direct, atol=1e-13)


def test_batched_extrema_equal_one_by_one():
    fo = Fourier(9)
    rng = np.random.default_rng(4)
    U = rng.normal(size=(40, fo.size)) / np.maximum(fo.orders, 1)
    lo, hi = fo.extrema(U)
    one = np.array([fo.extrema(u) for u in U])
    np.testing.assert_allclose(lo, one[:, 0], atol=1e-14)
    np.testing.assert_allclose(hi, one[:, 1], atol=1e-14)
    coarse = np.array([fo.extrema(u, refine=False) for u in U])
    # the unrefined samples lie inside, within |u''| (pi / 1024)^2 / 2
    bound = 0.5 * (np.pi / 1024) ** 2 * np.abs(U * fo.orders ** 2).sum(axis=1)
    assert np.all(coarse[:, 0] >= lo - 1e-15) and np.all(coarse[:, 0] - lo <= bound)
    assert np.all(coarse[:, 1] <= hi + 1e-15) and np.all(hi - coarse[:, 1] <= bound)


def test_scalar_deadzone_harmonics_equal_the_vectorised_formulas():
    """The DF residual's scalar dead zone against the numpy one (itself checked against
    quadrature above), over contact, separation, both flanks, m = 0 and a -> 0."""
    rng = np.random.default_rng(7)
    pts = [(0.0, 0.0, 0.0), (0.0, 1e-9, 0.0), (2.5, 1e-9, 0.0), (0.0, 2.0, 0.0), (1.0, 0.0, 3.0)]
    pts += [tuple(rng.normal(size=3) * rng.choice([0.05, 1.0, 4.0])) for _ in range(300)]
    for m, c, s in pts:
        f, df = dfm.element_harmonics("deadzone", m, c, s, B)
        f_ref, df_ref = dfm.element_harmonics("deadzone", m, c, s, B, fast=False)
        np.testing.assert_allclose(f, f_ref, atol=1e-13)
        np.testing.assert_allclose(df, df_ref, atol=1e-12)


def test_condensed_residual_modal_and_direct_inverse_agree():
    """The linear DOFs' dynamic stiffness is inverted in modal form when its eigenvectors
    are well conditioned (the gear's bearings), directly per harmonic otherwise."""
    p = HBProblem(preset("cpnf", alpha=0.2), 6, nu=2, condense=True)
    assert p._modal is not None
    rng = np.random.default_rng(2)
    X = p.linear_solution(1.3) * (1 + 0.3 * rng.normal(size=p.size))
    modal = p.residual(X, 1.3)
    p._modal, p._kernel = None, None         # the numpy form with the direct inverse
    direct = p.residual(X, 1.3)
    for a, b in zip(modal, direct):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * max(1.0, np.abs(b).max()))
