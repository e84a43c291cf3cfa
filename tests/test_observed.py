"""The observed system (hbgear.hb.observed): the closed dynamics of the observed
coordinates, against the full model's flow, scipy's solve_ivp, the full monodromy and the
full system's Lyapunov exponent."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hbgear.hb.reduction import observable_split
from hbgear.model import preset
from hbgear.shooting import periodic_orbit
from hbgear.shooting.lyapunov import classify, estimate_exponent
from hbgear.hb.observed import observed_system
from hbgear.timedomain import Flow, IntegratorOptions, static_state

TIGHT = IntegratorOptions(rtol=1e-12, atol=1e-14, propagator=False)


OMEGA = 1.6


def _contact_losing():
    """A state near the gear's period-1 orbit at alpha = 0.3, Omega = 1.6, where the teeth
    separate once a period (lam from 0.88 to 2.3, the half-backlash 1)."""
    system = preset("cpnf", alpha=0.3)
    x = periodic_orbit(system, OMEGA).x0
    return system, x + 0.05 * np.sin(np.arange(x.size))


def test_the_gear_observes_four_states_and_keeps_the_mesh_coordinate():
    system = preset("cpnf", alpha=0.3)
    red = observed_system(system)
    assert red.system.ndof == 2 and red.project.shape == (4, 14)
    np.testing.assert_allclose(red.project @ red.project.T, np.eye(4), atol=1e-12)
    # the mesh's lam is the observed system's first DOF
    x = np.arange(14.0)
    a = red.reduce(x)
    assert a[0] == pytest.approx(x[system.mesh.dof]) and a[2] == pytest.approx(x[7 + system.mesh.dof])
    assert red.system.mesh.dof == 0 and red.system.mesh.b == system.mesh.b
    # the unobservable subspace is the kernel of project, and lift keeps it
    Qn = observable_split(system).null_basis
    assert np.abs(red.project @ Qn).max() < 1e-12
    np.testing.assert_allclose(red.reduce(red.lift(a + 1.0, x)), a + 1.0, atol=1e-12)
    np.testing.assert_allclose(Qn.T @ red.lift(a + 1.0, x), Qn.T @ x, atol=1e-12)
    # the floor: the unobservable modes' real parts (the bearings' damping ratio here)
    assert red.floor == pytest.approx(-system.params.xi_x1, rel=1e-9)
    assert observed_system(system) is red                                  # kept on the system


def test_observed_system_is_none_where_nothing_is_dropped():
    assert observed_system(preset("duffing")) is None               # every state observed
    assert observed_system(preset("bevel_dimensional")) is None     # tooth friction


def test_observed_flow_is_the_full_flows_observed_coordinates_on_a_contact_losing_orbit():
    system, x0 = _contact_losing()
    red = observed_system(system)
    omega = OMEGA
    full, obs = Flow(system, omega, TIGHT), Flow(red.system, omega, TIGHT)
    T = full.period
    t = T * np.arange(0, 161) / 32.0
    xs = full.advance(x0, 0.0, t[-1], t)[1]
    lam = xs[:, system.mesh.dof]
    assert lam.min() < system.mesh.b < lam.max()                      # contact lost and found
    a_s = obs.advance(red.reduce(x0), 0.0, t[-1], t)[1]
    assert np.abs(xs @ red.project.T - a_s).max() < 1e-10
    # on the grid propagators too (the map's path), to their accuracy
    full_g, obs_g = Flow(system, omega), Flow(red.system, omega)
    t = T * np.arange(0, 11)
    xs = full_g.advance(x0, 0.0, t[-1], t)[1]
    a_s = obs_g.advance(red.reduce(x0), 0.0, t[-1], t)[1]
    assert np.abs(xs @ red.project.T - a_s).max() < 1e-8


def test_observed_flow_against_solve_ivp_on_the_full_model():
    """Independent: scipy's DOP853 on the full second-order model (its field from the model's
    matrices, forces and elements, no kernel), projected, against the observed system's
    kernel."""
    system, x0 = _contact_losing()
    red = observed_system(system)
    omega, n = OMEGA, system.ndof
    Minv = np.linalg.inv(system.M)

    def field(t, x):
        q, v = x[:n], x[n:]
        f = system.force(t, omega) - system.C @ v - system.K @ q - system.nonlinear_force(q, t, omega)
        return np.concatenate([v, Minv @ f])

    T = 2 * np.pi / omega
    t = T * np.linspace(0.0, 3.0, 13)
    ref = solve_ivp(field, (0.0, t[-1]), x0, method="DOP853", t_eval=t, rtol=1e-12, atol=1e-13,
                    max_step=T / 200).y.T
    a_s = Flow(red.system, omega, TIGHT).advance(red.reduce(x0), 0.0, t[-1], t)[1]
    assert np.abs(ref @ red.project.T - a_s).max() < 1e-7


def test_full_multipliers_are_the_observed_ones_and_the_unobservable_exponentials():
    system = preset("cpnf", alpha=0.3)
    red = observed_system(system)
    omega = 1.6
    orbit = periodic_orbit(system, omega)
    assert orbit.success and orbit.period == 1
    flow = Flow(red.system, omega, IntegratorOptions(rtol=1e-12, atol=1e-14), ncol=4)
    y = np.concatenate([red.reduce(orbit.x0), np.eye(4).ravel()])
    y1 = flow.advance(y, 0.0, flow.period)[0]
    np.testing.assert_allclose(y1[:4], red.reduce(orbit.x0), atol=1e-8)    # periodic there too
    mu_obs = np.linalg.eigvals(y1[4:].reshape(4, 4).T)
    split = observable_split(system)
    A0 = np.block([[np.zeros((7, 7)), np.eye(7)],
                   [-np.linalg.solve(system.M, system.K), -np.linalg.solve(system.M, system.C)]])
    mu_null = np.exp(np.linalg.eigvals(split.null_basis.T @ A0 @ split.null_basis) * flow.period)
    expected = np.concatenate([mu_obs, mu_null])
    rest = list(orbit.multipliers)
    for z in expected:
        j = int(np.argmin(np.abs(np.array(rest) - z)))
        assert abs(rest[j] - z) < 1e-6, (z, rest[j])
        rest.pop(j)


@pytest.mark.parametrize("alpha,omega", [(0.2, 1.26), (0.1, 1.6), (0.3, 1.6)])
def test_exponent_of_the_observed_system_with_its_floor_is_the_full_systems(alpha, omega):
    """On a torus (the exponent 0), on a stable orbit whose observed multipliers lie inside
    the unobservable modes' circle (the full exponent is the floor, -0.01) and on one whose
    leading multiplier lies outside it: the full system's and the observed system's runs from
    the same state agree."""
    system = preset("cpnf", alpha=alpha)
    red = observed_system(system)
    opts = IntegratorOptions()
    full = Flow(system, omega, opts, ncol=1, grid_tangents=True).use_split(observable_split(system))
    obs = Flow(red.system, omega, opts, ncol=1, grid_tangents=True)
    x, _ = full.with_columns(0).advance(static_state(system), 0.0, 300 * full.period)
    a = estimate_exponent(full, x, periods=1600, blocks=20)
    b = estimate_exponent(obs, red.reduce(x), periods=1600, blocks=20, floor=red.floor)
    assert a.label == b.label
    assert b.exponent == pytest.approx(a.exponent, abs=4e-4)
    raw = estimate_exponent(obs, red.reduce(x), periods=1600, blocks=20)
    if alpha == 0.1:        # a period-1 orbit: its own exponent is below the floor
        assert raw.exponent < red.floor and b.exponent == red.floor
        assert a.exponent == pytest.approx(red.floor, abs=5e-4) and a.label == "P"
    elif alpha == 0.3:      # its leading multiplier: exp(-0.00846 T)
        assert b.exponent == pytest.approx(raw.exponent, abs=1e-12)
        assert b.exponent == pytest.approx(-0.00846, abs=3e-4)
        assert a.label == "P"
    else:
        assert a.label == "QP" and b.exponent == pytest.approx(raw.exponent, abs=1e-12)


def test_a_floor_above_the_exponent_sets_it_and_the_label():
    system = preset("cpnf", alpha=0.3)
    red = observed_system(system)
    obs = Flow(red.system, 1.6, IntegratorOptions(), ncol=1, grid_tangents=True)
    x = red.reduce(periodic_orbit(system, 1.6).x0)
    raw = estimate_exponent(obs, x, periods=200, blocks=20)
    high = estimate_exponent(obs, x, periods=200, blocks=20, floor=raw.exponent / 10)
    assert high.exponent == raw.exponent / 10 and np.all(high.blocks_exponent >= raw.exponent / 10)
    assert high.label == classify(high.exponent, high.stderr)
    zero = estimate_exponent(obs, x, periods=200, blocks=20, floor=0.0)
    assert zero.exponent == 0.0 and zero.label == "QP"
