"""Tests of hbgear.model: the 7-DOF miter gear model and the test beds.

The reference systems below are written by hand from the model as the theory
pages of the documentation state it (the seven equations printed in the miter
gear papers, the formulas for a1..a5 and the consistent formulation); they do
not use hbgear.model.derivation.
"""
import math

import numpy as np
import pytest

import hbgear.model as hm
from hbgear.model import (CPNF, HB, DuffingParams, Element, GearParams, MathieuParams, Modulation,
                          Spur1DofParams, System, check_omega, gear_system, preset, preset_params,
                          static_transmission_error)

NAN = float("nan")
LAM = 6
E7 = np.eye(7)[LAM]
BEARINGS = ("x1", "y1", "z1", "x2", "y2", "z2")

# A non-symmetric parameter set: every bearing, both mesh ratios and both angles differ
# from the preset; alpha != 0, a load variation and a second stiffness harmonic.
PERTURBED = dict(
    xi_x1=0.011, xi_y1=0.017, xi_z1=0.013, xi_x2=0.019, xi_y2=0.007, xi_z2=0.023,
    kap_x1=0.8, kap_y1=1.3, kap_z1=1.1, kap_x2=0.9, kap_y2=1.7, kap_z2=0.6,
    xi_h1=0.011, xi_h2=0.014, xi_h=0.043, kh1=0.35, kh2=0.65,
    f_m=0.37, f_v=0.05, f_e=0.13, b=0.8, alpha=0.3, stiffness_harmonics=((2, 0.07, 0.4),),
    pitch_angle=40.0, pressure_angle=22.5,
)
PARAM_SETS = {"cpnf": CPNF, "perturbed": CPNF.replace(**PERTURBED)}


# --------------------------------------------------------------------------- references
def printed_geometry(pitch_deg, pressure_deg, formulation="seed"):
    """a1..a5 from the printed formulas (consistent: a2 = sin an sin d1)."""
    d1, an = math.radians(pitch_deg), math.radians(pressure_deg)
    a1 = math.cos(d1) * math.sin(an)
    a2 = math.cos(d1) * math.cos(an) if formulation == "seed" else math.sin(an) * math.sin(d1)
    a3 = math.cos(an)
    a4 = math.sin(an) * math.cos(d1) + math.cos(an) * math.sin(d1)
    a5 = math.sin(an) * math.sin(d1) - math.cos(an) * math.cos(d1)
    return a1, a2, a3, a4, a5


def printed_seed_matrices(p):
    """M, C, K, n0, n1, F_mean and the cos(Omega tau) amplitude as functions of Omega,
    copied term by term from the seven equations printed in the miter gear papers."""
    a1, a2, a3, a4, a5 = printed_geometry(p.pitch_angle, p.pressure_angle, "seed")
    M = np.eye(7)
    M[6, :6] = [-a1, a2, a3, a1, -a2, -a3]
    C = np.diag([2 * getattr(p, "xi_" + b) for b in BEARINGS] + [0.0])
    # x1'' + 2 xi_x1 x1' + 2 a4 xi_h1 lam' ... ; y1: - 2 a5 xi_h1 lam'; z1: - 2 a3 xi_h1 lam'
    # x2: - 2 a4 xi_h2 lam'; y2: + 2 a5 xi_h2 lam'; z2: + 2 a3 xi_h2 lam'; mesh: 2 a3 xi_h lam'
    C[:, 6] = [2 * a4 * p.xi_h1, -2 * a5 * p.xi_h1, -2 * a3 * p.xi_h1,
               -2 * a4 * p.xi_h2, 2 * a5 * p.xi_h2, 2 * a3 * p.xi_h2, 2 * a3 * p.xi_h]
    K = np.diag([getattr(p, "kap_" + b) for b in BEARINGS] + [0.0])
    n0 = np.array([a4 * p.kh1, -a5 * p.kh1, -a3 * p.kh1, -a4 * p.kh2, a5 * p.kh2, a3 * p.kh2, a3])
    n1 = a3 * E7                                  # a3 (k(tau) - 1) f(lam) e7
    F_mean = p.f_m * E7
    return M, C, K, n0, n1, F_mean, lambda omega: (p.f_v + p.f_e * omega ** 2) * E7


