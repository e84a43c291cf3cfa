"""The dimensional front end: a straight bevel gear pair from its drawing.

:class:`GearPairDesign` holds the physical data of a straight bevel (miter) pair
with tooth friction, backlash and bearing clearance -- by default the table of
the paper that studies such a pair built from physical data (module, tooth
numbers, angles, mesh stiffness, transmission error, backlash, torque; "the
paper" below) -- plus what that paper leaves open (face width, bearings,
friction), and derives:

- the pitch-cone angles ``tan delta1 = sin S / (z2/z1 + cos S)``, ``delta2 = S - delta1``;
- the outer and mean pitch radii, ``R_m = R_e (1 - b / (2 R_a))`` with the
  cone distance ``R_a = R_e1 / sin delta1``;
- the equivalent (Tredgold) spur gears at the mean section: pitch radii
  ``r_v = R_m / cos delta``, base radii ``r_v cos alpha_n``, addendum one mean
  module, and from them the path of contact and the contact ratio;
- masses and inertias of solid steel frusta between the outer and inner
  pitch-cone sections (unless given), the torsional masses ``I / R_m^2`` and the
  equivalent mass ``m_e = m_t1 m_t2 / (m_t1 + m_t2)``;
- ``omega_n = sqrt(k_m / m_e)``, and the dimensionless model with time
  ``tau = omega_n t`` and lengths over ``b_c`` (as in the paper's section 1.3).

The equations are the ``consistent`` formulation of the 7-DOF model (docs: Theory,
the model;
they follow from Newton's law, which is what a dimensional model has to
obey), with the bearing springs turned into dead zones ``k_b f_b(x_i)`` of
half-clearance ``b_j`` and the tooth friction of :mod:`hbgear.model.friction`.
Building the :class:`~hbgear.model.system.System` is :func:`~hbgear.model.bevel_system`.
"""
from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass

from .params import GearParams, _check_finite, replace_fields

STEEL_DENSITY = 7850.0     # kg/m^3, steel (masses and inertias follow from the geometry)
BEARING_FIELDS = ("x1", "y1", "z1", "x2", "y2", "z2")
MAX_CONTACT_RATIO = 2.0    # the friction formulation has one or two tooth pairs in contact
MIN_CONTACT_RATIO = 1.0


@dataclass(frozen=True)
class Geometry:
    """What :class:`GearPairDesign` derives from the drawing (SI units, angles in rad).

    Attributes
    ----------
    delta1, delta2 : float
        Pitch-cone angles.
    cone_distance : float
        Outer cone distance ``R_a``.
    outer_radius1, outer_radius2, mean_radius1, mean_radius2 : float
        Outer and mean pitch radii ``R_e``, ``R_m``.
    mean_module : float
    virtual_radius1, virtual_radius2 : float
        Pitch radii ``r_v = R_m / cos delta`` of the equivalent spur gears.
    base_radius1, base_radius2 : float
        Their base radii ``r_v cos alpha_n``.
    base_pitch : float
        ``p_b = pi m_m cos alpha_n``.
    approach, recess : float
        Lengths of the path of contact before and after the pitch point.
    contact_ratio : float
        ``(approach + recess) / p_b``.
    mass1, mass2, inertia1, inertia2 : float
    torsional_mass1, torsional_mass2 : float
        ``I_j / R_mj^2``.
    equivalent_mass : float
        ``m_e``.
    omega_n : float
        ``sqrt(k_m / m_e)`` in rad/s.
    """

    delta1: float
    delta2: float
    cone_distance: float
    outer_radius1: float
    outer_radius2: float
    mean_radius1: float
    mean_radius2: float
    mean_module: float
    virtual_radius1: float
    virtual_radius2: float
    base_radius1: float
    base_radius2: float
    base_pitch: float
    approach: float
    recess: float
    contact_ratio: float
    mass1: float
    mass2: float
    inertia1: float
    inertia2: float
    torsional_mass1: float
    torsional_mass2: float
    equivalent_mass: float
    omega_n: float


