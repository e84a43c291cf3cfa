"""Tests of hbgear.solve: known roots, Broyden economy, failure paths, bad input."""
import numpy as np
import pytest
from scipy.optimize import root

from hbgear.solve import (CONVERGED, LINE_SEARCH_FAILED, MAX_ITER_REACHED, NON_FINITE,
                          SINGULAR_JACOBIAN, SolverOptions, solve)


def rosenbrock(x):
    """Powell's form of the Rosenbrock system, single root (1, 1)."""
    return np.array([10.0 * (x[1] - x[0] ** 2), 1.0 - x[0]])


def rosenbrock_jac(x):
    return np.array([[-20.0 * x[0], 10.0], [-1.0, 0.0]])


def symmetric3(x):
    """x0 + x1 + x2 = 6, x0 x1 x2 = 6, |x|^2 = 14: roots are permutations of (1, 2, 3)."""
    return np.array([x.sum() - 6.0, x.prod() - 6.0, x @ x - 14.0])


def symmetric3_jac(x):
    return np.array([np.ones(3), [x[1] * x[2], x[0] * x[2], x[0] * x[1]], 2.0 * x])


def broyden_tridiagonal(x):
    """Broyden's tridiagonal function (More, Garbow & Hillstrom 1981, problem 30)."""
    xm, xp = np.r_[0.0, x[:-1]], np.r_[x[1:], 0.0]
    return (3.0 - 2.0 * x) * x - xm - 2.0 * xp + 1.0


def broyden_tridiagonal_jac(x):
    n = x.size
    return np.diag(3.0 - 4.0 * x) - np.eye(n, k=-1) - 2.0 * np.eye(n, k=1)


@pytest.mark.parametrize("method", ["broyden", "newton"])
@pytest.mark.parametrize("jac", ["callable", "fd", "true"])
def test_rosenbrock_root(method, jac):
    if jac == "callable":
        args = (rosenbrock, rosenbrock_jac)
    elif jac == "fd":
        args = (rosenbrock, None)
    else:
        args = (lambda x: (rosenbrock(x), rosenbrock_jac(x)), True)
    res = solve(args[0], [-1.2, 1.0], args[1], options=SolverOptions(method=method))
    assert res.success and res.status == CONVERGED, res.message
    np.testing.assert_allclose(res.x, [1.0, 1.0], atol=1e-10)
    assert res.residual_norm <= 1e-10
    assert res.nit <= 20
    if jac == "fd":  # n = 2 extra residual calls per Jacobian
        assert res.nfev >= 1 + res.nit + 2 * res.njev
    if jac == "true":  # the Jacobian handed back is the one at the root
        np.testing.assert_allclose(res.jacobian, rosenbrock_jac(res.x), rtol=1e-12)


@pytest.mark.parametrize("method", ["broyden", "newton"])
def test_symmetric_system_known_root(method):
    res = solve(symmetric3, [0.8, 2.3, 3.2], symmetric3_jac, options=SolverOptions(method=method))
    assert res.success, res.message
    np.testing.assert_allclose(res.x, [1.0, 2.0, 3.0], atol=1e-10)


def test_broyden_uses_fewer_jacobians_than_newton():
    x0 = -np.ones(20)
    ref = root(broyden_tridiagonal, x0, jac=broyden_tridiagonal_jac, tol=1e-14).x
    br = solve(broyden_tridiagonal, x0, broyden_tridiagonal_jac)
    nw = solve(broyden_tridiagonal, x0, broyden_tridiagonal_jac, options=SolverOptions(method="newton"))
    assert br.success and nw.success
    np.testing.assert_allclose(br.x, ref, atol=1e-9)
    np.testing.assert_allclose(nw.x, ref, atol=1e-12)
    assert br.nit <= 25  # superlinear: 15 iterations measured
    assert br.njev < nw.njev  # 1 Jacobian against 5
    assert br.njev <= 2 and nw.njev == nw.nit


def test_refresh_every_one_is_newton():
    x0 = -np.ones(20)
    nw = solve(broyden_tridiagonal, x0, broyden_tridiagonal_jac, options=SolverOptions(method="newton"))
    r1 = solve(broyden_tridiagonal, x0, broyden_tridiagonal_jac, options=SolverOptions(refresh_every=1))
    assert r1.success and (r1.nit, r1.njev) == (nw.nit, nw.njev)
    np.testing.assert_allclose(r1.x, nw.x, atol=1e-14)


def test_stall_triggers_newton_fallback():
    # A stall ratio of 1e-3 declares almost every step stalled: after one
    # refresh the solver must fall back to Newton and still converge.
    res = solve(broyden_tridiagonal, -np.ones(20), broyden_tridiagonal_jac,
                options=SolverOptions(stall_ratio=1e-3, max_refresh=1))
    assert res.success and res.newton_fallback
    assert "Newton fallback" in res.message
    assert res.njev >= 3
    np.testing.assert_allclose(broyden_tridiagonal(res.x), 0.0, atol=1e-9)


def test_max_iter_reached():
    res = solve(broyden_tridiagonal, -np.ones(20), broyden_tridiagonal_jac,
                options=SolverOptions(max_iter=2))
    assert not res.success and res.status == MAX_ITER_REACHED and res.nit == 2
    assert "max_iter=2" in res.message


def test_singular_jacobian():
    res = solve(lambda x: x ** 2 + 1.0, [0.0], lambda x: np.diag(2.0 * x))
    assert not res.success and res.status == SINGULAR_JACOBIAN
    assert "singular" in res.message