def reference_consistent_matrices(p):
    """The consistent formulation as the theory pages describe it: bearing rows carry
    s_i kh_j (k f + 2 xi_h lam'), the mesh row a3^2 (k f + 2 xi_h lam')."""
    a1, a2, a3, _, _ = printed_geometry(p.pitch_angle, p.pressure_angle, "consistent")
    s = np.array([a1, -a2, -a3, -a1, a2, a3])
    kh = np.array([p.kh1] * 3 + [p.kh2] * 3)
    M = np.eye(7)
    M[6, :6] = -s
    C = np.diag([2 * getattr(p, "xi_" + b) for b in BEARINGS] + [0.0])
    C[:6, 6] = 2 * s * kh * p.xi_h
    C[6, 6] = 2 * a3 ** 2 * p.xi_h
    K = np.diag([getattr(p, "kap_" + b) for b in BEARINGS] + [0.0])
    n0 = np.append(s * kh, a3 ** 2)
    return M, C, K, n0, n0.copy(), p.f_m * E7, lambda omega: (p.f_v + p.f_e * omega ** 2) * E7


def stiffness_modulation(p, tau, omega):
    """k(tau) - 1 by hand."""
    out = p.alpha * np.cos(omega * tau)
    for order, amp, phase in p.stiffness_harmonics:
        out = out + amp * np.cos(order * omega * tau + phase)
    return out


def deadzone(u, b):
    return np.where(u > b, u - b, np.where(u < -b, u + b, 0.0))


def cos_amplitude(system, omega):
    """Total cos(Omega tau) amplitude of the excitation, and the sin one."""
    _, orders, fc, fs = system.excitation(omega)
    assert set(orders.tolist()) <= {1}
    return fc.sum(axis=0), fs.sum(axis=0)


def eig_from(M, C, K_eff):
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K_eff, -Minv @ C]])
    return np.linalg.eigvals(A)


def check_against_reference(system, reference, p, tol=1e-14):
    M, C, K, n0, n1, F_mean, F_cos = reference
    np.testing.assert_allclose(system.M, M, rtol=0, atol=tol)
    np.testing.assert_allclose(system.C, C, rtol=0, atol=tol)
    np.testing.assert_allclose(system.K, K, rtol=0, atol=tol)
    e0 = system.elements[0]
    assert e0.kind == "deadzone" and e0.gap == p.b
    np.testing.assert_array_equal(e0.direction, E7)
    np.testing.assert_allclose(e0.vector, n0, rtol=0, atol=tol)
    assert e0.modulation.mean == 1.0 and e0.modulation.is_constant
    terms = p.stiffness_terms()
    if terms:
        assert len(system.elements) == 2
        e1 = system.elements[1]
        assert e1.kind == "deadzone" and e1.gap == p.b
        np.testing.assert_array_equal(e1.direction, E7)
        np.testing.assert_allclose(e1.vector, n1, rtol=0, atol=tol)
        assert e1.modulation.mean == 0.0
        assert e1.modulation.harmonics == terms
    else:
        assert len(system.elements) == 1
    np.testing.assert_allclose(system.mean_force, F_mean, rtol=0, atol=tol)
    for omega in (0.3, 1.0, 1.45, 2.5):
        mean, _, _, _ = system.excitation(omega)
        fc, fs = cos_amplitude(system, omega)
        np.testing.assert_allclose(mean, F_mean, rtol=0, atol=tol)
        np.testing.assert_allclose(fc, F_cos(omega), rtol=0, atol=tol)
        np.testing.assert_array_equal(fs, np.zeros(7))


# ---------------------------------------------------------------- the 7-DOF miter gear equations
@pytest.mark.parametrize("label", sorted(PARAM_SETS))
def test_seed_system_equals_the_printed_equations(label):
    p = PARAM_SETS[label]
    assert p.formulation == "seed"
    check_against_reference(gear_system(p), printed_seed_matrices(p), p)


def test_seed_default_params_are_the_miter7_preset():
    p = CPNF
    for b in BEARINGS:
        assert getattr(p, "xi_" + b) == 0.01 and getattr(p, "kap_" + b) == 1.0
    assert (p.xi_h1, p.xi_h2, p.xi_h, p.kh1, p.kh2) == (0.0125, 0.0125, 0.05, 0.5, 0.5)
    assert (p.f_m, p.f_v, p.f_e, p.b) == (0.5, 0.0, 0.2, 1.0)
    assert (p.pitch_angle, p.pressure_angle, p.formulation) == (45.0, 20.0, "seed")
    assert p.stiffness_harmonics == ()
    assert HB == CPNF


def test_seed_modulated_stiffness_acts_on_mesh_row_only():
    s = preset("cpnf", alpha=0.3)
    a3 = math.cos(math.radians(20.0))
    np.testing.assert_allclose(s.elements[1].vector, a3 * E7, rtol=0, atol=1e-15)
    assert s.elements[1].modulation.harmonics == ((1, 0.3, 0.0),)


