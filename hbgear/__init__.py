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
load) -> :mod:`hbgear.plots`.
"""
__version__ = "0.1.0"

from .errors import HbgearError  # noqa: E402
from .model import (DuffingParams, GearParams, MathieuParams, Spur1DofParams, System,  # noqa: E402
                    gear_system, preset)
from .timedomain import phase_portrait, simulate, sweep  # noqa: E402
from .frc import FRCOptions, FRCResult, frequency_response  # noqa: E402
from .shooting import continue_orbit, lyapunov_exponent, periodic_orbit  # noqa: E402
from .maps import MapOptions, StateMap, load_map, state_map  # noqa: E402

__all__ = ["DuffingParams", "FRCOptions", "FRCResult", "GearParams", "HbgearError", "MathieuParams",
           "Spur1DofParams", "System", "__version__", "frequency_response", "gear_system",
           "MapOptions", "StateMap", "continue_orbit", "load_map", "lyapunov_exponent",
           "periodic_orbit", "phase_portrait", "preset", "simulate", "state_map", "sweep"]
