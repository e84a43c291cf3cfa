"""Models: parameters, the sympy derivation of the 7-DOF gear, and the generic system type."""
from __future__ import annotations

from .builder import Clearance, Mesh, build
from .bevel import bevel_system, seed003_system
from .design import BEVEL_DIMENSIONAL, SEED003, GearPairDesign, Geometry
from .gear import LAM, gear_system, static_transmission_error
from .idler import IdlerParams, idler
from .params import CPNF, HB, MITER7, GearParams, check_omega, geometry_coefficients
from .system import ELEMENT_KINDS, Element, Friction, Harmonic, MeshInfo, Modulation, System
from .testbeds import (DuffingParams, MathieuParams, Spur1DofParams, duffing, mathieu,
                       spur1dof)

PRESETS = {
    "miter7": (gear_system, MITER7),
    "spur1dof": (spur1dof, Spur1DofParams()),
    "duffing": (duffing, DuffingParams()),
    "mathieu": (mathieu, MathieuParams()),
    "bevel_dimensional": (bevel_system, BEVEL_DIMENSIONAL),
    "idler": (idler, IdlerParams()),
}
# old names, kept: each gives the same builder and the same parameters as its target
PRESET_ALIASES = {"cpnf": "miter7", "hb": "miter7", "seed003": "bevel_dimensional"}
PRESETS.update({old: PRESETS[new] for old, new in PRESET_ALIASES.items()})
DEFAULT_PRESET = "miter7"


def preset_name(name):
    """The canonical name of preset ``name`` (an alias is mapped to its target)."""
    if name not in PRESETS:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {name!r}")
    return PRESET_ALIASES.get(name, name)


def preset_params(name):
    """The parameter set of preset ``name`` (a name or an alias)."""
    return PRESETS[preset_name(name)][1]


def preset(name=DEFAULT_PRESET, **overrides) -> System:
    """The model of preset ``name`` with parameter ``overrides`` applied and validated.

    Names (aliases in brackets):

    - ``miter7`` (``cpnf``, ``hb``): the dimensionless 7-DOF miter gear pair,
      :class:`GearParams` defaults;
    - ``bevel_dimensional`` (``seed003``): the straight bevel pair built from its
      physical data by :class:`GearPairDesign`, with tooth friction and bearing
      clearance; takes the dimensional fields of :class:`GearPairDesign`;
    - ``spur1dof``, ``duffing``, ``mathieu``: the one-DOF test beds;
    - ``idler``: the pinion-idler-gear train, two meshes in series
      (:mod:`hbgear.model.idler`, built through :func:`build`).

    An alias builds exactly the system of its target."""
    builder, params = PRESETS[preset_name(name)]
    return builder(params.replace(**overrides))


__all__ = ["BEVEL_DIMENSIONAL", "Clearance", "Mesh", "build", "CPNF", "DEFAULT_PRESET", "HB", "LAM", "MITER7", "PRESETS",
           "PRESET_ALIASES", "SEED003", "DuffingParams", "ELEMENT_KINDS", "Element", "Friction",
           "GearPairDesign", "GearParams", "Geometry", "Harmonic", "IdlerParams", "idler",
           "MathieuParams", "MeshInfo", "Modulation", "Spur1DofParams", "System", "bevel_system",
           "check_omega", "duffing", "gear_system", "geometry_coefficients", "mathieu", "preset",
           "preset_name", "preset_params", "seed003_system", "spur1dof",
           "static_transmission_error"]
