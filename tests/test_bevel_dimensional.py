"""The dimensional bevel pair (preset ``bevel_dimensional``, alias ``seed003``): the front end
``GearPairDesign``, tooth friction and bearing clearance."""
import dataclasses
import json
import math

import numpy as np
import pytest

from hbgear.cli import main
from hbgear.model import (BEVEL_DIMENSIONAL, SEED003, Element, Friction, GearPairDesign, System,
                          bevel_system, gear_system, preset, seed003_system)
from hbgear.model.friction import contact_positions, pitch_point_phases, schedule
from hbgear.shooting import periodic_orbit
from hbgear.timedomain import backend
from hbgear.timedomain.integrate import Flow, IntegratorOptions

TIGHT = IntegratorOptions(rtol=1e-12, atol=1e-14)
OTHER = GearPairDesign(module=3e-3, z1=14, z2=21, face_width=8e-3, shaft_angle=80.0,
                       pressure_angle=22.5, density=7800.0, k_m=8e8, k_a=1e8, E=15e-6,
                       backlash=50e-6, bearing_clearance=5e-5, k_b=6e8, zeta_b=0.03, T1=120.0,
                       mu=0.07, zeta_m=0.06, b_c=1e-4)


# ---- the dimensional front end ----------------------------------------------------------

def test_default_design_is_the_paper_table():
    d = BEVEL_DIMENSIONAL
    assert (d.module, d.z1, d.z2, d.shaft_angle, d.pressure_angle) == (4e-3, 12, 12, 90.0, 20.0)
    assert (d.k_m, d.E, d.backlash, d.T1, d.b_c, d.zeta_m) == (1e9, 20e-6, 40e-6, 200.0, 1e-4, 0.07)
    assert d.pitch_angles == pytest.approx((45.0, 45.0), abs=1e-12)
    assert d.bearing_gap == pytest.approx(1.0, abs=1e-15)
    assert d.gear_params().b == pytest.approx(0.2, abs=1e-15)   # 2b / (2 b_c)


def test_geometry_by_hand():
    """Radii, Tredgold gears, frusta and omega_n, recomputed here from the formulas."""
    d = BEVEL_DIMENSIONAL
    g = d.geometry
    ra = 0.024 / math.sin(math.pi / 4)
    rm = 0.024 * (1 - 0.005 / ra)
    assert g.cone_distance == pytest.approx(ra, rel=1e-14)
    assert g.mean_radius1 == pytest.approx(rm, rel=1e-14)
    rv = rm / math.cos(math.pi / 4)
    mm = 4e-3 * rm / 0.024
    an = math.radians(20)
    path = math.sqrt((rv + mm) ** 2 - (rv * math.cos(an)) ** 2) - rv * math.sin(an)
    assert g.approach == pytest.approx(path, rel=1e-14) and g.recess == pytest.approx(path, rel=1e-14)
    assert g.contact_ratio == pytest.approx(2 * path / (math.pi * mm * math.cos(an)), rel=1e-14)
    # solid frustum: by numerical quadrature of the disc slices
    h = 0.01 * math.cos(math.pi / 4)
    z = np.linspace(0, h, 20001)
    r = 0.024 + (0.024 * (1 - 0.01 / ra) - 0.024) * z / h
    mass = np.trapezoid(7850 * math.pi * r ** 2, z)
    inertia = np.trapezoid(7850 * math.pi * r ** 4 / 2, z)
    assert g.mass1 == pytest.approx(mass, rel=1e-7)
    assert g.inertia1 == pytest.approx(inertia, rel=1e-7)
    me = 0.5 * inertia / rm ** 2
    assert g.omega_n == pytest.approx(math.sqrt(1e9 / me), rel=1e-7)


def test_pitch_angles_general():
    g = OTHER
    s = math.radians(80)
    d1 = math.degrees(math.atan(math.sin(s) / (21 / 14 + math.cos(s))))
    assert g.pitch_angles == pytest.approx((d1, 80 - d1), rel=1e-13)
    # the pitch cones touch: R_e = cone distance * sin(delta) for both gears
    ra = g.cone_distance
    assert 3e-3 * 21 / 2 == pytest.approx(ra * math.sin(math.radians(80 - d1)), rel=1e-13)


