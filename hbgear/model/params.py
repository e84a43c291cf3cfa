"""Parameters of the 7-DOF miter gear model and their presets (docs: Theory, the model).

The parameters are dimensionless, as in section 1 of *Parametric Solution Domain
Structures for Bifurcation and Non-Meshing Dynamic Characteristics of Miter Gear
Systems*, whose dynamic transmission error is

.. math::

    \\lambda = (x_1 - x_2) a_1 - (y_1 - y_2) a_2
               - (z_1 + r_1 \\theta_1 - z_2 - r_2 \\theta_2) a_3 - e(\\tau)

with mesh stiffness :math:`k(\\tau) = 1 + \\sum_l \\alpha_l \\cos(l \\Omega \\tau + \\phi_l)`
and transmission error :math:`e(\\tau) = f_e \\cos(\\Omega \\tau + \\phi_e)`.
``alpha`` is the first harmonic :math:`\\alpha_1` and ``phi_k`` its phase
:math:`\\phi_1`; ``stiffness_harmonics`` holds the optional higher ones as
``((order, amplitude, phase), ...)``; ``phi_e`` is the phase of the transmission
error.  Both phases are 0 by default, as in the papers' studies.
"""
from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field

from .system import modulation_minimum

BEARINGS = ("x1", "y1", "z1", "x2", "y2", "z2")
FORMULATIONS = ("seed", "consistent")


def _check_finite(name, value):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")


def check_int(name, value, low):
    """Validate an integral count ``>= low`` (``2.0`` passes, ``True``, ``2.5`` and NaN do not).

    Returns it as int."""
    ok = (not isinstance(value, bool) and isinstance(value, numbers.Real)
          and math.isfinite(value) and int(value) == value and value >= low)
    if not ok:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def replace_fields(params, overrides):
    """A copy of the parameter dataclass ``params`` with ``overrides`` applied (its
    ``__post_init__`` validates it); unknown names raise ValueError.  The ``replace`` of
    every parameter dataclass."""
    names = {f.name for f in dataclasses.fields(params)}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown}; known: {sorted(names)}")
    return dataclasses.replace(params, **overrides)


def check_omega(omega, name="omega"):
    """Validate an excitation frequency: finite and > 0. Returns it as float."""
    if isinstance(omega, bool):
        raise ValueError(f"{name} must be a real number, got {omega!r}")
    try:
        value = float(omega)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {omega!r}") from None
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} (Omega) must be finite and > 0, got {omega!r}")
    return value


