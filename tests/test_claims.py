"""The mean-load identity of the mesh row, the lower bound it puts on the dynamic load
coefficient, and the excitation phases ``phi_k``, ``phi_e`` (docs: Claims of the papers).

**Identity.** The mesh row of the 7-DOF miter gear (both formulations) is

.. math::

    m_7 \\cdot q'' + c\\,\\big(k(\\tau) f(\\lambda) + 2\\xi_h\\lambda'\\big)
        = f_m + f_v\\cos\\Omega\\tau + f_e\\Omega^2\\cos(\\Omega\\tau + \\phi_e),

with ``c = a3`` (``seed``) or ``a3^2`` (``consistent``) and no stiffness term in the
bearing coordinates.  Averaged over a period of a periodic orbit the accelerations,
``lam'`` and the harmonics vanish, so ``c <k f(lam)> = f_m`` exactly.

**Bound.** ``k f > 0`` only in front contact (``lam > b``), a fraction
``phi = 1 - NMDC - BMDC`` of the period, and there ``F_n = k f + 2 xi_h lam'`` has the
same integral as ``k f`` (each contact interval starts and ends at ``lam = b``).  Hence

.. math::

    \\mathrm{DLC} \\ge \\frac{1 + c\\,\\langle (k f)^- \\rangle / f_m}{c\\,\\varphi}
                 \\ge \\frac{1}{c\\,\\varphi}.

The tests check the identity by quadrature on computed orbits (no impact, single- and
double-sided impacts, both formulations, a nonzero phase) and the bound against the
DLC of :mod:`hbgear.metrics`.
"""
import math

import numpy as np
from scipy.optimize import linear_sum_assignment
import pytest
from scipy.interpolate import CubicHermiteSpline

import hbgear
from hbgear.metrics import crossing_times
from hbgear.model import GearParams, gear_system
from hbgear.model.derivation import numeric_matrices
from hbgear.shooting import ShootingOptions

LAM = 6                  # index of lam in q
NDOF = 7
# Dense samples per period: the cubic Hermite interpolant between them errs by about
# h^4 |lam''''| / 384, below 1e-9 here, far inside IDENTITY_RTOL.
SAMPLES = 512
GAUSS_NODES = 6          # Gauss-Legendre nodes per smooth piece (exact to degree 11)
# The identity holds to the orbit's integration accuracy (shooting at rtol 1e-10) plus the
# interpolation error; 1e-7 of f_m leaves two decades of margin.
IDENTITY_RTOL = 1e-7
BOUND_RTOL = 1e-9        # DLC >= bound, up to rounding
OPTIONS = ShootingOptions(samples_per_period=SAMPLES)

# Operating points (preset fields, Omega): label they are expected to give.
# The last three are double-sided (2/1) orbits at a larger transmission error and a
# lighter load than the miter7 preset (docs: Claims of the papers, where 2/1 orbits occur).
POINTS = {
    "1/1 seed": (dict(alpha=0.2), 1.5, "1/1"),
    "1/1 consistent": (dict(alpha=0.2, formulation="consistent"), 1.5, None),
    "0/1": (dict(alpha=0.2), 1.2, "0/1"),
    "1/1 phased": (dict(alpha=0.3, phi_e=1.0, phi_k=-0.4), 1.45, None),
    "2/1 low": (dict(alpha=0.2, f_e=0.8, f_m=0.2), 0.45, "2/1"),
    "2/1 f_e=0.8": (dict(alpha=0.2, f_e=0.8, f_m=0.2), 1.30, "2/1"),
    "2/1 f_e=1.0": (dict(alpha=0.2, f_e=1.0, f_m=0.3), 1.40, "2/1"),
}


def mesh_row_coefficient(system):
    """``c``: the mesh row's coefficient of ``k f(lam)``, after checking the structure the
    identity needs (no bearing stiffness or bearing damping in the mesh row, the damping
    ``2 c xi_h`` on ``lam'``, the same ``c`` on the modulated part of ``k``)."""
    p = system.params
    _, C, K, n0, n1, F_mean, _ = numeric_matrices(p)
    c = n0[LAM]
    assert np.all(K[LAM] == 0.0)
    assert np.all(C[LAM, :LAM] == 0.0)
    assert C[LAM, LAM] == pytest.approx(2.0 * c * p.xi_h, rel=1e-14)
    assert n1[LAM] == pytest.approx(c, rel=1e-14)
    assert F_mean[LAM] == p.f_m and np.all(F_mean[:LAM] == 0.0)
    return c