@pytest.mark.parametrize("design", [BEVEL_DIMENSIONAL, OTHER], ids=["bevel_dimensional", "other"])
def test_nondimensionalisation_round_trip(design):
    params = design.gear_params()
    back = GearPairDesign.from_dimensionless(params, mu=design.mu, bearing_gap=design.bearing_gap,
                                             base=design)
    for f in dataclasses.fields(design):
        a, b = getattr(design, f.name), getattr(back, f.name)
        if a is None:
            assert b is None
        else:
            assert b == pytest.approx(a, rel=1e-12, abs=0), f.name
    omega_m = 2.0e5
    assert design.mesh_frequency(design.frequency_ratio(omega_m)) == pytest.approx(omega_m, rel=1e-14)


def test_dimensionless_values_by_hand():
    d = BEVEL_DIMENSIONAL
    g = d.geometry
    p = d.gear_params()
    wn2 = 1e9 / g.equivalent_mass
    assert p.kap_x1 == pytest.approx(1e9 / (g.mass1 * wn2), rel=1e-14)
    assert p.xi_z2 == pytest.approx(0.02 * 2 * math.sqrt(1e9 * g.mass2) / (2 * g.mass2 * math.sqrt(wn2)),
                                    rel=1e-13)
    assert p.kh1 == pytest.approx(g.equivalent_mass / g.mass1, rel=1e-14)
    # static normal load T1 / (R_m1 cos alpha_n) over k_m b_c: f_m / a3^2
    a3 = math.cos(math.radians(20))
    assert p.f_m / a3 ** 2 == pytest.approx(200 / (g.mean_radius1 * a3) / (1e9 * 1e-4), rel=1e-13)
    assert (p.f_e, p.alpha, p.xi_h) == pytest.approx((0.2, 0.2, 0.07), rel=1e-14)


def test_no_friction_no_clearance_is_the_foundation_model():
    system = preset("bevel_dimensional", mu=0.0, bearing_clearance=0.0)
    ref = gear_system(BEVEL_DIMENSIONAL.gear_params())
    assert system.friction is None
    for name in ("M", "C", "K", "mean_force"):
        np.testing.assert_array_equal(getattr(system, name), getattr(ref, name), err_msg=name)
    assert len(system.elements) == len(ref.elements) == 2
    for a, b in zip(system.elements, ref.elements):
        assert a.kind == b.kind and a.gap == b.gap
        np.testing.assert_array_equal(a.direction, b.direction)
        np.testing.assert_array_equal(a.vector, b.vector)
        assert a.modulation == b.modulation
    assert len(system.harmonics) == len(ref.harmonics)
    for a, b in zip(system.harmonics, ref.harmonics):
        assert (a.order, a.omega_power) == (b.order, b.omega_power)
        np.testing.assert_array_equal(a.cos, b.cos)
        np.testing.assert_array_equal(a.sin, b.sin)
    # and the vector fields agree at random states
    rng = np.random.default_rng(3)
    f1, f2 = Flow(system, 0.8), Flow(ref, 0.8)
    for _ in range(5):
        x, t = rng.normal(size=14) * 0.5, rng.uniform(0, 10)
        np.testing.assert_allclose(f1.field(t, x), f2.field(t, x), rtol=0, atol=1e-15)


def test_clearance_turns_the_bearings_into_dead_zones():
    system = preset("bevel_dimensional", mu=0.0)
    ref = gear_system(BEVEL_DIMENSIONAL.gear_params())
    assert len(system.elements) == 8
    assert np.all(system.K[:, :6] == 0)
    for i, e in enumerate(system.elements[2:]):
        assert e.kind == "deadzone" and e.gap == pytest.approx(1.0)
        np.testing.assert_array_equal(e.vector, ref.K[:, i])
        x = np.zeros(7)
        x[i] = 1.3
        np.testing.assert_allclose(system.nonlinear_force(x, 0.0, 1.0) - ref.nonlinear_force(x, 0.0, 1.0),
                                   0.3 * ref.K[:, i], atol=1e-15)


def test_preset_overrides_and_cli_fields():
    s = preset("bevel_dimensional", zeta_m=0.08)
    # consistent formulation: the mesh row carries a3^2 F_n
    assert s.params.zeta_m == 0.08
    assert s.C[6, 6] == pytest.approx(2 * 0.08 * math.cos(math.radians(20)) ** 2, rel=1e-14)
    with pytest.raises(ValueError, match="unknown parameter"):
        preset("bevel_dimensional", zeta=0.08)
    assert preset("bevel_dimensional", module=5e-3).params.module == 5e-3