@dataclass(frozen=True)
class GearParams:
    """Dimensionless parameters of the 7-DOF miter gear pair (docs: Theory, the model).

    Every field is validated on construction; :meth:`replace` returns a
    validated copy.  Angles are in degrees.

    Attributes
    ----------
    xi_x1, xi_y1, xi_z1, xi_x2, xi_y2, xi_z2 : float
        Bearing damping ratios (>= 0).
    kap_x1, ..., kap_z2 : float
        Bearing stiffness ratios (> 0).
    xi_h1, xi_h2 : float
        Mesh damping felt by the pinion and the gear bearings (seed formulation).
    xi_h : float
        Mesh damping ratio of the mesh row.
    kh1, kh2 : float
        Mesh-to-bearing stiffness ratios.
    f_m : float
        Mean mesh load (> 0).
    f_v : float
        Amplitude of a load variation ``f_v cos(Omega tau)``.
    f_e : float
        Transmission-error amplitude: the mesh row is forced by ``f_e Omega^2 cos(Omega tau)``.
    b : float
        Half-backlash (> 0).
    alpha : float
        First stiffness harmonic, ``k = 1 + alpha cos(Omega tau)``; ``|alpha| < 1``,
        so that the mesh stiffness stays positive.
    stiffness_harmonics : tuple of (int, float, float)
        Higher harmonics ``(l, alpha_l, phi_l)`` of ``k(tau)``; with ``alpha`` they
        must keep ``k(tau) > 0`` over the whole period (a ValueError names the
        field that breaks it).
    phi_k : float
        Phase of the first stiffness harmonic in radians,
        ``k = 1 + alpha cos(Omega tau + phi_k) + ...`` (default 0).
    phi_e : float
        Phase of the transmission error in radians, ``e = f_e cos(Omega tau + phi_e)``:
        the mesh row is forced by ``f_e Omega^2 cos(Omega tau + phi_e)`` (default 0).
        Only the phase relative to ``phi_k`` changes the dynamics; shifting both by
        ``Omega s`` shifts the orbit by ``s`` in time.
    pitch_angle : float
        Pinion pitch-cone angle delta1 in degrees (45 for a miter pair).
    pressure_angle : float
        Normal pressure angle alpha_n in degrees.
    formulation : {"seed", "consistent"}
        Which form of the equations: ``"seed"``, the equations as printed in the
        miter gear papers (the default: their results come from it), or
        ``"consistent"``, derived from the kinematics of ``lam`` by Lagrange's
        equations (a unit line-of-action vector, one mesh force projected on every
        bearing; ``derivations/01_miter_gear_equations.ipynb`` shows both).
    """

    xi_x1: float = 0.01
    xi_y1: float = 0.01
    xi_z1: float = 0.01
    xi_x2: float = 0.01
    xi_y2: float = 0.01
    xi_z2: float = 0.01
    kap_x1: float = 1.0
    kap_y1: float = 1.0
    kap_z1: float = 1.0
    kap_x2: float = 1.0
    kap_y2: float = 1.0
    kap_z2: float = 1.0
    xi_h1: float = 0.0125
    xi_h2: float = 0.0125
    xi_h: float = 0.05
    kh1: float = 0.5
    kh2: float = 0.5
    f_m: float = 0.5
    f_v: float = 0.0
    f_e: float = 0.2
    b: float = 1.0
    alpha: float = 0.2
    stiffness_harmonics: tuple = field(default=())
    phi_k: float = 0.0
    phi_e: float = 0.0
    pitch_angle: float = 45.0
    pressure_angle: float = 20.0
    formulation: str = "seed"

    def __post_init__(self):
        for f in dataclasses.fields(self):
            if f.name in ("stiffness_harmonics", "formulation"):
                continue
            _check_finite(f.name, getattr(self, f.name))
        for name in BEARINGS:
            if getattr(self, "xi_" + name) < 0:
                raise ValueError(f"xi_{name} (damping) must be >= 0, got {getattr(self, 'xi_' + name)!r}")
            if getattr(self, "kap_" + name) <= 0:
                raise ValueError(f"kap_{name} (bearing stiffness) must be > 0, got {getattr(self, 'kap_' + name)!r}")
        for name in ("xi_h1", "xi_h2", "xi_h"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} (damping) must be >= 0, got {getattr(self, name)!r}")
        for name in ("kh1", "kh2"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.b <= 0:
            raise ValueError(f"b (half-backlash) must be > 0, got {self.b!r}")
        if self.f_m <= 0:
            raise ValueError(f"f_m (mean load) must be > 0, got {self.f_m!r}")
        if not 0 < self.pitch_angle < 90:
            raise ValueError(f"pitch_angle must be in (0, 90) deg, got {self.pitch_angle!r}")
        if not 0 < self.pressure_angle < 45:
            raise ValueError(f"pressure_angle must be in (0, 45) deg, got {self.pressure_angle!r}")
        if self.formulation not in FORMULATIONS:
            raise ValueError(f"formulation must be one of {FORMULATIONS}, got {self.formulation!r}")
        try:
            harmonics = tuple(tuple(h) for h in self.stiffness_harmonics)
        except TypeError:
            raise ValueError("stiffness_harmonics must be a sequence of (order, amplitude, phase) "
                             f"triples, got {self.stiffness_harmonics!r}") from None
        for h in harmonics:
            if len(h) != 3:
                raise ValueError(f"stiffness_harmonics entries must be (order, amplitude, phase), got {h!r}")
            order, amp, phase = h
            if (isinstance(order, bool) or not isinstance(order, numbers.Real)
                    or not math.isfinite(order) or int(order) != order or order < 2):
                raise ValueError(f"stiffness_harmonics order must be an integer >= 2, got {order!r}")
            _check_finite("stiffness_harmonics amplitude", amp)
            _check_finite("stiffness_harmonics phase", phase)
        object.__setattr__(self, "stiffness_harmonics",
                           tuple((int(o), float(a), float(p)) for o, a, p in harmonics))
        if abs(self.alpha) >= 1:
            raise ValueError(f"alpha (mesh stiffness variation) must satisfy |alpha| < 1, so that "
                             f"the mesh stiffness 1 + alpha cos(Omega tau) stays > 0, "
                             f"got {self.alpha!r}")
        k_min = modulation_minimum(1.0, self.stiffness_terms())
        if k_min <= 0:
            raise ValueError(f"stiffness_harmonics must keep the mesh stiffness k(tau) = 1 + "
                             f"alpha cos(Omega tau) + sum alpha_l cos(l Omega tau + phi_l) > 0, "
                             f"got a minimum of {k_min:.6g} with alpha={self.alpha!r}, "
                             f"stiffness_harmonics={self.stiffness_harmonics!r}")

    def replace(self, **overrides):
        """A validated copy with ``overrides`` applied; unknown names raise ValueError."""
        return replace_fields(self, overrides)

    @property
    def geometry(self):
        """The direction coefficients ``(a1, a2, a3, a4, a5)`` of the line of action."""
        return geometry_coefficients(self.pitch_angle, self.pressure_angle, self.formulation)

    def stiffness_terms(self):
        """All harmonics of ``k(tau) - 1`` as ``((order, amplitude, phase), ...)``."""
        terms = ((1, float(self.alpha), float(self.phi_k)),) if self.alpha != 0 else ()
        return terms + tuple(h for h in self.stiffness_harmonics if h[1] != 0)

    def to_dict(self):
        return dataclasses.asdict(self)


def geometry_coefficients(pitch_angle=45.0, pressure_angle=20.0, formulation="seed"):
    """Direction coefficients a1..a5 from the pitch angle delta1 and the
    normal pressure angle alpha_n (degrees).

    .. math::

        a_1 = \\cos\\delta_1 \\sin\\alpha_n,\\quad a_2 = \\cos\\delta_1 \\cos\\alpha_n,\\quad
        a_3 = \\cos\\alpha_n,

        a_4 = \\sin\\alpha_n\\cos\\delta_1 + \\cos\\alpha_n\\sin\\delta_1,\\quad
        a_5 = \\sin\\alpha_n\\sin\\delta_1 - \\cos\\alpha_n\\cos\\delta_1

    In the ``consistent`` formulation ``a2`` is the axial direction cosine
    ``sin(alpha_n) sin(delta1)``, so that ``(a1, a2, a3)`` is a unit vector.
    """
    d1 = math.radians(pitch_angle)
    an = math.radians(pressure_angle)
    a1 = math.cos(d1) * math.sin(an)
    a2 = math.cos(d1) * math.cos(an) if formulation == "seed" else math.sin(an) * math.sin(d1)
    a3 = math.cos(an)
    a4 = math.sin(an) * math.cos(d1) + math.cos(an) * math.sin(d1)
    a5 = math.sin(an) * math.sin(d1) - math.cos(an) * math.cos(d1)
    return a1, a2, a3, a4, a5


# The 7-DOF miter gear of the miter gear papers: the cell-mapping (I/P) study of *Parametric
# Solution Domain Structures for Bifurcation and Non-Meshing Dynamic Characteristics of Miter
# Gear Systems* (section 4, the plane (Omega, alpha) in [1.2, 1.7] x [0.05, 0.55]) and the
# harmonic-balance n/I planes of *Solution Domain Boundary Structure for Dynamic
# Characteristic Analysis of Miter Gear Systems* (Omega in [0.2, 2.5]) use the same numbers.
MITER7 = GearParams()
CPNF = MITER7     # alias: the old preset name "cpnf"
HB = MITER7       # alias: the old preset name "hb"

GEAR_PRESETS = {"miter7": MITER7, "cpnf": MITER7, "hb": MITER7}