@pytest.mark.parametrize("pitch,pressure", [(45.0, 20.0), (40.0, 22.5), (30.0, 14.5)])
def test_geometry_coefficients_follow_the_printed_formulas(pitch, pressure):
    for form in ("seed", "consistent"):
        got = hm.geometry_coefficients(pitch, pressure, form)
        np.testing.assert_allclose(got, printed_geometry(pitch, pressure, form), rtol=0, atol=1e-15)
        assert GearParams(pitch_angle=pitch, pressure_angle=pressure, formulation=form).geometry == got


# --------------------------------------------------------------------------- consistent formulation
@pytest.mark.parametrize("label", sorted(PARAM_SETS))
def test_consistent_system_projects_full_mesh_force_on_line_of_action(label):
    p = PARAM_SETS[label].replace(formulation="consistent")
    check_against_reference(gear_system(p), reference_consistent_matrices(p), p)


def test_consistent_mesh_row_carries_a3_squared_and_seed_a3():
    a3 = math.cos(math.radians(20.0))
    seed = preset("cpnf")
    cons = preset("cpnf", formulation="consistent")
    assert seed.elements[0].vector[LAM] == pytest.approx(a3, abs=1e-15)
    assert cons.elements[0].vector[LAM] == pytest.approx(a3 ** 2, abs=1e-15)
    assert seed.C[LAM, LAM] == pytest.approx(2 * a3 * 0.05, abs=1e-15)
    assert cons.C[LAM, LAM] == pytest.approx(2 * a3 ** 2 * 0.05, abs=1e-15)
    # the whole mesh force is modulated in the consistent formulation
    np.testing.assert_allclose(cons.elements[1].vector, cons.elements[0].vector, rtol=0, atol=1e-15)


def test_consistent_bearing_rows_are_minus_mass_row_times_kh():
    """Action = reaction: bearing coupling n0_i = s_i kh_j with s = -M[7, :6]."""
    p = CPNF.replace(kh1=0.3, kh2=0.7, formulation="consistent")
    s_ = gear_system(p)
    s = -s_.M[LAM, :6]
    kh = np.array([0.3] * 3 + [0.7] * 3)
    np.testing.assert_allclose(s_.elements[0].vector[:6], s * kh, rtol=0, atol=1e-15)
    np.testing.assert_allclose(s_.C[:6, LAM], 2 * p.xi_h * s * kh, rtol=0, atol=1e-15)


@pytest.mark.parametrize("pitch,pressure", [(45.0, 20.0), (40.0, 22.5), (60.0, 25.0), (20.0, 10.0)])
def test_consistent_direction_cosines_are_a_unit_vector_and_seed_not(pitch, pressure):
    a1, a2, a3, _, _ = GearParams(pitch_angle=pitch, pressure_angle=pressure,
                                  formulation="consistent").geometry
    assert math.isclose(a1 ** 2 + a2 ** 2 + a3 ** 2, 1.0, abs_tol=1e-15)
    a1, a2, a3, _, _ = GearParams(pitch_angle=pitch, pressure_angle=pressure).geometry
    d1, an = math.radians(pitch), math.radians(pressure)
    norm2 = a1 ** 2 + a2 ** 2 + a3 ** 2
    assert math.isclose(norm2, math.cos(d1) ** 2 + math.cos(an) ** 2, abs_tol=1e-15)
    assert abs(norm2 - 1.0) > 0.05
    if (pitch, pressure) == (45.0, 20.0):
        assert math.sqrt(norm2) == pytest.approx(1.176020, abs=1e-6)


# --------------------------------------------------------------------------- linear eigenvalues
def _near(ev, target, tol):
    return int(np.sum(np.abs(ev - target) < tol))


def test_linear_eigenvalues_in_contact_match_the_reference():
    ev = preset("cpnf", alpha=0.0).linear_eigenvalues(contact=True)
    assert ev.shape == (14,)
    for target in (-0.0645 + 1.5354j, -0.013 + 0.6306j):
        assert _near(ev, target, 1e-4) == 1, target
        assert _near(ev, np.conj(target), 1e-4) == 1, target
    assert _near(ev, -0.01 + 1.0j, 1e-4) == 5
    assert _near(ev, -0.01 - 1.0j, 1e-4) == 5
    assert np.all(ev.real < 0)