def elastic_force_averages(system, orbit):
    """``<k f>``, ``<(k f)^+>`` and ``<(k f)^->`` over the orbit's period, by Gauss-Legendre
    quadrature of the Hermite interpolant of ``lam`` on the pieces between the samples and
    the crossings of ``+-b`` (``f`` is smooth on each)."""
    tau, x = orbit.tau, orbit.x
    lam, dlam = x[:, LAM], x[:, NDOF + LAM]
    b, omega = system.mesh.b, orbit.omega
    cuts = [tau] + [crossing_times(tau, lam, dlam, lev) for lev in (b, -b)]
    edges = np.unique(np.concatenate(cuts))
    spline = CubicHermiteSpline(tau, lam, dlam)
    nodes, weights = np.polynomial.legendre.leggauss(GAUSS_NODES)
    lo, hi = edges[:-1, None], edges[1:, None]
    t = 0.5 * (lo + hi) + 0.5 * (hi - lo) * nodes
    w = 0.5 * (hi - lo) * weights
    u = spline(t)
    f = np.where(u > b, u - b, np.where(u < -b, u + b, 0.0))
    kf = system.mesh.stiffness(t, omega) * f
    span = tau[-1] - tau[0]
    return (float(np.sum(w * kf)) / span, float(np.sum(w * np.maximum(kf, 0.0))) / span,
            float(np.sum(w * np.maximum(-kf, 0.0))) / span)


def dlc_bounds(system, orbit, c):
    """The two lower bounds of the DLC: ``(1 + c <(kf)^-> / f_m) / (c phi)`` and
    ``1 / (c phi)``, with the front-contact fraction ``phi = 1 - NMDC - BMDC``."""
    f_m = system.mesh.f_m
    _, _, negative = elastic_force_averages(system, orbit)
    phi = 1.0 - orbit.nmdc - orbit.bmdc
    return (1.0 + c * negative / f_m) / (c * phi), 1.0 / (c * phi)


@pytest.fixture(scope="module")
def orbits():
    out = {}
    for name, (fields, omega, _) in POINTS.items():
        system = hbgear.preset("miter7", **fields)
        out[name] = (system, hbgear.periodic_orbit(system, omega, options=OPTIONS, samples=True))
    return out


@pytest.mark.parametrize("name", list(POINTS))
def test_the_orbits_are_the_expected_ones(orbits, name):
    system, orbit = orbits[name]
    expected = POINTS[name][2]
    assert orbit.success and orbit.stable
    if expected is not None:
        assert orbit.label == expected


@pytest.mark.parametrize("name", list(POINTS))
def test_mesh_row_average_is_the_mean_load(orbits, name):
    # c <k f(lam)> = f_m on every periodic orbit, whatever its impacts
    system, orbit = orbits[name]
    c = mesh_row_coefficient(system)
    mean, positive, negative = elastic_force_averages(system, orbit)
    assert c * mean == pytest.approx(system.mesh.f_m, rel=IDENTITY_RTOL)
    assert positive - negative == pytest.approx(mean, rel=1e-12)
    assert (negative > 0) == (orbit.impact_state == 2)


@pytest.mark.parametrize("name", list(POINTS))
def test_dlc_is_above_the_mean_load_bound(orbits, name):
    system, orbit = orbits[name]
    c = mesh_row_coefficient(system)
    refined, simple = dlc_bounds(system, orbit, c)
    assert refined >= simple
    assert orbit.dlc >= refined * (1.0 - BOUND_RTOL)


def test_double_sided_orbits_at_the_papers_back_meshing_load_far_more_than_2_8(orbits):
    # The 2/1 orbits with BMDC near the papers' 0.38 carry a DLC five to seven times 2.8
    for name in ("2/1 f_e=0.8", "2/1 f_e=1.0"):
        _, orbit = orbits[name]
        assert 0.35 < orbit.bmdc < 0.45
        assert orbit.dlc > 5 * 2.8


def harmonic_dlc_estimate(bmdc, f_m, b, c):
    """DLC of the near-harmonic orbit ``lam = m + A cos(theta)`` (``k = 1``, damping part
    left out) whose back-meshing duty is ``bmdc`` and whose elastic force has the mean
    ``f_m / c``: the front fraction ``phi`` solves the mean-load identity."""
    from scipy.optimize import brentq

    def amplitude(phi):
        return 2.0 * b / (math.cos(math.pi * bmdc) + math.cos(math.pi * phi))

    def lobe(frac):
        return math.sin(math.pi * frac) - math.pi * frac * math.cos(math.pi * frac)

    def residual(phi):
        return amplitude(phi) / math.pi * (lobe(phi) - lobe(bmdc)) - f_m / c

    phi = brentq(residual, bmdc, 1.0 - bmdc - 1e-9)
    return amplitude(phi) * (1.0 - math.cos(math.pi * phi)) / f_m, phi


def test_the_harmonic_estimate_at_bmdc_0_38_is_far_above_2_8():
    c = GearParams().geometry[2]
    dlc, phi = harmonic_dlc_estimate(0.38, 0.5, 1.0, c)
    assert dlc > 2.5 * 2.8 and 0.4 < phi < 0.5
    # and the mean-load bound at the same fractions is consistent with it
    assert dlc > 1.0 / (c * phi)