@pytest.mark.parametrize("x0", [2.0, 0.3, -5.0])
@pytest.mark.parametrize("method", ["broyden", "newton"])
def test_no_root_fails(x0, method):
    # x^2 + 1 has no real root: whatever the path, the solver must give up.
    res = solve(lambda x: x ** 2 + 1.0, [x0], lambda x: np.diag(2.0 * x),
                options=SolverOptions(method=method))
    assert not res.success
    assert res.status in (MAX_ITER_REACHED, SINGULAR_JACOBIAN, LINE_SEARCH_FAILED)
    assert res.message and res.nit <= 50
    assert res.residual_norm >= 1.0  # min of x^2 + 1


def test_nan_at_start():
    res = solve(lambda x: np.full(2, np.nan), [1.0, 2.0], lambda x: np.eye(2))
    assert not res.success and res.status == NON_FINITE
    assert "non-finite" in res.message


def test_nan_jacobian():
    res = solve(lambda x: x - 1.0, [3.0], lambda x: np.full((1, 1), np.inf))
    assert not res.success and res.status == NON_FINITE and "Jacobian" in res.message


def test_nan_trial_point_is_backtracked():
    # From x = 9 the full Newton step of sqrt(x) - 1 lands at x = -3 (NaN):
    # the line search must back off and still find x = 1.
    with np.errstate(invalid="ignore"):
        res = solve(lambda x: np.sqrt(x) - 1.0, [9.0], lambda x: np.diag(0.5 / np.sqrt(x)),
                    options=SolverOptions(method="newton"))
    assert res.success, res.message
    np.testing.assert_allclose(res.x, [1.0], atol=1e-9)


def test_nan_everywhere_after_start():
    def fun(x):
        return np.array([1.0]) if x[0] == 0.5 else np.array([np.nan])
    res = solve(fun, [0.5], lambda x: np.eye(1))
    assert not res.success and res.status == NON_FINITE and "non-finite" in res.message


@pytest.mark.parametrize("x0, msg", [([np.nan, 1.0], "x0 must be finite"),
                                     (np.ones((2, 2)), "1-D"), ([], "1-D")])
def test_bad_x0(x0, msg):
    with pytest.raises(ValueError, match=msg):
        solve(rosenbrock, x0, rosenbrock_jac)


def test_bad_shapes_from_fun_and_jac():
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        solve(lambda x: np.ones(3), [1.0, 2.0], lambda x: np.eye(2))
    with pytest.raises(ValueError, match=r"jac\(x\) must be of shape \(2, 2\)"):
        solve(rosenbrock, [1.0, 2.0], lambda x: np.eye(3))
    with pytest.raises(ValueError, match="must return \\(r, J\\)"):
        solve(rosenbrock, [1.0, 2.0], True)
    with pytest.raises(ValueError, match="jac must be"):
        solve(rosenbrock, [1.0, 2.0], "2-point")


@pytest.mark.parametrize("kwargs, name", [
    (dict(tol=0.0), "tol"), (dict(tol=float("nan")), "tol"), (dict(xtol=-1.0), "xtol"),
    (dict(max_iter=0), "max_iter"), (dict(max_iter=2.5), "max_iter"),
    (dict(method="bfgs"), "method"), (dict(refresh_every=0), "refresh_every"),
    (dict(stall_ratio=1.5), "stall_ratio"), (dict(stall_ratio=0.0), "stall_ratio"),
    (dict(max_refresh=-1), "max_refresh")])
def test_bad_options(kwargs, name):
    value = next(iter(kwargs.values()))
    with pytest.raises(ValueError, match=name) as info:
        SolverOptions(**kwargs)
    assert repr(value) in str(info.value)


# ------------------------------------------------- singular to working precision
def test_newton_direction_solves_and_refuses_singular_systems():
    from hbgear.solve import SINGULAR_RCOND, newton_direction

    J = np.array([[4.0, 1.0], [2.0, 3.0]])
    r = np.array([1.0, -2.0])
    np.testing.assert_allclose(newton_direction(J, r), np.linalg.solve(J, r), rtol=0, atol=0)
    assert newton_direction(np.array([[1.0, 1.0], [1.0, 1.0]]), r) is None      # zero pivot
    ill = np.diag([1.0, 1e-17])                      # 1/cond = 1e-17 < SINGULAR_RCOND
    assert SINGULAR_RCOND > 1e-17
    assert newton_direction(ill, np.array([1.0, 1.0])) is None                 # d proves it
    # a right-hand side the small pivot never sees gives a trustworthy step
    np.testing.assert_array_equal(newton_direction(ill, np.array([1.0, 0.0])), [1.0, 0.0])
    assert newton_direction(np.array([[np.inf, 0.0], [0.0, 1.0]]), r) is None
    np.testing.assert_array_equal(newton_direction(J, np.zeros(2)), [0.0, 0.0])


def test_broyden_refuses_an_ill_conditioned_first_jacobian():
    # the Jacobian's condition number is 1e17: singular to working precision
    res = solve(lambda x: np.array([x[0] - 1.0, 1e-17 * x[1] + 1.0]), [0.0, 0.0],
                lambda x: np.diag([1.0, 1e-17]))
    assert not res.success and res.status == SINGULAR_JACOBIAN
    res = solve(lambda x: np.array([x[0] - 1.0, 1e-17 * x[1] + 1.0]), [0.0, 0.0],
                lambda x: np.diag([1.0, 1e-17]), options=SolverOptions(method="newton"))
    assert not res.success and res.status == SINGULAR_JACOBIAN