BAD_VALUES = [
    ("module", 0.0), ("module", -4e-3), ("z1", 12.5), ("z1", True), ("z2", 3), ("z1", "12"),
    ("face_width", 0.0), ("face_width", 0.02), ("shaft_angle", 0.0), ("shaft_angle", 180.0),
    ("pressure_angle", 0.0), ("pressure_angle", 45.0), ("pressure_angle", -20.0),
    ("density", 0.0), ("mass1", -1.0), ("mass2", 0.0), ("inertia1", 0.0), ("inertia2", -1e-5),
    ("k_m", 0.0), ("k_a", -1.0), ("k_a", 1e9), ("E", -1e-6), ("backlash", 0.0),
    ("bearing_clearance", -1e-6), ("k_b", 0.0), ("zeta_b", -0.01), ("T1", 0.0), ("T1", -200.0),
    ("mu", -0.01), ("mu", 1.0), ("zeta_m", -0.07), ("b_c", 0.0), ("b_c", float("nan")),
    ("k_m", float("inf")),
]


def test_the_bad_values_cover_every_field():
    assert {f for f, _ in BAD_VALUES} == {f.name for f in dataclasses.fields(GearPairDesign)}


@pytest.mark.parametrize("field,value", BAD_VALUES)
def test_every_field_is_validated(field, value):
    with pytest.raises(ValueError, match=field):
        BEVEL_DIMENSIONAL.replace(**{field: value})


def test_contact_ratio_outside_one_to_two_is_refused():
    with pytest.raises(ValueError, match="contact ratio"):
        BEVEL_DIMENSIONAL.replace(z1=60, z2=60, pressure_angle=14.5, face_width=5e-3)


# ---- friction ---------------------------------------------------------------------------

def _pitch_phase_by_hand(design):
    """phi_P = phi_in + l_a with phi_in = -(eps - 1)/2, from the Tredgold gears."""
    g = design.geometry
    la, lr = g.approach / g.base_pitch, g.recess / g.base_pitch
    return (-(la + lr - 1) / 2 + la) % 1.0


@pytest.mark.parametrize("design", [BEVEL_DIMENSIONAL, OTHER], ids=["bevel_dimensional", "other"])
def test_friction_reverses_at_the_pitch_point(design):
    fr = preset("bevel_dimensional", **{f.name: getattr(design, f.name)
                              for f in dataclasses.fields(design)}).friction
    g = design.geometry
    la, lr = g.approach / g.base_pitch, g.recess / g.base_pitch
    phi_p = _pitch_phase_by_hand(design)
    assert pitch_point_phases(la, lr)[0] == pytest.approx(phi_p, abs=1e-15)
    if design is BEVEL_DIMENSIONAL:
        assert phi_p == pytest.approx(0.5, abs=1e-14)
    else:
        assert abs(phi_p - 0.5) > 0.01
    # a switching instant sits on the pitch-point phase, with A going from -1 to +1
    assert min(abs(np.array(fr.phases) - phi_p)) < 1e-14
    omega = 0.9
    T = 2 * np.pi / omega
    A, _ = fr.coefficients(np.array([phi_p - 1e-9, phi_p + 1e-9]) * T, omega)
    assert tuple(A) == (-1.0, 1.0)
    # and the instants returned are the pitch-point phases of each mesh cycle (among others)
    t = fr.breakpoints(0.0, 5 * T, omega)
    for c in range(5):
        assert np.min(np.abs(t - (c + phi_p) * T)) < 1e-12
    # A is the mean sliding sign of the pairs in contact, beta their mean arm
    for phase in np.linspace(0.013, 0.987, 36):
        pos = contact_positions(phase, la, lr, la + lr)
        a, b = fr.coefficients(phase * T, omega)
        assert 1 <= pos.size <= 2
        assert a == pytest.approx(np.mean(np.sign(pos)), abs=1e-14)
        assert b == pytest.approx(np.mean(np.sign(pos) * pos), abs=1e-12)


def test_miter_friction_arm_variation_cancels():
    v_b = preset("bevel_dimensional").friction.vector_b
    assert np.all(v_b == 0)
    assert np.abs(preset("bevel_dimensional", **{f.name: getattr(OTHER, f.name)
                                       for f in dataclasses.fields(OTHER)}).friction.vector_b[6]) > 1e-3


def _poly_system(c_b):
    """x'' = -(A(tau) + c_b beta(tau)) (z - 1/2), z'' = 0: piecewise-cubic x(tau)."""
    phases, signs, arms, slopes = schedule(0.757, 0.757)
    fr = Friction(1.0, (0,), np.zeros(2), np.array([1.0, 0.0]), np.array([c_b, 0.0]),
                  phases, signs, arms, slopes)
    el = Element("deadzone", np.array([0.0, 1.0]), np.zeros(2), gap=0.5)
    return System(np.eye(2), np.zeros((2, 2)), np.zeros((2, 2)), (el,), np.zeros(2),
                  friction=fr), fr