def test_linear_eigenvalues_without_contact_match_the_reference():
    ev = preset("cpnf", alpha=0.0).linear_eigenvalues(contact=False)
    real = np.sort(ev[np.abs(ev.imag) < 1e-12].real)
    assert real.shape == (2,)
    assert real[0] == pytest.approx(-0.0943, abs=1e-4)
    assert real[1] == pytest.approx(0.0, abs=1e-12)
    # six bearing pairs: five untouched, one damped further through the lam' coupling
    assert _near(ev, -0.01 + 1.0j, 1e-4) == 5
    assert np.sum(np.abs(ev.imag) > 0.5) == 12


def test_linear_eigenvalues_ignore_the_stiffness_modulation_mean_zero():
    a = np.sort_complex(preset("cpnf", alpha=0.0).linear_eigenvalues())
    b = np.sort_complex(preset("cpnf", alpha=0.4).linear_eigenvalues())
    assert np.max(np.abs(a[:, None] - b[None, :]).min(axis=1)) < 1e-12


@pytest.mark.parametrize("formulation", ["seed", "consistent"])
@pytest.mark.parametrize("contact", [True, False])
def test_linear_eigenvalues_equal_hand_built_state_matrix(formulation, contact):
    p = PARAM_SETS["perturbed"].replace(formulation=formulation)
    ref = printed_seed_matrices(p) if formulation == "seed" else reference_consistent_matrices(p)
    M, C, K, n0 = ref[:4]
    ev_ref = eig_from(M, C, K + (np.outer(n0, E7) if contact else 0.0))
    ev = gear_system(p).linear_eigenvalues(contact=contact)
    dist = np.abs(ev[:, None] - ev_ref[None, :])
    assert dist.min(axis=1).max() < 1e-10 and dist.min(axis=0).max() < 1e-10


def test_consistent_formulation_is_stable_in_contact_with_other_mesh_modes():
    ev = preset("cpnf", alpha=0.0, formulation="consistent").linear_eigenvalues(contact=True)
    assert np.all(ev.real < 0)
    assert _near(ev, -0.0645 + 1.5354j, 1e-3) == 0      # the seeds' numbers belong to the seeds


# --------------------------------------------------------------------------- static transmission error
@pytest.mark.parametrize("label", sorted(PARAM_SETS))
@pytest.mark.parametrize("formulation", ["seed", "consistent"])
def test_static_transmission_error(label, formulation):
    p = PARAM_SETS[label].replace(formulation=formulation, f_e=0.0, f_v=0.0, alpha=0.0,
                                  stiffness_harmonics=())
    a3 = math.cos(math.radians(p.pressure_angle))
    expected = p.b + p.f_m / (a3 if formulation == "seed" else a3 ** 2)
    assert static_transmission_error(p) == pytest.approx(expected, abs=1e-14)
    # K_eff q = F: in contact f(lam) = lam - b, so (K + n0 e7^T) q = F_mean + n0 b
    s = gear_system(p)
    n0 = s.elements[0].vector
    q = np.linalg.solve(s.K + np.outer(n0, E7), s.mean_force + n0 * p.b)
    assert q[LAM] == pytest.approx(expected, abs=1e-13)
    # and q is an equilibrium of the full nonlinear system
    residual = s.K @ q + s.nonlinear_force(q, 0.0, 1.0) - s.force(0.0, 1.0)
    np.testing.assert_allclose(residual, 0.0, atol=1e-13)


def test_static_transmission_error_cpnf_value():
    assert static_transmission_error(CPNF) == pytest.approx(1.0 + 0.5 / math.cos(math.radians(20)), abs=1e-15)
    assert static_transmission_error(CPNF) == pytest.approx(1.532089, abs=1e-6)


# --------------------------------------------------------------------------- sign pattern
def _hand_system(formulation, flip):
    base = preset("cpnf", alpha=0.0, formulation=formulation)
    C = np.array(base.C)
    n0 = np.array(base.elements[0].vector)
    if flip:
        C[:6, LAM] *= -1
        n0[:6] *= -1
    return System(base.M, C, base.K, (Element("deadzone", E7, n0, gap=1.0),), base.mean_force)


@pytest.mark.parametrize("formulation", ["consistent", "seed"])
def test_flipped_bearing_signs_make_the_linear_system_unstable(formulation):
    ev = _hand_system(formulation, flip=True).linear_eigenvalues(contact=True)
    unstable = ev[ev.real > 1e-6]
    assert unstable.size == 2                              # one complex pair
    assert abs(unstable[0].imag) > 0.1
    assert unstable[0] == pytest.approx(np.conj(unstable[1]), abs=1e-12)