# ------------------------------------------------------------------ excitation phases
def test_phases_are_validated_fields():
    p = GearParams(phi_k=0.3, phi_e=-1.2)
    assert (p.phi_k, p.phi_e) == (0.3, -1.2)
    assert p.stiffness_terms()[0] == (1, 0.2, 0.3)
    for bad in (float("nan"), float("inf"), "1", True, None):
        with pytest.raises(ValueError, match="phi_e"):
            GearParams(phi_e=bad)
        with pytest.raises(ValueError, match="phi_k"):
            GearParams().replace(phi_k=bad)


def test_zero_phases_build_the_same_arrays_as_before():
    # phase 0: the stiffness modulation keeps phase 0.0, the forcing's sine part is +0.0
    # exactly, so every packed array, and every result, is the one without phases
    for formulation in ("seed", "consistent"):
        s = gear_system(GearParams(formulation=formulation))
        h, = s.harmonics
        _, _, _, _, _, _, F_cos1 = numeric_matrices(s.params, omega=1.0)
        assert np.array_equal(h.cos, F_cos1) and h.omega_power == 2
        assert np.all(h.sin == 0.0) and not np.any(np.signbit(h.sin))
        assert s.elements[1].modulation.harmonics == ((1, 0.2, 0.0),)
        assert s.mesh.stiffness.harmonics == ((1, 0.2, 0.0),)


def test_phase_enters_the_forcing_and_the_stiffness():
    s = gear_system(GearParams(phi_e=0.7, phi_k=-0.2))
    tau = np.linspace(0.0, 10.0, 7)
    omega = 1.3
    f = s.force(tau, omega)[:, LAM]
    expected = 0.5 + 0.2 * omega ** 2 * np.cos(omega * tau + 0.7)
    assert np.allclose(f, expected, rtol=0, atol=1e-14)
    k = s.mesh.stiffness(tau, omega)
    assert np.allclose(k, 1 + 0.2 * np.cos(omega * tau - 0.2), rtol=0, atol=1e-15)


VERIFY_TOL = 1e-3        # HB (H = 9) against shooting on lam's extremes
RESPONSE_CHANGE = 0.05   # a quarter-period relative phase moves max lam at Omega = 1.3 by 0.16
SHIFT_SAMPLE = 64        # the time shift s: 64 of the SAMPLES samples, an eighth of T
SHIFT_RTOL = 1e-7        # two orbits solved separately at NEWTON_TOL: agree to ~1e-9


def test_a_common_phase_is_a_time_shift():
    # phi_k = phi_e = Omega s shifts every solution by s: q_shifted(tau) = q(tau + s)
    omega = 1.5
    base = hbgear.preset("miter7", alpha=0.2)
    o0 = hbgear.periodic_orbit(base, omega, period=1, options=OPTIONS, samples=True)
    s = o0.tau[SHIFT_SAMPLE] - o0.tau[0]
    shifted = base.replace(phi_k=omega * s, phi_e=omega * s)
    o1 = hbgear.periodic_orbit(shifted, omega, period=1, guess=o0.x[SHIFT_SAMPLE],
                               options=OPTIONS, samples=True)
    assert o1.success and o1.label == o0.label
    assert np.allclose(o1.x0, o0.x[SHIFT_SAMPLE], rtol=0, atol=SHIFT_RTOL)
    for name in ("lam_min", "lam_max", "nmdc", "bmdc", "dlc"):
        assert getattr(o1, name) == pytest.approx(getattr(o0, name), rel=SHIFT_RTOL), name
    # the monodromies are conjugate: the same multipliers
    # (matched as sets: the five bearing pairs share one multiplier pair, so no ordering
    # pairs them reliably)
    dist = np.abs(o1.multipliers[:, None] - o0.multipliers[None, :])
    rows, cols = linear_sum_assignment(dist)
    assert dist[rows, cols].max() < 1e-6


def test_a_relative_phase_changes_the_response():
    # phi_e - phi_k != 0 changes the FRC; the HB curve with the phase agrees with shooting
    gear = hbgear.preset("miter7", alpha=0.3)
    span = (1.3, 1.6)

    def curve(system):
        frc = hbgear.frequency_response(system, span, method="aft", harmonics=9,
                                        verify="shooting", verify_every=4)
        assert frc.verification["max_d_lam"] < VERIFY_TOL
        return frc

    def at_start(frc):
        i = int(np.argmin(np.abs(frc.omega - span[0])))
        assert frc.omega[i] == pytest.approx(span[0], abs=1e-12)
        return frc.lam_max[i]

    plain, phased = curve(gear), curve(gear.replace(phi_e=math.pi / 2))
    assert abs(at_start(phased) - at_start(plain)) > RESPONSE_CHANGE
