"""The exact AFT of piecewise-linear elements (hbgear.hb.exact): its harmonics against the
sampled AFT in the limit of many samples, its Jacobian against finite differences, the
compiled kernel against the numpy form, grazing, and the 1-DOF gear's FRC against the
time domain."""
import numpy as np
import pytest

import hbgear
from hbgear.continuation import ContinuationOptions
from hbgear.frc import FRCOptions, make_problem
from hbgear.frc.verify import verify_by_shooting
from hbgear.hb import HBProblem
from hbgear.hb import exact
from hbgear.hb.condensation import condensed_residual
from hbgear.model import preset
from hbgear.model.system import Element, Harmonic, Modulation, System

GAP = 0.8
MODULATED = Modulation(1.0, ((1, 0.3, 0.4), (2, 0.1, -1.0)))
MANY = 2 ** 14        # samples of the reference sampled AFT
FD_STEP = 1e-7        # central differences: truncation ~1e-14, round-off ~1e-9


def two_dof(kind, modulation=Modulation()):
    """Two DOFs, the element reading ``q0 - 0.5 q1``: kinds, modulation and gap as given."""
    w = np.array([1.0, -0.5])
    e = Element(kind, w, np.array([1.0, 0.3]), gap=GAP if kind != "linear" else 0.0,
                modulation=modulation)
    return System(np.eye(2), np.diag([0.1, 0.05]), np.array([[1.0, -0.2], [-0.2, 1.5]]), (e,),
                  [0.3, 0.0], (Harmonic(1, [0.2, 0.1], [0.0, 0.05]),))


def state(problem, seed, scale=1.5):
    """A state whose input crosses both contact levels several times per period."""
    rng = np.random.default_rng(seed)
    H, n = problem.fourier.H, problem.dofs.size
    Q = rng.standard_normal((2 * H + 1, n)) / (1.0 + problem.fourier.orders[:, None]) ** 1.5
    Q[0] = 0.2
    Q[1:3] *= scale / max(np.abs(Q[1:3]).max(), 1e-12)
    return Q.ravel()


KINDS = ["deadzone", "unilateral", "linear"]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("modulated", [False, True], ids=["constant", "modulated"])
def test_exact_harmonics_are_the_limit_of_the_sampled(kind, modulated):
    system = two_dof(kind, MODULATED if modulated else Modulation())
    H = 7
    pe = HBProblem(system, H, aft="exact")
    for seed in range(3):
        X = state(pe, seed)
        Re, Je = pe.nonlinear(X)
        Rm, Jm = HBProblem(system, H, N=MANY).nonlinear(X)
        Rc, _ = HBProblem(system, H, N=128).nonlinear(X)
        err_many, err_128 = np.abs(Re - Rm).max(), np.abs(Re - Rc).max()
        assert err_many < 1e-6
        if kind != "linear":            # the linear kind is exact at any N >= 4H + 1
            assert err_many < err_128
        # the sampled Jacobian converges at O(1/N) (the samples of a step)
        assert np.abs(Je - Jm).max() < 2e-3


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("modulated", [False, True], ids=["constant", "modulated"])
@pytest.mark.parametrize("H", [2, 5, 9])
def test_exact_jacobian_is_the_derivative(kind, modulated, H):
    system = two_dof(kind, MODULATED if modulated else Modulation())
    p = HBProblem(system, H, aft="exact")
    X = state(p, H)
    omega = 0.9
    R, J, dR = p.residual(X, omega)
    I = np.eye(X.size)
    J_fd = np.array([(p.residual(X + FD_STEP * d, omega)[0] - p.residual(X - FD_STEP * d, omega)[0])
                     / (2 * FD_STEP) for d in I]).T
    np.testing.assert_allclose(J, J_fd, rtol=0, atol=2e-7 * (1 + np.abs(J).max()))
    dR_fd = (p.residual(X, omega + FD_STEP)[0] - p.residual(X, omega - FD_STEP)[0]) / (2 * FD_STEP)
    np.testing.assert_allclose(dR, dR_fd, rtol=0, atol=2e-7 * (1 + np.abs(dR).max()))