@pytest.mark.parametrize("formulation", ["consistent", "seed"])
def test_unflipped_hand_built_system_is_stable(formulation):
    ev = _hand_system(formulation, flip=False).linear_eigenvalues(contact=True)
    assert np.all(ev.real < 0)
    ref = preset("cpnf", alpha=0.0, formulation=formulation).linear_eigenvalues(contact=True)
    assert np.abs(ev[:, None] - ref[None, :]).min(axis=1).max() < 1e-12


# --------------------------------------------------------------------------- structure of M
@pytest.mark.parametrize("formulation", ["seed", "consistent"])
@pytest.mark.parametrize("label", sorted(PARAM_SETS))
def test_mass_matrix_is_unit_lower_triangular_not_symmetric(formulation, label):
    M = gear_system(PARAM_SETS[label].replace(formulation=formulation)).M
    np.testing.assert_array_equal(np.triu(M, 1), 0.0)
    np.testing.assert_array_equal(np.diag(M), 1.0)
    np.testing.assert_array_equal(M[:6, :6], np.eye(6))
    assert np.linalg.det(M) == pytest.approx(1.0, abs=1e-14)
    assert not np.allclose(M, M.T)
    assert np.all(M[LAM, :6] != 0)


# --------------------------------------------------------------------------- validation
@pytest.mark.parametrize("kwargs,field", [
    (dict(b=0.0), r"\bb\b"),
    (dict(b=-0.5), r"\bb\b"),
    (dict(b=float("inf")), r"\bb\b"),
    (dict(xi_x1=-0.01), "xi_x1"),
    (dict(xi_z2=-1e-9), "xi_z2"),
    (dict(xi_h=-0.05), r"\bxi_h\b"),
    (dict(xi_h1=-0.1), "xi_h1"),
    (dict(kap_y1=0.0), "kap_y1"),
    (dict(kh2=-0.5), "kh2"),
    (dict(f_m=NAN), "f_m"),
    (dict(f_m=0.0), "f_m"),
    (dict(alpha=NAN), "alpha"),
    (dict(f_e=NAN), "f_e"),
    (dict(xi_h=NAN), r"\bxi_h\b"),
    (dict(b="1.0"), r"\bb\b"),
    (dict(pressure_angle=0.0), "pressure_angle"),
    (dict(pressure_angle=45.0), "pressure_angle"),
    (dict(pressure_angle=-20.0), "pressure_angle"),
    (dict(pressure_angle=60.0), "pressure_angle"),
    (dict(pressure_angle=NAN), "pressure_angle"),
    (dict(pitch_angle=90.0), "pitch_angle"),
    (dict(formulation="lagrange"), "formulation"),
    (dict(formulation=None), "formulation"),
])
def test_bad_gear_parameters_raise_value_error_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        GearParams(**kwargs)
    with pytest.raises(ValueError, match=field):
        CPNF.replace(**kwargs)
    with pytest.raises(ValueError, match=field):
        preset("cpnf", **kwargs)


@pytest.mark.parametrize("harmonics", [
    ((2, 0.1),),                       # not a triple
    ((2, 0.1, 0.0, 1.0),),
    ((1, 0.1, 0.0),),                  # order 1 is alpha
    ((0, 0.1, 0.0),),
    ((2.5, 0.1, 0.0),),                # non-integer order
    ((2, NAN, 0.0),),
    ((2, 0.1, float("inf")),),
    ((NAN, 0.1, 0.0),),                # NaN order
    (2, 0.1, 0.0),                     # a bare triple instead of a tuple of triples
    None,
], ids=["pair", "quadruple", "order1", "order0", "order2.5", "nan-amplitude", "inf-phase",
        "nan-order", "bare-triple", "none"])
def test_malformed_stiffness_harmonics_raise_value_error(harmonics):
    with pytest.raises(ValueError, match="stiffness_harmonics"):
        GearParams(stiffness_harmonics=harmonics)


def test_well_formed_stiffness_harmonics_are_normalised():
    p = GearParams(stiffness_harmonics=[[2, 0.1, 0.5], (3, 0.05, 0)])
    assert p.stiffness_harmonics == ((2, 0.1, 0.5), (3, 0.05, 0.0))
    assert p.stiffness_terms() == ((1, 0.2, 0.0), (2, 0.1, 0.5), (3, 0.05, 0.0))
    assert GearParams(alpha=0.0).stiffness_terms() == ()


def test_replace_with_unknown_name_raises_and_names_it():
    with pytest.raises(ValueError, match="bogus"):
        CPNF.replace(bogus=1.0)
    with pytest.raises(ValueError, match="Omega"):
        CPNF.replace(Omega=1.0)
    with pytest.raises(ValueError, match="bogus"):
        preset("cpnf", bogus=1.0)