def _exact_poly(fr, c_b, x0, v0, fn, t1, omega):
    """Integrate the piecewise-linear acceleration exactly, piece by piece."""
    T = 2 * np.pi / omega
    cuts = np.concatenate([[0.0], fr.breakpoints(0.0, t1, omega), [t1]])
    cuts = np.unique(cuts)
    x, v = x0, v0
    for a, b in zip(cuts[:-1], cuts[1:]):
        A, beta_a = fr.coefficients(0.5 * (a + b), omega)
        k = fr.piece(0.5 * (a + b) / T)
        slope = fr.slopes[k] / T
        beta_a = beta_a - slope * (0.5 * (b - a))
        h = b - a
        acc0, acc1 = -fn * (A + c_b * beta_a), -fn * c_b * slope
        x = x + v * h + acc0 * h ** 2 / 2 + acc1 * h ** 3 / 6
        v = v + acc0 * h + acc1 * h ** 2 / 2
    return x, v


@pytest.mark.parametrize("be", ["numba", "scipy"])
def test_integrator_lands_on_the_switching_instants(be):
    """DOP853 integrates a cubic exactly, so the piecewise-cubic solution is
    reproduced to rounding only if no step straddles a switching instant: at a
    loose rtol = 1e-5 a straddling step would leave an error of that order."""
    c_b = 0.7
    system, fr = _poly_system(c_b)
    omega = 1.3
    t1 = 7.3 * 2 * np.pi / omega
    flow = Flow(system, omega, IntegratorOptions(rtol=1e-5, atol=1e-8, backend=be))
    x0 = np.array([0.1, 1.25, -0.2, 0.0])
    y1, _ = flow.advance(x0, 0.0, t1)
    xe, ve = _exact_poly(fr, c_b, 0.1, -0.2, 0.75, t1, omega)
    assert y1[0] == pytest.approx(xe, abs=1e-12)
    assert y1[2] == pytest.approx(ve, abs=1e-12)
    assert y1[1] == 1.25 and y1[3] == 0.0
    # the friction makes a difference here (the test is not trivially passed)
    assert abs(xe - (0.1 - 0.2 * t1)) > 0.1


def _orbit(system, omega):
    res = periodic_orbit(system, omega, throw=False)
    assert res.success and res.period == 1, res.message
    return res.x0


def _events(system, omega, x0, T):
    flow = Flow(system, omega, TIGHT)
    flow.reset(x0)
    flow.advance(x0, 0.0, T)
    return int(flow.counters[2])


@pytest.mark.parametrize("be", ["numba", "scipy"])
def test_monodromy_equals_finite_differences_across_friction_and_clearance(be):
    system = preset("bevel_dimensional")
    omega = 0.5
    opts = IntegratorOptions(rtol=1e-12, atol=1e-14, backend=be)
    x0 = _orbit(system, omega)
    T = 2 * np.pi / omega
    assert _events(system, omega, x0, T) >= 2          # bearing-clearance crossings
    A = np.array(system.friction.coefficients(np.linspace(0, T, 1001), omega)[0])
    assert np.any(np.diff(A) == 2.0)                     # a friction reversal in the period
    flow = Flow(system, omega, opts, ncol=14)
    flow.reset(x0)
    y1, _ = flow.advance(np.concatenate([x0, np.eye(14).ravel()]), 0.0, T)
    M = y1[14:].reshape(14, 14).T
    h = 1e-6
    fd = np.empty((14, 14))
    base = Flow(system, omega, opts)
    for j in range(14):
        cols = []
        for sgn in (1, -1):
            x = x0.copy()
            x[j] += sgn * h
            f = base.with_columns(0)
            f.reset(x)
            cols.append(f.advance(x, 0.0, T)[0])
        fd[:, j] = (cols[0] - cols[1]) / (2 * h)
    assert np.max(np.abs(M - fd)) < 1e-6 * max(1.0, np.max(np.abs(fd)))