def frustum(density, length, r_outer, r_inner):
    """Mass and polar moment of inertia of a solid frustum of revolution.

    .. math::

        m = \\frac{\\pi \\rho h}{3} (R^2 + R r + r^2), \\qquad
        I = \\frac{\\pi \\rho h}{10} \\frac{R^5 - r^5}{R - r}
    """
    m = math.pi * density * length / 3.0 * (r_outer ** 2 + r_outer * r_inner + r_inner ** 2)
    if r_outer == r_inner:
        inertia = 0.5 * m * r_outer ** 2
    else:
        inertia = (math.pi * density * length / 10.0 * (r_outer ** 5 - r_inner ** 5)
                   / (r_outer - r_inner))
    return m, inertia


@dataclass(frozen=True)
class GearPairDesign:
    """A straight bevel gear pair from its physical data (SI units, angles in deg).

    The defaults are the ``bevel_dimensional`` preset (alias ``"seed003"``): the
    table of the miter gear paper with tooth friction, backlash and bearing
    clearance ("paper" below), plus the choices it does not make (marked
    *chosen*), each a field.

    The bearing coordinates of both gears are the pinion's radial, axial and
    tangential directions at the mesh point (the layout of the 7-DOF model;
    docs: Theory, the model). For a 90 deg shaft angle they are also the gear's own axial,
    radial and tangential directions; for another shaft angle the gear's
    bearings are taken in the pinion's directions.

    Attributes
    ----------
    module : float
        Outer transverse module in m (paper: 4 mm).
    z1, z2 : int
        Tooth numbers of the pinion and the gear (paper: 12, 12).
    face_width : float
        Face width in m. *Chosen* 10 mm: the usual bevel-gear limit
        ``b <= R_a / 3`` (ISO 23509, AGMA 2005) gives 11.3 mm for this pair.
    shaft_angle : float
        Shaft angle ``Sigma`` (paper: 90 deg), in (0, 180).
    pressure_angle : float
        Normal pressure angle ``alpha_n`` (paper: 20 deg), in (0, 45).
    density : float
        Material density in kg/m^3 (steel, 7850).
    mass1, mass2, inertia1, inertia2 : float or None
        Masses (kg) and polar inertias (kg m^2); None derives them from solid
        frusta between the outer and inner pitch-cone sections.
    k_m : float
        Mean mesh stiffness in N/m (paper: 1e9).
    k_a : float
        Amplitude of its first harmonic, ``k(t) = k_m + k_a cos(omega_m t)``.
        *Chosen* 0.2 k_m, the ``alpha = 0.2`` of the foundation's presets.
    E : float
        Amplitude of the static transmission error in m (paper: 20 um).
    backlash : float
        Total backlash ``2b`` in m (paper: 40 um).
    bearing_clearance : float
        Half-clearance of every bearing in m, ``k f_b(x)`` is zero for
        ``|x| <= b_j``; 0 makes the bearings linear. Paper: ``b_j / b_c = 1``.
    k_b : float
        Stiffness of every bearing in N/m. *Chosen* 1e9, equal to ``k_m``:
        a small rolling-element bearing is of order 1e8 to 1e9 N/m.
    zeta_b : float
        Bearing damping ratio, ``c_b = 2 zeta_b sqrt(k_b m_j)``. *Chosen* 0.02.
    T1 : float
        Input torque on the pinion in N m (paper: 200); the gear carries
        ``T2 = T1 z2 / z1``.
    mu : float
        Tooth friction coefficient. *Chosen* 0.05, lubricated steel teeth
        (He, Gunda and Singh 2007 study 0.03 to 0.1); 0 removes the friction.
    zeta_m : float
        Mesh damping ratio, ``c_m = 2 zeta_m sqrt(k_m m_e)`` (paper: 0.07).
    b_c : float
        Characteristic length of the non-dimensionalisation in m (paper: 1e-4).
    """

    module: float = 4e-3
    z1: int = 12
    z2: int = 12
    face_width: float = 10e-3
    shaft_angle: float = 90.0
    pressure_angle: float = 20.0
    density: float = STEEL_DENSITY
    mass1: float | None = None
    mass2: float | None = None
    inertia1: float | None = None
    inertia2: float | None = None
    k_m: float = 1e9
    k_a: float = 0.2e9
    E: float = 20e-6
    backlash: float = 40e-6
    bearing_clearance: float = 1e-4
    k_b: float = 1e9
    zeta_b: float = 0.02
    T1: float = 200.0
    mu: float = 0.05
    zeta_m: float = 0.07
    b_c: float = 1e-4

    def __post_init__(self):
        for name in ("z1", "z2"):
            v = getattr(self, name)
            ok = (not isinstance(v, bool) and isinstance(v, numbers.Real) and math.isfinite(v)
                  and int(v) == v and v >= 5)
            if not ok:
                raise ValueError(f"{name} (number of teeth) must be an integer >= 5, got {v!r}")
            object.__setattr__(self, name, int(v))
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name in ("z1", "z2") or (v is None and f.name.startswith(("mass", "inertia"))):
                continue
            _check_finite(f.name, v)
        positive = ("module", "face_width", "density", "k_m", "k_b", "b_c", "backlash")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("mass1", "mass2", "inertia1", "inertia2"):
            v = getattr(self, name)
            if v is not None and v <= 0:
                raise ValueError(f"{name} must be > 0 (or None to derive it), got {v!r}")
        for name in ("E", "bearing_clearance", "zeta_b", "mu", "zeta_m", "T1"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.T1 == 0:
            raise ValueError(f"T1 (input torque) must be > 0, got {self.T1!r}")
        if not 0 < self.shaft_angle < 180:
            raise ValueError(f"shaft_angle must be in (0, 180) deg, got {self.shaft_angle!r}")
        if not 0 < self.pressure_angle < 45:
            raise ValueError(f"pressure_angle must be in (0, 45) deg, got {self.pressure_angle!r}")
        if not 0 <= self.k_a < self.k_m:
            raise ValueError(f"k_a (stiffness variation) must be in [0, k_m), got {self.k_a!r}")
        if self.mu >= 1:
            raise ValueError(f"mu (friction coefficient) must be in [0, 1), got {self.mu!r}")
        ra = self.cone_distance
        if self.face_width >= ra / 2:
            raise ValueError(f"face_width must be < half the cone distance ({ra / 2:.6g} m), "
                             f"got {self.face_width!r}")
        eps = self.geometry.contact_ratio
        if not MIN_CONTACT_RATIO < eps < MAX_CONTACT_RATIO:
            raise ValueError(f"the contact ratio of the equivalent spur gears must be in (1, 2) "
                             f"for the friction model, got {eps:.4f} (z1={self.z1}, z2={self.z2}, "
                             f"pressure_angle={self.pressure_angle})")

    def replace(self, **overrides):
        """A validated copy with ``overrides`` applied; unknown names raise ValueError."""
        return replace_fields(self, overrides)

    def to_dict(self):
        return dataclasses.asdict(self)

    @property
    def pitch_angles(self):
        """``(delta1, delta2)`` in degrees."""
        s = math.radians(self.shaft_angle)
        d1 = math.atan2(math.sin(s), self.z2 / self.z1 + math.cos(s))
        return math.degrees(d1), self.shaft_angle - math.degrees(d1)

    @property
    def cone_distance(self):
        """Outer cone distance ``R_a = m z1 / (2 sin delta1)`` in m."""
        return self.module * self.z1 / (2 * math.sin(math.radians(self.pitch_angles[0])))

    @property
    def geometry(self) -> Geometry:
        """The derived geometry, masses and scales."""
        d1, d2 = (math.radians(a) for a in self.pitch_angles)
        an = math.radians(self.pressure_angle)
        b = self.face_width
        ra = self.cone_distance
        re1, re2 = self.module * self.z1 / 2, self.module * self.z2 / 2
        shrink = 1 - b / (2 * ra)
        rm1, rm2, mm = re1 * shrink, re2 * shrink, self.module * shrink
        rv1, rv2 = rm1 / math.cos(d1), rm2 / math.cos(d2)
        rb1, rb2 = rv1 * math.cos(an), rv2 * math.cos(an)
        pb = math.pi * mm * math.cos(an)
        # path of contact: the driven gear's tip limits the approach, the driver's the recess
        approach = math.sqrt((rv2 + mm) ** 2 - rb2 ** 2) - rv2 * math.sin(an)
        recess = math.sqrt((rv1 + mm) ** 2 - rb1 ** 2) - rv1 * math.sin(an)
        inner = 1 - b / ra
        m1, i1 = frustum(self.density, b * math.cos(d1), re1, re1 * inner)
        m2, i2 = frustum(self.density, b * math.cos(d2), re2, re2 * inner)
        m1 = m1 if self.mass1 is None else self.mass1
        m2 = m2 if self.mass2 is None else self.mass2
        i1 = i1 if self.inertia1 is None else self.inertia1
        i2 = i2 if self.inertia2 is None else self.inertia2
        mt1, mt2 = i1 / rm1 ** 2, i2 / rm2 ** 2
        me = mt1 * mt2 / (mt1 + mt2)
        return Geometry(d1, d2, ra, re1, re2, rm1, rm2, mm, rv1, rv2, rb1, rb2, pb, approach,
                        recess, (approach + recess) / pb, m1, m2, i1, i2, mt1, mt2, me,
                        math.sqrt(self.k_m / me))

    # ---- the non-dimensionalisation (the paper's section 1.3) ----

    def gear_params(self) -> GearParams:
        """The foundation's dimensionless parameters (``consistent`` formulation).

        .. math::

            \\kappa_i = \\frac{k_b}{m_j \\omega_n^2},\\quad
            \\xi_i = \\zeta_b \\sqrt{\\kappa_i},\\quad
            k_{hj} = \\frac{m_e}{m_j},\\quad \\xi_h = \\zeta_m,\\quad
            f_m = \\frac{a_3 T_1}{R_{m1} k_m b_c},\\quad f_e = \\frac{E}{b_c},\\quad
            b = \\frac{2b/2}{b_c},\\quad \\alpha = \\frac{k_a}{k_m}
        """
        g = self.geometry
        wn2 = g.omega_n ** 2
        values = {}
        for name in BEARING_FIELDS:
            mj = g.mass1 if name.endswith("1") else g.mass2
            kap = self.k_b / (mj * wn2)
            values["kap_" + name] = kap
            values["xi_" + name] = self.zeta_b * math.sqrt(kap)
        a3 = math.cos(math.radians(self.pressure_angle))
        return GearParams(**values, xi_h1=0.0, xi_h2=0.0, xi_h=self.zeta_m,
                          kh1=g.equivalent_mass / g.mass1, kh2=g.equivalent_mass / g.mass2,
                          f_m=a3 * self.T1 / (g.mean_radius1 * self.k_m * self.b_c), f_v=0.0,
                          f_e=self.E / self.b_c, b=self.backlash / (2 * self.b_c),
                          alpha=self.k_a / self.k_m, pitch_angle=math.degrees(g.delta1),
                          pressure_angle=self.pressure_angle, formulation="consistent")

    @property
    def bearing_gap(self):
        """The dimensionless bearing half-clearance ``b_j / b_c``."""
        return self.bearing_clearance / self.b_c

    @classmethod
    def from_dimensionless(cls, params: GearParams, *, mu, bearing_gap, base: "GearPairDesign"):
        """The design whose :meth:`gear_params` is ``params`` (and whose friction
        coefficient and bearing gap are ``mu``, ``bearing_gap``), with the
        geometry, the masses, ``k_m`` and ``b_c`` of ``base``: the inverse of the
        non-dimensionalisation.  The bearing stiffness and damping ratio are
        read from ``x1``'s (the design has one bearing stiffness)."""
        g = base.geometry
        a3 = math.cos(math.radians(params.pressure_angle))
        k_b = params.kap_x1 * g.mass1 * g.omega_n ** 2
        return base.replace(
            k_a=params.alpha * base.k_m, E=params.f_e * base.b_c,
            backlash=2 * params.b * base.b_c, bearing_clearance=bearing_gap * base.b_c,
            k_b=k_b, zeta_b=params.xi_x1 / math.sqrt(params.kap_x1),
            T1=params.f_m * g.mean_radius1 * base.k_m * base.b_c / a3, mu=mu,
            zeta_m=params.xi_h, pressure_angle=params.pressure_angle)

    def frequency_ratio(self, omega_m):
        """``Omega = omega_m / omega_n`` for a mesh frequency ``omega_m`` in rad/s."""
        return omega_m / self.geometry.omega_n

    def mesh_frequency(self, omega):
        """The mesh frequency ``omega_m = Omega omega_n`` in rad/s."""
        return omega * self.geometry.omega_n


BEVEL_DIMENSIONAL = GearPairDesign()
SEED003 = BEVEL_DIMENSIONAL   # the old name, kept as an alias