def test_no_crossing_terms_because_the_force_is_continuous():
    # the residual along a line through X is C1: its second differences stay bounded as the
    # step shrinks (a jump of the slope would make them grow like 1/h), where the sampled
    # AFT's residual has steps wherever a sample crosses the gap
    system = two_dof("deadzone", MODULATED)
    p = HBProblem(system, 7, aft="exact")
    X = state(p, 0)
    d = np.random.default_rng(1).standard_normal(X.size)
    for h in (1e-2, 1e-3, 1e-4):
        r = [p.nonlinear(X + t * h * d)[0] for t in (-1, 0, 1)]
        second = np.abs(r[0] - 2 * r[1] + r[2]).max() / h ** 2
        assert second < 50.0


@pytest.mark.parametrize("name,kw,H", [("miter7", dict(alpha=0.2), 9), ("miter7", dict(alpha=0.4), 15)])
def test_condensed_exact(name, kw, H):
    system = preset(name, **kw)
    pc = HBProblem(system, H, condense=True, aft="exact")
    pf = HBProblem(system, H, aft="exact")
    Xs = pc.linear_solution(1.5)
    Xs = Xs + 0.4 * np.random.default_rng(H).standard_normal(Xs.size) / (1.0 + pc.fourier.orders) ** 2
    R, J, dR = pc.residual(Xs, 1.5)
    R2, J2, dR2 = condensed_residual(pc, Xs, 1.5)[1:]        # the numpy form
    np.testing.assert_allclose(R, R2, atol=1e-12)
    np.testing.assert_allclose(J, J2, atol=1e-11)
    np.testing.assert_allclose(dR, dR2, atol=1e-11)
    # the condensed residual vanishes where the full one does: the recovered X_L solves R_L = 0
    Xf = pc.expand(Xs, 1.5)
    Rf = pf.residual(Xf, 1.5)[0].reshape(pf.fourier.size, -1)
    np.testing.assert_allclose(Rf[:, pc.dofs].ravel(), R, atol=1e-11)
    I = np.eye(Xs.size)
    cols = range(0, Xs.size, 3)
    J_fd = np.array([(pc.residual(Xs + FD_STEP * I[j], 1.5)[0] - pc.residual(Xs - FD_STEP * I[j], 1.5)[0])
                     / (2 * FD_STEP) for j in cols]).T
    np.testing.assert_allclose(J[:, list(cols)], J_fd, atol=1e-6 * (1 + np.abs(J).max()))


@pytest.mark.parametrize("kind", KINDS)
def test_compiled_kernel_matches_numpy(kind):
    if exact._kernel() is None:
        pytest.skip("needs numba")
    system = two_dof(kind, MODULATED)
    for H in (3, 8):
        p = HBProblem(system, H, aft="exact")
        for seed in range(3):
            U = state(p, seed).reshape(2 * H + 1, -1) @ p._W.T
            a, b = p._exact.harmonics(U), p._exact.harmonics_numpy(U)
            np.testing.assert_allclose(a[0], b[0], atol=1e-13)
            np.testing.assert_allclose(a[1], b[1], atol=1e-10)


def _one_dof_deadzone(H=5):
    e = Element("deadzone", np.ones(1), np.ones(1), gap=1.0)
    system = System(np.eye(1), [[0.1]], [[0.0]], (e,), [0.1], (Harmonic(1, [0.05], [0.0]),))
    return HBProblem(system, H, aft="exact"), HBProblem(system, H, N=MANY)


@pytest.mark.parametrize("depth", [0.0, 1e-12, 1e-6, 1e-3, -1e-9])
def test_grazing(depth):
    # u = 1 - A + A cos(theta) + depth: tangent to b = 1 at theta = 0 (a contact of width
    # ~ sqrt(depth), far narrower than the bracketing cells), and a constant u at the gap
    pe, ps = _one_dof_deadzone()
    A = 0.7
    for Xb in ([1.0 - A + depth, A], [1.0 + depth, 0.0], [-1.0 + A - depth, -A]):
        X = np.zeros(pe.size)
        X[:2] = Xb
        Re, Je = pe.nonlinear(X)
        Rs, _ = ps.nonlinear(X)
        assert np.all(np.isfinite(Re)) and np.all(np.isfinite(Je))
        np.testing.assert_allclose(Re, Rs, atol=1e-9)
        if depth > 0 and Xb[1]:     # the contact is seen: its mean force is (2/3)-power small
            assert abs(Re[0]) > 0


