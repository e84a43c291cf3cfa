"""Models: parameters, the sympy derivation of the 7-DOF gear, and the generic system type."""
from __future__ import annotations

from .gear import LAM, gear_system, static_transmission_error
from .params import CPNF, HB, GearParams, check_omega, geometry_coefficients
from .system import Element, Harmonic, MeshInfo, Modulation, System
from .testbeds import (DuffingParams, MathieuParams, Spur1DofParams, duffing, mathieu,
                       spur1dof)

PRESETS = {
    "cpnf": (gear_system, CPNF),
    "hb": (gear_system, HB),
    "spur1dof": (spur1dof, Spur1DofParams()),
    "duffing": (duffing, DuffingParams()),
    "mathieu": (mathieu, MathieuParams()),
}


def preset_params(name):
    """The parameter set of preset ``name``."""
    if name not in PRESETS:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {name!r}")
    return PRESETS[name][1]


def preset(name="cpnf", **overrides) -> System:
    """The model of preset ``name`` (``cpnf``, ``hb``, ``spur1dof``, ``duffing``,
    ``mathieu``) with parameter ``overrides`` applied and validated."""
    builder, params = PRESETS.get(name, (None, None))
    if builder is None:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {name!r}")
    return builder(params.replace(**overrides))


__all__ = ["CPNF", "HB", "LAM", "PRESETS", "DuffingParams", "Element", "GearParams", "Harmonic",
           "MathieuParams", "MeshInfo", "Modulation", "Spur1DofParams", "System", "check_omega",
           "duffing", "gear_system", "geometry_coefficients", "mathieu", "preset", "preset_params",
           "spur1dof", "static_transmission_error"]