@pytest.mark.parametrize("be", ["numba", "scipy"])
def test_omega_sensitivity_across_friction_switches(be):
    """The sensitivity to Omega carries the jumps of the switching instants t_s ~ 1/Omega."""
    system = preset("bevel_dimensional", mu=0.1)
    omega = 0.5
    opts = IntegratorOptions(rtol=1e-12, atol=1e-14, backend=be)
    x0 = _orbit(system, omega)
    T = 2 * np.pi / omega
    flow = Flow(system, omega, opts, ncol=15, sensitivity="omega")
    flow.reset(x0)
    y1, _ = flow.advance(np.concatenate([x0, np.eye(14).ravel(), np.zeros(14)]), 0.0, T)

    def end(w):
        f = Flow(system, w, opts)
        f.reset(x0)
        return f.advance(x0, 0.0, T)[0]

    h = 1e-6
    fd = (end(omega + h) - end(omega - h)) / (2 * h)
    assert np.max(np.abs(y1[-14:] - fd)) < 1e-6 * np.max(np.abs(fd))


def _sensitivity_end(system, omega, x0, name, opts, dP=None):
    """``dx(T)/dp`` from the sensitivity column (``dP`` overrides the packed derivative)."""
    T = 2 * np.pi / omega
    flow = Flow(system, omega, opts, ncol=15, sensitivity=name)
    if dP is not None:
        P, I, _, _ = backend.pack(system, omega)
        flow.P, flow.I = backend.with_sensitivity(P, I, dP, 14, False)
        flow.regions = backend.regions_view(flow.I)
    flow.reset(x0)
    y1, _ = flow.advance(np.concatenate([x0, np.eye(14).ravel(), np.zeros(14)]), 0.0, T)
    return y1[-14:]


def _fd_end(name, value, omega, x0, opts, rel=1e-4):
    """Central difference of the flow's end state in the design field ``name``."""
    T = 2 * np.pi / omega
    h = rel * abs(value)
    out = []
    for v in (value + h, value - h):
        f = Flow(preset("bevel_dimensional", **{name: v}), omega, opts)
        f.reset(x0)
        out.append(f.advance(x0, 0.0, T)[0])
    return (out[0] - out[1]) / (2 * h)


SENS_FD_RTOL = 1e-7   # measured 8e-10 to 3.3e-8 (both backends; the clearance the largest)
# the reference's relative step: 1e-4 keeps the integration noise (~1e-13 / h) small for the
# parameters the model is linear in (zeta_m, mu, zeta_b); x(T) is curved enough in k_b
# (xi = zeta_b sqrt(kap)) and the clearance (it moves the contact instants) to need 1e-5
# against the O(h^2) error (1e-4 leaves 9e-7 for k_b)
FD_REL = {"k_b": 1e-5, "bearing_clearance": 1e-5}


@pytest.mark.parametrize("be", ["numba", "scipy"])
@pytest.mark.parametrize("name", ["zeta_m", "mu", "zeta_b", "k_b", "bearing_clearance"])
def test_parameter_sensitivity_across_friction_and_clearance(name, be):
    """dx(T)/dp of the sensitivity column equals central differences of the flow over
    a period that crosses friction reversals and bearing-clearance boundaries: the
    friction's data (d for zeta_m, mu v_A for mu) and its normal load through the
    mesh elements, the bearing dead zones' stiffness, damping and gap."""
    system = preset("bevel_dimensional")
    omega = 0.5
    opts = IntegratorOptions(rtol=1e-12, atol=1e-14, backend=be)
    x0 = _orbit(system, omega)
    T = 2 * np.pi / omega
    assert _events(system, omega, x0, T) >= 2
    A = np.array(system.friction.coefficients(np.linspace(0, T, 1001), omega)[0])
    assert np.any(np.diff(A) == 2.0)
    s = _sensitivity_end(system, omega, x0, name, opts)
    fd = _fd_end(name, getattr(system.params, name), omega, x0, opts, FD_REL.get(name, 1e-4))
    assert np.max(np.abs(fd)) > 0
    assert np.max(np.abs(s - fd)) < SENS_FD_RTOL * np.max(np.abs(fd))


def test_parameter_sensitivity_needs_the_friction_terms():
    """Without the derivative of the friction data (here d = 2 zeta_m e_lam) the same
    comparison fails: the friction block of dP is not decorative."""
    system = preset("bevel_dimensional")
    omega = 0.5
    opts = IntegratorOptions(rtol=1e-12, atol=1e-14, backend="numba")
    x0 = _orbit(system, omega)
    P, I, _, _ = backend.pack(system, omega)
    dP = backend.parameter_derivative(system, omega, "zeta_m", P, I)
    o = int(I[backend._dop853.I_FRIC])
    assert dP[o + 2 + 6] == pytest.approx(2.0, rel=1e-10)     # d lam-entry = 2 xi_h
    good = _sensitivity_end(system, omega, x0, "zeta_m", opts)
    np.testing.assert_allclose(good, _sensitivity_end(system, omega, x0, "zeta_m", opts, dP),
                               rtol=0, atol=1e-15)
    dP[o:] = 0.0
    bad = _sensitivity_end(system, omega, x0, "zeta_m", opts, dP)
    fd = _fd_end("zeta_m", system.params.zeta_m, omega, x0, opts)
    assert np.max(np.abs(bad - fd)) > 1e-4 * np.max(np.abs(fd))