def test_replace_returns_validated_copy():
    p = CPNF.replace(b=0.5, formulation="consistent")
    assert (p.b, p.formulation) == (0.5, "consistent")
    assert (CPNF.b, CPNF.formulation) == (1.0, "seed")


@pytest.mark.parametrize("omega", [0, 0.0, -1.0, -1e-300, NAN, float("inf"), float("-inf"), "fast", None])
def test_check_omega_rejects_non_positive_or_non_finite(omega):
    with pytest.raises(ValueError, match="(?i)omega"):
        check_omega(omega)


def test_check_omega_accepts_positive():
    assert check_omega(1.4) == 1.4
    assert isinstance(check_omega(2), float)
    assert check_omega(np.float64(0.2)) == 0.2


# --------------------------------------------------------------------------- presets
@pytest.mark.parametrize("name,ndof", [("miter7", 7), ("cpnf", 7), ("hb", 7), ("spur1dof", 1),
                                       ("duffing", 1), ("mathieu", 1), ("bevel_dimensional", 7),
                                       ("seed003", 7)])
def test_presets_build(name, ndof):
    s = preset(name)
    assert isinstance(s, System)
    assert s.ndof == ndof
    assert s.params == preset_params(name)
    assert s.M.shape == s.C.shape == s.K.shape == (ndof, ndof)


@pytest.mark.parametrize("alias,name", [("cpnf", "miter7"), ("hb", "miter7"),
                                        ("seed003", "bevel_dimensional")])
def test_preset_aliases_build_identical_systems(alias, name):
    assert hm.preset_name(alias) == name and hm.preset_name(name) == name
    assert preset_params(alias) is preset_params(name)
    override = {"zeta_m": 0.08} if name == "bevel_dimensional" else {"alpha": 0.3}
    old, new = preset(alias, **override), preset(name, **override)
    assert old.params == new.params and old.builder is new.builder and old.name == new.name
    for field in ("M", "C", "K", "mean_force"):
        assert np.array_equal(getattr(old, field), getattr(new, field))
    assert len(old.elements) == len(new.elements)
    for eo, en in zip(old.elements, new.elements):
        assert eo.kind == en.kind and eo.gap == en.gap
        assert np.array_equal(eo.vector, en.vector)


def test_preset_names_and_defaults():
    assert hm.DEFAULT_PRESET == "miter7" and preset().params == hm.MITER7
    assert CPNF is HB is hm.MITER7
    assert set(hm.PRESET_ALIASES) == {"cpnf", "hb", "seed003"}
    assert hm.SEED003 is hm.BEVEL_DIMENSIONAL and hm.seed003_system is hm.bevel_system
    for name in ("miter7", "bevel_dimensional", "cpnf", "hb", "seed003"):
        assert f"``{name}``" in preset.__doc__


def test_unknown_preset_raises():
    with pytest.raises(ValueError, match="nope"):
        preset("nope")
    with pytest.raises(ValueError, match="nope"):
        preset_params("nope")


def test_preset_overrides_are_applied():
    s = preset("cpnf", alpha=0.4, b=0.7)
    assert s.params.alpha == 0.4 and s.params.b == 0.7 and s.elements[0].gap == 0.7
    assert s.mesh.dof == LAM and s.mesh.b == 0.7 and s.mesh.f_m == 0.5 and s.mesh.xi_h == 0.05
    assert s.mesh.stiffness == Modulation(1.0, ((1, 0.4, 0.0),))
    assert preset("duffing", gamma=0.5).elements[0].vector[0] == 0.5


@pytest.mark.parametrize("cls,kwargs,field", [
    (Spur1DofParams, dict(b=0.0), r"\bb\b"),
    (Spur1DofParams, dict(b=-1.0), r"\bb\b"),
    (Spur1DofParams, dict(zeta=-0.01), "zeta"),
    (Spur1DofParams, dict(F_a=NAN), "F_a"),
    (Spur1DofParams, dict(F_m=NAN), "F_m"),
    (DuffingParams, dict(zeta=-0.01), "zeta"),
    (DuffingParams, dict(gamma=NAN), "gamma"),
    (DuffingParams, dict(F=float("inf")), r"\bF\b"),
    (MathieuParams, dict(zeta=-0.01), "zeta"),
    (MathieuParams, dict(eps=NAN), "eps"),
    (MathieuParams, dict(delta=NAN), "delta"),
])
def test_test_bed_parameters_validate(cls, kwargs, field):
    with pytest.raises(ValueError, match=field):
        cls(**kwargs)
    with pytest.raises(ValueError, match=field):
        cls().replace(**kwargs)


