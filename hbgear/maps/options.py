"""Options of :func:`hbgear.maps.state_map` and the validation of its planes.

A map is a plane ``(x, y)`` of two parameters: ``x`` is ``"omega"`` (the
excitation frequency) or a field of the model's parameters, ``y`` another
one.  Each grid is a strictly increasing, finite 1-D array.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..defaults import MAP_DIRECTIONS, MAP_METHOD_ALIASES, MAP_METHODS
from ..defaults import MAX_CELLS as _MAX_CELLS
from ..frc import FRCOptions
from ..shooting import CPNFOptions

OMEGA = "omega"
METHODS = MAP_METHODS
METHOD_ALIASES = MAP_METHOD_ALIASES
DIRECTIONS = MAP_DIRECTIONS
MAX_CELLS = _MAX_CELLS    # larger maps need force=True (a guard against a mistyped grid)
HB_HARMONICS = 9          # AFT harmonics of the HB rows: with fine steps the n/I labels of the
                          # gear presets at H = 9 differ from H = 15 in 2 of 2505 cells (alpha 0
                          # to 0.4, 501 Omega cells; H = 7: more), so the error is the steps'
HB_LOCATE_STABILITY = 2e-3  # Omega to which the HB rows bisect stability and impact-state changes:
                          # under half the 501-cell spacing of [0.2, 2.5] (4.6e-3); cuts the label
                          # differences from a fine H = 15 FRC from 70 to 8 of 5511 cells for
                          # +18 % time (11 rows at the extremes of the four planes)
HB_UNBOUNDED_RATIO = 10.0  # a branch whose |X| passes 10x its start's climbs an asymptote (a
                          # parametric-instability tongue of the full-contact system, alpha = 0.6);
                          # the largest ratio on the four planes' bounded curves is 2.7
HB_MONODROMY_RTOL = 1e-5  # the HB rows' multipliers to about 1e-5 (a stability boundary moves by
                          # ~1e-4 in Omega, a fiftieth of a cell): the same labels as at 1e-8 on
                          # 12 rows of the four planes (6012 cells), 8 % faster
HB_CORRECTOR_TOL = 1e-9   # the HB rows' corrector (hbgear.frc: 1e-12): 10 % faster; 6 of those
                          # 6012 cells differ, each a stability boundary that moved within
                          # HB_LOCATE_STABILITY across a cell centre
HB_FOLD_TOL = 1e-4        # |dp/ds| at which the HB rows' folds count as located (hbgear.frc: 1e-8):
                          # the labels do not read the folds, their Omega is second order in it
                          # (the same to 1e-7 on 6 rows of the alpha plane), 5 % fewer residuals
LYAPUNOV_PERIODS = 1000   # longest run of the QP/C classification (hbgear.shooting.lyapunov):
                          # a bounded tangent then reads below its zero band (2e-3 per tau)
LYAPUNOV_MIN_PERIODS = 200  # shortest run: enough when the label is clear (C or converging P)
CARRY_TRANSIENT = 50      # periods of transient between consecutive non-periodic cells: the
                          # state is already on the neighbouring cell's attractor


def _default_cpnf():
    # switch at PD so the period-doubled successors are followed, as the I/P cell maps do
    return CPNFOptions(switch=True)


def _default_frc():
    # the monodromy stability (0.1 ms per point on the observed system) is cheaper than
    # Hill's at 4 harmonics and more accurate (Hill at 7 harmonics: about 2.5 ms); hbgear.frc
    continuation = dataclasses.replace(FRCOptions().continuation, tol=HB_CORRECTOR_TOL,
                                       fold_tol=HB_FOLD_TOL)
    return FRCOptions(stability="monodromy", locate_stability=HB_LOCATE_STABILITY,
                      unbounded_ratio=HB_UNBOUNDED_RATIO, monodromy_rtol=HB_MONODROMY_RTOL,
                      continuation=continuation)


@dataclass(frozen=True)
class MapOptions:
    """Options of :func:`~hbgear.maps.state_map`.

    Parameters
    ----------
    cpnf : CPNFOptions
        Continuation of the ``shooting`` rows (branch switching at PD on by
        default); its ``shooting`` options serve the cell solves and the
        transient seeds (``transient``, ``pmax``).
    lyapunov_periods, lyapunov_min_periods : int
        Longest and shortest run of the Lyapunov exponent that labels a cell
        ``QP`` or ``C`` (adaptive: :func:`~hbgear.shooting.lyapunov_exponent`).
    carry_transient : int
        Transient periods at a cell that follows a non-periodic one (the full
        ``cpnf.shooting.transient`` after a periodic cell and at a row's start).
    locate : bool
        Locate the special points between cells to ``cpnf.locate_tol`` by a
        short continuation; default: linear interpolation between the cells
        (:mod:`hbgear.maps.cells`).
    harmonics : int
        AFT harmonics of the ``harmonic_balance`` rows.
    frc : FRCOptions
        Options of the ``harmonic_balance`` rows' frequency responses.
    omega : float or None
        The fixed excitation frequency when neither axis is ``"omega"``.
    observed : bool
        Integrate the cells on the observed system (the default)
        (:func:`hbgear.shooting.observed_system`: the gear's 4 observed states
        instead of 14): the transients, Poincare sections and Lyapunov runs of the cells
        with no followed orbit, and, along ``Omega``, the periodic orbits' solves and
        continuation steps, each orbit then completed to the model's state by one period
        of the model (its unobservable part is a linear filter of the observed motion,
        :mod:`hbgear.maps.cells`).  A model without unobservable modes integrates its own
        states either way.  The motion is the same, the orbits and their metrics agree to
        the solves' tolerance, and the exponents' limits are the same, but a run's
        finite-time estimate and its block scatter are not (the full tangent's norm also
        holds the transients of the lightly damped unobservable modes), so the labels of
        cells where the exponent is near the classification's thresholds can differ:
        ``False`` integrates the full model.  About 1.6x faster on the 7-DOF gear's
        ``shooting`` map (BENCHMARKS.md).
    """

    cpnf: CPNFOptions = field(default_factory=_default_cpnf)
    lyapunov_periods: int = LYAPUNOV_PERIODS
    lyapunov_min_periods: int = LYAPUNOV_MIN_PERIODS
    carry_transient: int = CARRY_TRANSIENT
    locate: bool = False
    harmonics: int = HB_HARMONICS
    frc: FRCOptions = field(default_factory=_default_frc)
    omega: float | None = None
    observed: bool = True

    def __post_init__(self):
        if not isinstance(self.cpnf, CPNFOptions):
            raise ValueError(f"cpnf must be a CPNFOptions, got {self.cpnf!r}")
        if not isinstance(self.frc, FRCOptions):
            raise ValueError(f"frc must be an FRCOptions, got {self.frc!r}")
        for name, low in (("lyapunov_periods", 20), ("lyapunov_min_periods", 20),
                          ("carry_transient", 0), ("harmonics", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")
        for name in ("lyapunov_periods", "lyapunov_min_periods"):
            if getattr(self, name) % 20:
                raise ValueError(f"{name} must be a multiple of 20, got {getattr(self, name)!r}")
        if self.lyapunov_min_periods > self.lyapunov_periods:
            raise ValueError(f"lyapunov_min_periods must be <= lyapunov_periods, got "
                             f"{self.lyapunov_min_periods!r} > {self.lyapunov_periods!r}")
        for name in ("locate", "observed"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be a bool, got {getattr(self, name)!r}")
        if self.omega is not None and not (isinstance(self.omega, (int, float)) and
                                           math.isfinite(self.omega) and self.omega > 0):
            raise ValueError(f"omega must be None or finite and > 0, got {self.omega!r}")


def parameter_names(model):
    """The names a plane axis may take: ``"omega"`` and the fields of ``model.params``."""
    params = getattr(model, "params", None)
    if params is None or not dataclasses.is_dataclass(params):
        return (OMEGA,)
    return (OMEGA,) + tuple(f.name for f in dataclasses.fields(params))


def check_axis(arg, value, model):
    """Validate an axis ``(name, grid)``; returns ``(name, ndarray)``."""
    if not (isinstance(value, (tuple, list)) and len(value) == 2 and isinstance(value[0], str)):
        raise ValueError(f"{arg} must be a pair (name, grid), got {value!r}")
    name, grid = value
    names = parameter_names(model)
    if name not in names:
        raise ValueError(f"{arg}: unknown parameter name {name!r}; known: {list(names)}")
    try:
        g = np.array(grid, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{arg} grid must be an array of numbers, got {grid!r}") from None
    if g.ndim != 1:
        raise ValueError(f"{arg} grid must be 1-D, got shape {g.shape}")
    if g.size == 0:
        raise ValueError(f"{arg} grid of {name!r} is empty, got {grid!r}")
    if not np.all(np.isfinite(g)):
        raise ValueError(f"{arg} grid of {name!r} must be finite, got {g.tolist()}")
    d = np.diff(g)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0))
        raise ValueError(f"{arg} grid of {name!r} must be strictly increasing, got "
                         f"{g[i]!r} then {g[i + 1]!r} at index {i}")
    if name == OMEGA and g[0] <= 0:
        raise ValueError(f"{arg} grid of 'omega' must be > 0, got {g[0]!r}")
    g.setflags(write=False)
    return name, g


def method_name(method):
    """The canonical name of a map method: ``"shooting"`` or ``"harmonic_balance"``; the
    aliases ``"cpnf"`` and ``"hb"`` (the names of stored maps before) map onto them."""
    if isinstance(method, str) and method in METHOD_ALIASES:
        return METHOD_ALIASES[method]
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS} (aliases: "
                         f"{sorted(METHOD_ALIASES)}), got {method!r}")
    return method


def check_plane(model, x, y, method, direction, options, force):
    """Validate all the arguments of a map; returns ``(xname, xgrid, yname, ygrid, options)``."""
    method = method_name(method)
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be one of {DIRECTIONS}, got {direction!r}")
    if getattr(model, "params", None) is None or getattr(model, "builder", None) is None:
        raise ValueError(f"model must be a System built from parameters (hbgear.preset), "
                         f"got {model!r}")
    opts = MapOptions() if options is None else options
    if not isinstance(opts, MapOptions):
        raise ValueError(f"options must be a MapOptions, got {options!r}")
    xname, xg = check_axis("x", x, model)
    yname, yg = check_axis("y", y, model)
    if xname == yname:
        raise ValueError(f"x and y must be different parameters, got {xname!r} twice")
    if method == "harmonic_balance" and xname != OMEGA:
        raise ValueError(f"method 'harmonic_balance' needs x = 'omega' (the FRC runs along "
                         f"omega), got {xname!r}")
    if method == "harmonic_balance" and xg.size < 2:
        raise ValueError(f"method 'harmonic_balance' needs at least 2 omega values, got "
                         f"{xg.tolist()}")
    if OMEGA not in (xname, yname) and opts.omega is None:
        raise ValueError("neither axis is 'omega': set MapOptions(omega=...)")
    cells = xg.size * yg.size
    if cells > MAX_CELLS and not force:
        raise ValueError(f"the map has {cells} cells > {MAX_CELLS}: pass force=True to run it")
    if method == "harmonic_balance":    # every row's frequency response, refused up front
        from ..frc.driver import check_frc_memory
        check_frc_memory(model, "aft", opts.harmonics, None, opts.frc.stability)
    return xname, xg, yname, yg, opts