def test_subcell_excursion_is_found():
    # an excursion past b far shorter than a bracketing cell, between two grid points
    pe, ps = _one_dof_deadzone(H=5)
    grid = exact._grid(pe.fourier)
    A, depth = 0.7, 1e-6
    shift = 0.5 * grid.h                  # the tangency between two grid points
    X = np.zeros(pe.size)
    X[0] = 1.0 - A + depth
    X[1], X[2] = A * np.cos(shift), A * np.sin(shift)
    roots = exact.crossings(X, 1.0, pe.fourier)
    assert roots.size == 2 and np.all(np.abs(roots - shift) < grid.h)
    np.testing.assert_allclose(pe.nonlinear(X)[0], ps.nonlinear(X)[0], atol=1e-11)


def test_newton_stops_each_root_on_its_own(monkeypatch):
    """A root whose iterate lands exactly on ``u = level`` stops at once, and does not hold
    the others to the iteration cap (``u = sin theta`` is exactly 0 at 0)."""
    calls = []
    series = exact._series
    monkeypatch.setattr(exact, "_series", lambda *a: calls.append(1) or series(*a))
    U, k = np.array([0.0, 0.0, 1.0]), np.array([1.0])
    th = exact._newton(exact._coefficients(U, exact._powers(k)), 0.0, np.array([0.0, 3.1]),
                       np.array([-0.1, 3.0]), np.array([0.1, 3.3]), k)
    assert th[0] == 0.0 and abs(th[1] - np.pi) < 1e-15
    assert len(calls) <= 8 < exact.NEWTON_MAX_ITER


def test_aft_option_is_validated():
    with pytest.raises(ValueError, match="piecewise-linear"):
        HBProblem(preset("duffing"), 3, aft="exact")
    with pytest.raises(ValueError, match="aft must be one of"):
        HBProblem(preset("spur1dof"), 3, aft="closed")
    assert HBProblem(preset("duffing"), 3, aft="auto").options.aft == "sampled"
    assert HBProblem(preset("spur1dof"), 3, aft="auto").options.aft == "exact"
    assert HBProblem(preset("spur1dof"), 3).options.aft == "sampled"
    assert make_problem(preset("spur1dof"), harmonics=3).options.aft == "exact"


# ---------------------------------------------------------------- the 1-DOF gear's FRC
GEAR_OPTIONS = FRCOptions(continuation=ContinuationOptions(ds=0.02, ds_min=1e-7, ds_max=0.02,
                                                           max_steps=4000, tol=1e-9),
                          stability=False)
PHYSICAL_FOLDS = (0.4504, 0.7481)       # the two folds of the contact-loss jump (shooting)


@pytest.fixture(scope="module")
def gear_frcs():
    model = preset("spur1dof", F_a=0.05)
    return {aft: hbgear.frequency_response(model, (0.3, 1.5), method="aft", harmonics=7,
                                           samples=128, aft=aft, options=GEAR_OPTIONS)
            for aft in ("exact", "sampled")}


def test_gear_frc_has_the_two_physical_folds(gear_frcs):
    exact_frc, sampled = gear_frcs["exact"], gear_frcs["sampled"]
    folds = sorted(float(s.p) for s in exact_frc.folds)
    assert len(folds) == 2
    np.testing.assert_allclose(folds, PHYSICAL_FOLDS, atol=2e-3)
    assert len(sampled.folds) > 2         # the sampling wiggles the exact form removes


def test_gear_frc_agrees_with_the_time_domain(gear_frcs):
    checked = {}
    for aft, frc in gear_frcs.items():
        v = verify_by_shooting(preset("spur1dof", F_a=0.05), frc, every=12)
        assert v["not_converged"] <= 1      # the point on the fold at 0.4505 (singular Newton)
        checked[aft] = v["max_d_lam"]
    # measured: exact 7.4e-4, sampled 4.3e-3 (the truncation to H = 7 remains)
    assert checked["exact"] <= checked["sampled"]
    assert checked["exact"] < 2e-3
