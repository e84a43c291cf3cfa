"""Models: parameters, the sympy derivation of the 7-DOF gear, and the generic system type."""
from __future__ import annotations

from .design import SEED003, GearPairDesign, Geometry
from .gear import LAM, gear_system, static_transmission_error
from .params import CPNF, HB, GearParams, check_omega, geometry_coefficients
from .seed003 import seed003_system
from .system import ELEMENT_KINDS, Element, Friction, Harmonic, MeshInfo, Modulation, System
from .testbeds import (DuffingParams, MathieuParams, Spur1DofParams, duffing, mathieu,
                       spur1dof)

PRESETS = {
    "cpnf": (gear_system, CPNF),
    "hb": (gear_system, HB),
    "spur1dof": (spur1dof, Spur1DofParams()),
    "duffing": (duffing, DuffingParams()),
    "mathieu": (mathieu, MathieuParams()),
    "seed003": (seed003_system, SEED003),
}


def preset_params(name):
    """The parameter set of preset ``name``."""
    if name not in PRESETS:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {name!r}")
    return PRESETS[name][1]


def preset(name="cpnf", **overrides) -> System:
    """The model of preset ``name`` (``cpnf``, ``hb``, ``spur1dof``, ``duffing``,
    ``mathieu``, ``seed003``) with parameter ``overrides`` applied and validated.
    ``seed003`` takes the dimensional fields of :class:`GearPairDesign`."""
    builder, params = PRESETS.get(name, (None, None))
    if builder is None:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {name!r}")
    return builder(params.replace(**overrides))


__all__ = ["CPNF", "ELEMENT_KINDS", "HB", "LAM", "PRESETS", "SEED003", "DuffingParams", "Element", "Friction",
           "GearPairDesign", "GearParams", "Geometry", "Harmonic",
           "MathieuParams", "MeshInfo", "Modulation", "Spur1DofParams", "System", "check_omega",
           "duffing", "gear_system", "geometry_coefficients", "mathieu", "preset", "preset_params",
           "seed003_system", "spur1dof", "static_transmission_error"]