@pytest.mark.parametrize("cls", [Spur1DofParams, DuffingParams, MathieuParams])
def test_test_bed_replace_rejects_unknown_names(cls):
    with pytest.raises(ValueError, match="bogus"):
        cls().replace(bogus=1.0)


def test_test_bed_systems_follow_their_equations():
    sp_ = preset("spur1dof", zeta=0.03, F_m=0.2, F_a=0.07, b=1.0)
    np.testing.assert_allclose(sp_.C, [[0.06]])
    np.testing.assert_allclose(sp_.K, [[0.0]])
    assert sp_.elements[0].kind == "deadzone" and sp_.elements[0].gap == 1.0
    np.testing.assert_allclose(sp_.force(0.0, 0.8), [0.27])
    du = preset("duffing", zeta=0.02, gamma=0.3, F=0.1)
    np.testing.assert_allclose(du.C, [[0.04]])
    assert du.elements[0].kind == "cubic"
    np.testing.assert_allclose(du.nonlinear_force(np.array([2.0]), 0.0, 1.0), [0.3 * 8.0])
    ma = preset("mathieu", delta=0.3, eps=0.2)
    np.testing.assert_allclose(ma.K, [[0.3]])
    tau = 0.9
    np.testing.assert_allclose(ma.nonlinear_force(np.array([1.5]), tau, 1.0), [0.2 * math.cos(tau) * 1.5])


# --------------------------------------------------------------------------- System.replace, force
def test_system_replace_changes_the_modulation():
    s = preset("cpnf")
    s2 = s.replace(alpha=0.35)
    assert s2 is not s
    assert s.params.alpha == 0.2 and s2.params.alpha == 0.35
    assert s.elements[1].modulation.harmonics == ((1, 0.2, 0.0),)
    assert s2.elements[1].modulation.harmonics == ((1, 0.35, 0.0),)
    assert s2.mesh.stiffness.harmonics == ((1, 0.35, 0.0),)
    np.testing.assert_array_equal(s2.M, s.M)
    np.testing.assert_array_equal(s2.C, s.C)
    tau = np.array([0.0, 0.4, 1.7])
    q = np.zeros((3, 7))
    q[:, LAM] = 2.0
    dn = s2.nonlinear_force(q, tau, 1.3) - s.nonlinear_force(q, tau, 1.3)
    a3 = math.cos(math.radians(20.0))
    np.testing.assert_allclose(dn[:, LAM], 0.15 * np.cos(1.3 * tau) * a3 * 1.0, atol=1e-14)
    # alpha = 0 removes the modulated element; the formulation can be switched too
    assert len(s.replace(alpha=0.0).elements) == 1
    assert s.replace(formulation="consistent").params.formulation == "consistent"
    with pytest.raises(ValueError, match=r"\bb\b"):
        s.replace(b=-1.0)


def test_system_replace_needs_a_builder():
    s = System(np.eye(1), [[0.1]], [[1.0]], (), [0.0])
    with pytest.raises(ValueError):
        s.replace(alpha=0.1)


@pytest.mark.parametrize("formulation", ["seed", "consistent"])
def test_force_and_nonlinear_force_match_hand_computation(formulation):
    p = CPNF.replace(f_v=0.1, alpha=0.3, stiffness_harmonics=((2, 0.1, 0.4),), formulation=formulation)
    s = gear_system(p)
    ref = printed_seed_matrices(p) if formulation == "seed" else reference_consistent_matrices(p)
    n0, n1 = ref[3], ref[4]
    omega = 1.4
    tau = np.array([0.0, 0.7, 2.3, 5.1])
    # F(tau) = f_m e7 + (f_v + f_e Omega^2) cos(Omega tau) e7
    F = p.f_m * E7[None, :] + ((p.f_v + p.f_e * omega ** 2) * np.cos(omega * tau))[:, None] * E7[None, :]
    np.testing.assert_allclose(s.force(tau, omega), F, rtol=0, atol=1e-14)
    np.testing.assert_allclose(s.force(0.7, omega), F[1], rtol=0, atol=1e-14)
    # states in contact (lam > b, lam < -b) and inside the gap
    rng = np.random.default_rng(1)
    q = rng.normal(size=(4, 7))
    q[:, LAM] = [1.7, -2.4, 0.3, -1.0]
    f = deadzone(q[:, LAM], p.b)
    kv = stiffness_modulation(p, tau, omega)
    expected = f[:, None] * n0[None, :] + (kv * f)[:, None] * n1[None, :]
    got = s.nonlinear_force(q, tau, omega)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(got[2:], 0.0)          # |lam| <= b: no mesh force
    np.testing.assert_allclose(s.nonlinear_force(q[0], tau[0], omega), expected[0], rtol=0, atol=1e-14)


