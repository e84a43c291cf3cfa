"""Models: parameters, the sympy derivation of the 7-DOF gear, and the generic system type."""
from __future__ import annotations

import importlib
from collections.abc import Mapping

from .gear import LAM, gear_system, static_transmission_error
from .params import CPNF, HB, MITER7, GearParams, check_omega, geometry_coefficients
from .system import ELEMENT_KINDS, Element, Friction, Harmonic, MeshInfo, Modulation, System

# the other models' modules load on first use (PEP 562): a gear preset needs none of them
_LAZY = {"Clearance": "builder", "Mesh": "builder", "build": "builder",
         "bevel_system": "bevel", "seed003_system": "bevel",
         "BEVEL_DIMENSIONAL": "design", "SEED003": "design", "GearPairDesign": "design",
         "Geometry": "design", "IdlerParams": "idler", "idler": "idler",
         "DuffingParams": "testbeds", "MathieuParams": "testbeds", "Spur1DofParams": "testbeds",
         "duffing": "testbeds", "mathieu": "testbeds", "spur1dof": "testbeds"}


def __getattr__(name):
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


class _Presets(Mapping):
    """``{name: (builder, default parameters)}``, each entry's module imported on first use."""

    def __init__(self, entries):
        self._entries = dict(entries)           # name -> (builder name, parameters name)
        self._resolved = {}

    def __getitem__(self, name):
        if name not in self._resolved:
            builder, params = self._entries[name]
            value = globals()[params] if params in globals() else __getattr__(params)
            self._resolved[name] = (__getattr__(builder) if builder in _LAZY else globals()[builder],
                                    value() if isinstance(value, type) else value)
        return self._resolved[name]

    def __iter__(self):
        return iter(self._entries)

    def __len__(self):
        return len(self._entries)


PRESET_ALIASES = {"cpnf": "miter7", "hb": "miter7", "seed003": "bevel_dimensional"}
_PRESET_ENTRIES = {
    "miter7": ("gear_system", "MITER7"),
    "spur1dof": ("spur1dof", "Spur1DofParams"),
    "duffing": ("duffing", "DuffingParams"),
    "mathieu": ("mathieu", "MathieuParams"),
    "bevel_dimensional": ("bevel_system", "BEVEL_DIMENSIONAL"),
    "idler": ("idler", "IdlerParams"),
}
_PRESET_ENTRIES.update({old: _PRESET_ENTRIES[new] for old, new in PRESET_ALIASES.items()})
PRESETS = _Presets(_PRESET_ENTRIES)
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