@pytest.mark.parametrize("name", ["pressure_angle", "shaft_angle"])
def test_sensitivity_to_a_schedule_parameter_is_refused(name):
    """The pressure and shaft angles set the contact ratio, so the friction's
    switching phases (and instants) move with them: refused, naming the parameter."""
    with pytest.raises(ValueError, match=f"switching phases change with {name}"):
        Flow(preset("bevel_dimensional"), 0.6, ncol=15, sensitivity=name)
    # the module scales the whole gear: the phases stay, the sensitivity is available
    Flow(preset("bevel_dimensional"), 0.6, ncol=15, sensitivity="module")


def test_continuation_along_zeta_m_with_friction():
    from hbgear.shooting import CPNFOptions, continue_orbit
    br = continue_orbit(preset("bevel_dimensional"), 0.07, 0.075, param="zeta_m", omega=0.6, period=1,
                        options=CPNFOptions(ds=1e-3, ds_max=1e-3))
    assert br.success and br.p[-1] == pytest.approx(0.075, abs=1e-12)
    assert len(br) >= 5 and np.all(br.omega == 0.6)
    i = len(br) // 2
    assert 0.07 < br.p[i] < 0.075
    res = periodic_orbit(preset("bevel_dimensional", zeta_m=float(br.p[i])), 0.6, period=1)
    np.testing.assert_allclose(res.x0, br.x[i], atol=1e-7)
    assert np.max(np.abs(br.x[-1] - br.x[0])) > 1e3 * 1e-7     # the orbit does move


@pytest.mark.parametrize("omega", [0.5, 0.7])
def test_backends_agree_with_friction(omega):
    """Two independent steppers and event locators (the kernel, solve_ivp with
    events and stops) on the model with friction, with (0.5) and without (0.7)
    bearing-clearance crossings."""
    system = preset("bevel_dimensional", mu=0.08)
    x0 = _orbit(system, omega)
    T = 2 * np.pi / omega
    assert (_events(system, omega, x0, T) > 0) == (omega == 0.5)
    out = []
    for be in ("numba", "scipy"):
        f = Flow(system, omega, IntegratorOptions(rtol=1e-11, atol=1e-13, backend=be))
        f.reset(x0 + 1e-3)
        out.append(f.advance(x0 + 1e-3, 0.0, 5 * T)[0])
    np.testing.assert_allclose(out[0], out[1], rtol=0, atol=1e-7)


def _energy_terms(system, omega, x0, nodes_per_piece=400):
    """Friction work, viscous dissipation and input over one period (Gauss-Legendre
    between the friction switching instants)."""
    d = system.params
    p = d.gear_params()
    g = d.geometry
    fr = system.friction
    T = 2 * np.pi / omega
    cuts = np.unique(np.concatenate([[0.0], fr.breakpoints(0.0, T, omega), [T]]))
    gx, gw = np.polynomial.legendre.leggauss(8)
    taus, weights = [], []
    for a, b in zip(cuts[:-1], cuts[1:]):
        edges = np.linspace(a, b, nodes_per_piece + 1)
        for lo, hi in zip(edges[:-1], edges[1:]):
            taus.append(0.5 * (hi - lo) * gx + 0.5 * (hi + lo))
            weights.append(0.5 * (hi - lo) * gw)
    tau, w = np.concatenate(taus), np.concatenate(weights)
    flow = Flow(system, omega, TIGHT)
    flow.reset(x0)
    x1, X = flow.advance(x0, 0.0, T, t_out=tau)
    assert np.max(np.abs(x1 - x0)) < 1e-8                # a periodic orbit
    q, qd = X[:, :7], X[:, 7:]
    lam, dlam = q[:, 6], qd[:, 6]
    a1, a2, a3, _, _ = p.geometry
    s = np.array([a1, -a2, -a3, -a1, a2, a3])
    an = math.radians(d.pressure_angle)
    dvec = np.array([math.cos(an) * math.cos(g.delta1), -math.cos(an) * math.sin(g.delta1), math.sin(an)])
    rho = np.concatenate([dvec, -dvec])
    kh = np.array([p.kh1] * 3 + [p.kh2] * 3)
    xi = np.array([getattr(p, "xi_" + n) for n in ("x1", "y1", "z1", "x2", "y2", "z2")])
    de = -p.f_e * omega * np.sin(omega * tau)
    dr = (qd[:, :6] @ s - dlam - de) / a3                # relative torsion u1' - u2'
    b = p.b
    f = np.where(lam > b, lam - b, np.where(lam < -b, lam + b, 0.0))
    phi = 0.5 * f ** 2
    k = 1 + p.alpha * np.cos(omega * tau)
    dk = -p.alpha * omega * np.sin(omega * tau)
    Fn = k * f + 2 * p.xi_h * dlam
    A, beta = fr.coefficients(tau, omega)
    mu1, mu2 = g.torsional_mass1 / g.equivalent_mass, g.torsional_mass2 / g.equivalent_mass
    sig = A * math.sin(an) + beta * g.base_pitch * (1 / (mu1 * g.virtual_radius1)
                                                    - 1 / (mu2 * g.virtual_radius2))
    Ff = d.mu * Fn
    work_f = np.sum(w * Ff * (A * (qd[:, :6] @ rho) + sig * dr))
    dissipation = np.sum(w * (np.sum(2 * xi / kh * qd[:, :6] ** 2, axis=1) + 2 * p.xi_h * dlam ** 2))
    inputs = np.sum(w * (dk * phi - Fn * de))
    return work_f, dissipation, inputs