# --------------------------------------------------------------------------- positive stiffness
@pytest.mark.parametrize("alpha", [1.0, 1.5, -1.2])
def test_mesh_stiffness_variation_that_makes_k_negative_is_refused_naming_alpha(alpha):
    with pytest.raises(ValueError, match=r"\balpha\b.*\|alpha\| < 1"):
        preset("miter7", alpha=alpha)
    with pytest.raises(ValueError, match=r"\balpha\b"):
        GearParams(alpha=alpha)
    with pytest.raises(ValueError, match=r"\balpha\b"):
        preset("miter7").replace(alpha=alpha)


def test_stiffness_harmonics_that_make_k_negative_are_refused_naming_them():
    # with c = cos t: 1 + 0.6 c + 0.45 cos 2t = 0.55 + 0.6 c + 0.9 c^2 > 0 (minimum 0.45), while
    # 1 + 0.6 c + 0.9 cos(2t + pi) = 1.9 + 0.6 c - 1.8 c^2 is -0.5 at c = -1 (each |alpha_l| < 1);
    # the third case is judged by a fine grid
    theta = np.linspace(0, 2 * np.pi, 100001)
    for harmonics, ok in ((((2, 0.45, 0.0),), True), (((2, 0.9, np.pi),), False),
                          (((3, 0.5, 1.0), (5, 0.3, 0.0)), None)):
        k = 1 + 0.6 * np.cos(theta) + sum(a * np.cos(o * theta + p) for o, a, p in harmonics)
        expected_ok = bool(k.min() > 0)
        if ok is not None:
            assert expected_ok is ok
        if expected_ok:
            GearParams(alpha=0.6, stiffness_harmonics=harmonics)
        else:
            with pytest.raises(ValueError, match="stiffness_harmonics.*minimum"):
                GearParams(alpha=0.6, stiffness_harmonics=harmonics)
    # alpha alone is fine, a higher harmonic alone can break it too
    with pytest.raises(ValueError, match="stiffness_harmonics"):
        GearParams(alpha=0.0, stiffness_harmonics=((2, 1.2, 0.0),))


def test_modulation_minimum_is_exact_on_a_trigonometric_polynomial():
    from hbgear.model.system import Modulation, modulation_minimum
    theta = np.linspace(0, 2 * np.pi, 2_000_001)
    terms = ((1, 0.3, 0.2), (2, 0.25, -1.0), (7, 0.1, 0.4))
    k = 0.9 + sum(a * np.cos(o * theta + p) for o, a, p in terms)
    assert modulation_minimum(0.9, terms) == pytest.approx(k.min(), abs=1e-11)
    assert Modulation(0.9, terms).maximum() == pytest.approx(k.max(), abs=1e-11)
    assert modulation_minimum(2.0, ()) == 2.0


def test_generic_system_refuses_a_sign_changing_stiffness_factor_and_mesh_stiffness():
    from hbgear.model.system import Element, MeshInfo, Modulation, System
    one = np.ones(1)
    with pytest.raises(ValueError, match="modulation.*must stay > 0"):
        Element("deadzone", one, one, gap=1.0, modulation=Modulation(1.0, ((1, 1.3, 0.0),)))
    with pytest.raises(ValueError, match="modulation.*must stay < 0"):
        Element("linear", one, one, modulation=Modulation(-1.0, ((1, 1.3, 0.0),)))
    # a zero-mean modulation is a variation added to another term: both signs are fine
    Element("linear", one, one, modulation=Modulation(0.0, ((1, 1.3, 0.0),)))
    mesh = MeshInfo(dof=0, b=1.0, f_m=0.1, xi_h=0.05, stiffness=Modulation(1.0, ((1, 1.1, 0.0),)))
    with pytest.raises(ValueError, match="mesh stiffness must stay > 0"):
        System(np.eye(1), [[0.1]], [[0.0]], (Element("deadzone", one, one, gap=1.0),), [0.1], (),
               mesh=mesh)


def test_mathieu_keeps_its_sign_changing_stiffness():
    # the Ince-Strutt chart covers delta < 0 and |eps| > delta: the test bed accepts them
    ma = preset("mathieu", delta=-0.1, eps=0.5)
    np.testing.assert_allclose(ma.K, [[-0.1]])
    preset("mathieu", delta=0.1, eps=1.5)
