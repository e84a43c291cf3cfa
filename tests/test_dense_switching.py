"""The grid's switching steps by the interpolated flows
(:func:`hbgear.timedomain._propagator.dense_step`)."""
import math

import numpy as np
import pytest

from hbgear.model import preset
from hbgear.timedomain import Flow, IntegratorOptions, get_backend, static_state
from hbgear.timedomain import _propagator as prop
from hbgear.timedomain import integrate

compiled = pytest.mark.skipif(get_backend() != "numba",
                              reason="the grid propagators are on the compiled path")


def test_the_interpolant_reproduces_polynomials_of_its_degree():
    # nodes, barycentric weights and the Chebyshev transform against a polynomial of degree
    # DENSE_DEGREE, evaluated away from the nodes (the module's plain Python functions)
    rng = np.random.default_rng(3)
    coef = rng.standard_normal(prop.DENSE_DEGREE + 1)
    p = np.polynomial.Polynomial(coef)
    values = p(prop.DENSE_NODES)
    cheb = prop.CHEB @ values
    lag = np.empty(prop.DENSE_NODES.size)
    for theta in np.linspace(0.013, 0.987, 23):
        prop.lagrange(float(theta), lag)
        assert abs(lag.sum() - 1.0) < 1e-13
        assert abs(lag @ values - p(theta)) < 1e-11 * (1 + abs(p(theta)))
        assert abs(prop._interpolate(float(theta), cheb) - p(theta)) < 1e-11 * (1 + abs(p(theta)))
    prop.lagrange(float(prop.DENSE_NODES[3]), lag)          # on a node: that node's value
    assert lag.tolist() == [1.0 if q == 3 else 0.0 for q in range(lag.size)]


def _cheb(f):
    return prop.CHEB @ f(prop.DENSE_NODES)


def _first_root(cheb, level, after=0.0):
    """The first theta in (after, 1] where the Chebyshev series (in x = 2 theta - 1) equals
    ``level``: numpy's companion-matrix roots, an independent computation."""
    c = cheb.copy()
    c[0] -= level
    roots = np.polynomial.Chebyshev(c).roots()
    theta = [(r.real + 1) / 2 for r in roots
             if abs(r.imag) < 1e-9 and 2 * after - 1 < r.real <= 1]
    return min(theta)


def test_dense_exit_finds_the_first_crossing_and_its_side():
    sign = np.zeros(1)
    u = _cheb(lambda t: 0.3 + 0.5 * np.sin(4 * t))          # inside [-0.5, 0.5] at 0
    theta = prop.dense_exit(u, 0.0, -0.5, 0.5, 1e-12, sign)
    assert abs(theta - _first_root(u, 0.5)) < 1e-12 and sign[0] == -1.0   # through the top
    assert abs(theta - math.asin(0.4) / 4) < 1e-7                         # (the interpolant's error)
    u = _cheb(lambda t: 0.2 - 2.0 * t ** 2)
    theta = prop.dense_exit(u, 0.0, -0.5, 0.5, 1e-12, sign)
    assert abs(theta - math.sqrt(0.35)) < 1e-12 and sign[0] == 1.0        # through the bottom
    u = _cheb(lambda t: 0.45 * np.cos(9 * t))
    assert prop.dense_exit(u, 0.0, -0.5, 0.5, 1e-12, sign) == -1.0        # stays inside
    # a search from theta0 sees only what follows it: the second excursion above 0.5
    u = _cheb(lambda t: 0.4 * np.sin(12 * t) + 0.2)
    first = prop.dense_exit(u, 0.0, -0.5, 0.5, 1e-12, sign)
    assert abs(first - _first_root(u, 0.5)) < 1e-12
    later = prop.dense_exit(u, 0.3, -0.5, 0.5, 1e-12, sign)
    assert abs(later - _first_root(u, 0.5, 0.3)) < 1e-12 and later > 0.5
    # leaving its region at once from the boundary: left to the kernel
    u = _cheb(lambda t: 0.5 + 0.2 * t)
    assert prop.dense_exit(u, 0.0, -0.5, 0.5, 1e-12, sign) == -2.0


def test_solve_in_place_against_numpy():
    rng = np.random.default_rng(5)
    A = rng.standard_normal((14, 14))
    B = rng.standard_normal((14, 3))
    X = B.copy()
    assert prop.solve_in_place(A.copy(), X)
    assert np.allclose(X, np.linalg.solve(A, B), rtol=1e-12, atol=1e-12)
    S = A.copy()
    S[:, 4] = 0.0
    assert not prop.solve_in_place(S, B.copy())


@compiled
@pytest.mark.parametrize("omega,alpha,split", [(1.5, 0.2, False), (1.62, 0.4, False),
                                                (1.525, 0.39, True)])