@pytest.mark.parametrize("design", [BEVEL_DIMENSIONAL, OTHER], ids=["bevel_dimensional", "other"])
def test_energy_balance_with_friction(design):
    """Over one period: friction work = dissipation - input (stiffness modulation
    plus transmission error); the mean torque does no net work on a periodic orbit."""
    fields = {f.name: getattr(design, f.name) for f in dataclasses.fields(design)}
    fields["mu"] = 0.1
    system = preset("bevel_dimensional", **fields)
    omega = 0.7 if design is BEVEL_DIMENSIONAL else 0.4
    x0 = _orbit(system, omega)
    work_f, dissipation, inputs = _energy_terms(system, omega, x0)
    assert abs(work_f) > 1e-3 * dissipation                 # friction matters here
    assert work_f == pytest.approx(dissipation - inputs, abs=1e-7 * max(dissipation, abs(inputs)))


def test_energy_balance_detects_a_wrong_friction_vector():
    """The same balance fails when the friction's mesh-row entry is off by 10 %."""
    system = preset("bevel_dimensional", mu=0.1)
    fr = system.friction
    bad = dataclasses.replace(fr, vector_a=fr.vector_a * np.r_[np.ones(6), 1.1])
    wrong = dataclasses.replace(system, friction=bad)
    x0 = _orbit(wrong, 0.7)
    work_f, dissipation, inputs = _energy_terms(wrong, 0.7, x0)
    assert abs(work_f - (dissipation - inputs)) > 1e-4 * max(dissipation, abs(inputs))


# ---- engines and CLI --------------------------------------------------------------------

def test_describing_function_refuses_friction():
    """The DF has no friction term: it refuses with a message pointing to method='aft'
    (which handles it: tests/test_hb_friction.py)."""
    from hbgear import frequency_response
    from hbgear.hb import DFProblem
    with pytest.raises(ValueError, match=r"friction.*method='aft'"):
        frequency_response(preset("bevel_dimensional"), omega=(0.5, 0.6), method="df")
    with pytest.raises(ValueError, match="friction"):
        DFProblem(preset("bevel_dimensional"))
    DFProblem(preset("bevel_dimensional", mu=0.0))        # without friction it runs


def test_frequency_response_without_friction_runs():
    from hbgear import frequency_response
    res = frequency_response(preset("bevel_dimensional", mu=0.0, bearing_clearance=0.0), omega=(0.3, 0.35),
                             method="aft", harmonics=5)
    assert res.success


def test_continuation_runs_on_bevel_dimensional():
    from hbgear.shooting import continue_orbit
    br = continue_orbit(preset("bevel_dimensional"), 0.6, 0.66, period=1)
    assert br.success and br.omega[-1] == pytest.approx(0.66, abs=1e-9)
    # a point of the branch is the periodic orbit at its frequency
    i = len(br) // 2
    res = periodic_orbit(preset("bevel_dimensional"), float(br.omega[i]), period=1, guess=br.x[i])
    np.testing.assert_allclose(res.x0, br.x[i], atol=1e-7)


