"""hbgear: nonlinear dynamics of gear pairs with backlash and time-varying mesh stiffness.

The pipeline reads as the package does: :mod:`hbgear.model` (parameters, the
sympy derivation of the 7-DOF miter gear, the generic system type) ->
:mod:`hbgear.hb` (describing function, AFT harmonic balance, Hill) ->
:mod:`hbgear.solve` and :mod:`hbgear.continuation` -> :func:`hbgear.frequency_response` ->
:mod:`hbgear.shooting` (periodic orbits, Floquet multipliers, CPNF continuation,
bifurcations, Lyapunov exponents) -> :mod:`hbgear.maps` (I/P and n/I cell maps,
row by row, resumable) ->
:mod:`hbgear.timedomain` (time integration with exact switching, brute-force
sweeps) -> :mod:`hbgear.metrics` (impact state, duty coefficients, dynamic
load) -> :mod:`hbgear.plots`, and :mod:`hbgear.report` (the design-chart explorer: one
offline HTML page of a map, an FRC or a sweep).

The public names load on first access (PEP 562), so ``import hbgear`` costs little
and a command that needs only the model never imports the engines.
"""
from __future__ import annotations

import importlib
TYPE_CHECKING = False   # typing.TYPE_CHECKING, without importing typing (a cold start)

__version__ = "0.1.0"

# where each public name lives: it is imported from there on first access
_LAZY = {
    "HbgearError": "hbgear.errors",
    "DuffingParams": "hbgear.model", "GearParams": "hbgear.model",
    "MathieuParams": "hbgear.model", "Spur1DofParams": "hbgear.model",
    "System": "hbgear.model", "gear_system": "hbgear.model", "preset": "hbgear.model",
    "phase_portrait": "hbgear.timedomain", "simulate": "hbgear.timedomain",
    "sweep": "hbgear.timedomain",
    "FRCOptions": "hbgear.frc", "FRCResult": "hbgear.frc", "frequency_response": "hbgear.frc",
    "continue_orbit": "hbgear.shooting", "lyapunov_exponent": "hbgear.shooting",
    "periodic_orbit": "hbgear.shooting",
    "MapOptions": "hbgear.maps", "StateMap": "hbgear.maps", "load_map": "hbgear.maps",
    "state_map": "hbgear.maps",
    "LocusOptions": "hbgear.loci", "LocusResult": "hbgear.loci",
    "bifurcation_curve": "hbgear.loci",
    "write_report": "hbgear.report",
}

# the subpackages and modules, also imported on first access (``hbgear.model.preset``
# after a bare ``import hbgear``, as when the package imported them all)
_SUBMODULES = ("cli", "continuation", "defaults", "errors", "frc", "hb", "loci", "maps", "metrics",
               "model", "plots", "report", "shooting", "solve", "timedomain")

if TYPE_CHECKING:   # the same names, imported eagerly, for type checkers and tests/test_layers.py
    from .errors import HbgearError
    from .frc import FRCOptions, FRCResult, frequency_response
    from .loci import LocusOptions, LocusResult, bifurcation_curve
    from .maps import MapOptions, StateMap, load_map, state_map
    from .model import (DuffingParams, GearParams, MathieuParams, Spur1DofParams, System,
                        gear_system, preset)
    from .report import write_report
    from .shooting import continue_orbit, lyapunov_exponent, periodic_orbit
    from .timedomain import phase_portrait, simulate, sweep


def __getattr__(name):
    """Import the public name or submodule ``name`` on first access (PEP 562)."""
    if name in _SUBMODULES:
        return importlib.import_module(f"hbgear.{name}")
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'hbgear' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__all__ = ["DuffingParams", "FRCOptions", "FRCResult", "GearParams", "HbgearError", "MathieuParams",
           "Spur1DofParams", "System", "__version__", "frequency_response", "gear_system",
           "LocusOptions", "LocusResult", "MapOptions", "StateMap", "bifurcation_curve",
           "continue_orbit", "load_map", "lyapunov_exponent", "periodic_orbit", "phase_portrait",
           "preset", "simulate", "state_map", "sweep", "write_report"]