def test_dense_switching_equals_the_switching_kernel(omega, alpha, split, monkeypatch):
    # single-sided impacts, double-sided impacts (region -1 too) and a torus on the observable
    # split: the state and 14 tangent columns over 30 periods with the switching steps by the
    # interpolated flows, by the kernel on the same propagators, and by the kernel alone at a
    # tight tolerance
    from hbgear.hb.reduction import observable_split
    system = preset("cpnf", alpha=alpha)
    n2 = 2 * system.ndof
    T = 2 * np.pi / omega
    x, _ = Flow(system, omega).advance(static_state(system), 0.0, 100 * T)
    y0 = np.concatenate([x, np.eye(n2).ravel()])
    times = T * np.arange(31)

    def run(dense, **kw):
        # (a model of its own for each run: a System shares its propagators among its flows)
        monkeypatch.setattr(integrate, "DENSE_SWITCHING", dense)
        model = preset("cpnf", alpha=alpha)
        flow = Flow(model, omega, ncol=n2, grid_tangents=True, **kw)
        if split:
            flow.use_split(observable_split(model))
        return flow, flow.advance(y0, 0.0, 30 * T, times)

    fd, (yd, sd) = run(True)
    fk, (yk, sk) = run(False)
    ft, (yt, st) = run(True, options=IntegratorOptions(propagator=False, rtol=1e-13,
                                                        atol=1e-15))
    ok = fd._gridbox[0][3][4]
    assert ok[1] == ok[2] == 1                                # the regions that switch
    assert fd.counters[2] > 30                                # the run does switch ...
    # ... and the kernel does not: both runs build the same propagators (kernel steps), the
    # kernel's switching steps (at least one per switch) come on top
    assert fk.counters[0] - fd.counters[0] >= fd.counters[2]
    state = slice(0, n2)
    assert np.max(np.abs(sd[:, state] - st[:, state])) < 1e-10
    assert np.max(np.abs(sk[:, state] - st[:, state])) < 1e-7
    Md, Mt = yd[n2:].reshape(n2, n2), yt[n2:].reshape(n2, n2)
    assert np.max(np.abs(Md - Mt)) < 1e-8 * max(1.0, np.max(np.abs(Mt)))
    # the region times (NMDC, BMDC) of the run agree with the kernel's located switches
    assert np.allclose(fd.region_times(), ft.region_times(), rtol=0, atol=1e-9)


@compiled
def test_a_region_whose_flow_the_interpolant_misses_keeps_the_kernel():
    # at Omega = 0.15 a grid step spans |lambda| dt ~ 4: the degree-10 interpolant is not
    # accurate to DENSE_FIT_TOL, the region keeps the switching kernel
    system = preset("cpnf", alpha=0.3)
    flow = Flow(system, 0.15)
    flow.advance(static_state(system), 0.0, 5 * flow.period)
    fit, ok = flow._gridbox[0][3][5], flow._gridbox[0][3][4]
    assert fit[2] > prop.DENSE_FIT_TOL and ok[2] == 0
    flow = Flow(system, 1.5)
    flow.advance(static_state(system), 0.0, 5 * flow.period)
    fit, ok = flow._gridbox[0][3][5], flow._gridbox[0][3][4]
    assert fit[2] < 1e-12 and ok[2] == 1


@compiled
def test_a_region_switched_into_often_is_built():
    # the 1-DOF spur pair at F_a = 1, Omega = 0.9 leaves contact briefly in many steps that
    # start in contact: after BUILD_AFTER_MISSES such switches (the kernel's) the region
    # of free flight is built, and the run goes on on the propagators
    system = preset("spur1dof", F_a=1.0)
    omega = 0.9
    T = 2 * np.pi / omega
    # (the transient on a model of its own: a System shares its propagators among its flows)
    start = preset("spur1dof", F_a=1.0)
    x, _ = Flow(start, omega).advance(static_state(start), 0.0, 300 * T)
    flow = Flow(system, omega)
    times = T * np.arange(0, 40.5, 0.5)
    _, a = flow.advance(x, 0.0, 40 * T, times)
    progress = flow._gridbox[0][3][10]
    assert progress[2] >= prop.BUILD_AFTER_MISSES
    assert flow._gridbox[0][2].tolist() == [1, 1, 1]
    slow = Flow(system, omega, IntegratorOptions(propagator=False, rtol=1e-13, atol=1e-15))
    _, b = slow.advance(x, 0.0, 40 * T, times)
    # (the kernel took the first switches, at its default rtol 1e-10)
    assert np.max(np.abs(a - b)) < 1e-8


@compiled
def test_the_flows_of_one_model_share_their_propagators():
    # a second flow of the same System at the same frequency and split builds nothing; at
    # another frequency, or on another System, it builds its own
    from hbgear.hb.reduction import observable_split
    system = preset("cpnf", alpha=0.3)
    split = observable_split(system)
    x0 = static_state(system)
    first = Flow(system, 1.5, ncol=1, grid_tangents=True).use_split(split)
    first.with_columns(0).advance(x0, 0.0, 5 * first.period)
    second = Flow(system, 1.5, IntegratorOptions(rtol=1e-9)).use_split(split)
    ya, _ = second.advance(x0, 0.0, 5 * second.period)
    assert second._gridbox[0] is first._gridbox[0] and second.counters[0] == 0
    model = preset("cpnf", alpha=0.3)
    other = Flow(model, 1.5, IntegratorOptions(rtol=1e-9)).use_split(observable_split(model))
    yb, _ = other.advance(x0, 0.0, 5 * other.period)
    assert other._gridbox[0] is not first._gridbox[0] and other.counters[0] > 0
    # (the same trajectory; the first switches may take the kernel, at rtol 1e-9, before the
    # regions they enter are built)
    assert np.max(np.abs(ya - yb)) < 1e-8
    assert Flow(system, 1.51).use_split(split)._shared_grid(prop) is not first._gridbox[0]


@compiled
def test_an_unbounded_motion_on_the_grid_is_reported():
    # alpha = 0.55, Omega = 1.2 lies in a parametric-instability tongue: the motion grows
    # without bound (1e300 after about 4 000 periods). The grid's switching steps must not
    # hand on a non-finite state: the run raises IntegrationError instead
    from hbgear.timedomain import IntegrationError
    system = preset("cpnf", alpha=0.55)
    flow = Flow(system, 1.2)
    with pytest.raises(IntegrationError, match="non-finite"):
        x = static_state(system)
        for _ in range(100):
            x, _ = flow.advance(x, 0.0, 100 * flow.period)
            assert np.all(np.isfinite(x))