def test_cli_sweep_bevel_dimensional(capsys):
    code = main(["sweep", "--preset", "bevel_dimensional", "--set", "zeta_m=0.08", "--set", "module=0.004",
                 "--omega", "0.5:0.6:2", "--transient", "100", "--transient-next", "50",
                 "--pmax", "4", "--json"])
    rows = json.loads(capsys.readouterr().out)
    assert code == 0 and [r["omega"] for r in rows] == pytest.approx([0.5, 0.6])
    with pytest.raises(SystemExit):
        main(["sweep", "--preset", "bevel_dimensional", "--set", "module=-1", "--omega", "0.5:0.6:2"])
    assert "module" in capsys.readouterr().err


def test_packed_friction_block_round_trip():
    system = preset("bevel_dimensional")
    P, I, _, _ = backend.pack(system, 0.9)
    fr = backend.unpack(P, I)["friction"]
    assert fr is not None
    np.testing.assert_allclose(fr["phases"], system.friction.phases)
    Minv = np.linalg.inv(system.M)
    np.testing.assert_allclose(fr["va"], 0.05 * Minv @ system.friction.vector_a, rtol=1e-15)
    assert list(np.flatnonzero(fr["mask"])) == [0, 1]
    P0, I0, _, _ = backend.pack(preset("bevel_dimensional", mu=0.0), 0.9)
    assert backend.unpack(P0, I0)["friction"] is None


def test_given_masses_and_inertias_replace_the_frusta():
    d = BEVEL_DIMENSIONAL.replace(mass1=2.0, mass2=3.0, inertia1=1e-3, inertia2=2e-3)
    g = d.geometry
    assert (g.mass1, g.mass2, g.inertia1, g.inertia2) == (2.0, 3.0, 1e-3, 2e-3)
    mt1, mt2 = 1e-3 / g.mean_radius1 ** 2, 2e-3 / g.mean_radius2 ** 2
    assert g.equivalent_mass == pytest.approx(mt1 * mt2 / (mt1 + mt2), rel=1e-14)
    p = d.gear_params()
    assert p.kh1 == pytest.approx(g.equivalent_mass / 2.0, rel=1e-14)
    assert p.kh2 == pytest.approx(g.equivalent_mass / 3.0, rel=1e-14)


@pytest.mark.parametrize("change,match", [
    (dict(mu=-0.1), "mu"), (dict(phases=(0.1, 0.5)), "phases"), (dict(phases=(0.0, 0.5, 0.4)), "phases"),
    (dict(signs=(1.0,)), "same length"), (dict(vector_a=np.zeros(3)), "vector_a"),
])
def test_friction_term_is_validated(change, match):
    fr = preset("bevel_dimensional").friction
    fields = {f.name: getattr(fr, f.name) for f in dataclasses.fields(fr)}
    if "phases" in change:
        k = len(change["phases"])
        fields.update(signs=(0.0,) * k, arms=(0.0,) * k, slopes=(0.0,) * k)
    fields.update(change)
    with pytest.raises(ValueError, match=match):
        Friction(**fields)


def test_system_refuses_friction_on_missing_elements():
    s = preset("bevel_dimensional")
    bad = dataclasses.replace(s.friction, elements=(0, 9))
    with pytest.raises(ValueError, match="friction elements"):
        dataclasses.replace(s, friction=bad)


@pytest.mark.slow
@pytest.mark.parametrize("script", ["fig_seed003_bifurcation.py", "fig_seed003_damping.py"])
def test_example_scripts_run(script, tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    env = dict(__import__("os").environ, PYTHONPATH=str(root), MPLBACKEND="Agg")
    out = subprocess.run([sys.executable, str(root / "examples" / script), "--points", "4",
                          "--out", str(tmp_path)], capture_output=True, text=True, env=env,
                         timeout=900)
    assert out.returncode == 0, out.stderr
    assert list(tmp_path.glob("*.png"))


def test_old_names_are_aliases_of_the_same_system():
    """``seed003``, ``SEED003`` and ``seed003_system`` are the new names under the old ones."""
    assert SEED003 is BEVEL_DIMENSIONAL and seed003_system is bevel_system
    new, old = preset("bevel_dimensional", zeta_m=0.08), preset("seed003", zeta_m=0.08)
    assert new.params == old.params and old.builder is bevel_system
    for name in ("M", "C", "K", "mean_force"):
        assert np.array_equal(getattr(new, name), getattr(old, name))
    assert np.array_equal(new.friction.vector_b, old.friction.vector_b)
    assert new.name == old.name
