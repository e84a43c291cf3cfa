"""Plots of hbgear's results: bifurcation diagrams and phase portraits of brute-force
sweeps, frequency-response curves, and state maps (label maps, metric maps, slices,
design charts).

The figures draw arrays and result objects by their attributes and import no engine,
so every result's ``.plot()`` can call them.  The package holds

- ``hbgear.plots._common``: the lazy import of matplotlib, the shared colours and
  styles, :func:`save`;
- :mod:`hbgear.plots.timedomain`: :func:`bifurcation_diagram`, :func:`phase_portrait`;
- :mod:`hbgear.plots.curves`: :func:`frc`;
- :mod:`hbgear.plots.maps`: :func:`label_map`, :func:`metric_map`, :func:`map_slice`,
  :func:`chart`, :func:`label_colors`, :func:`plot_curves` (bifurcation curves);

and every public name is importable from ``hbgear.plots``.

This is the only package of hbgear that imports matplotlib, and it does so only
when a figure is drawn (``_pyplot`` and the imports inside the functions), so
``import hbgear.plots`` and the command line's start-up load none of it, and the
core runs without it.  When no backend was chosen and there is no display, the
non-interactive "Agg" backend is selected on that first import.

Artists carry a ``gid`` naming what they show (``"poincare"``, ``"lam_min"``,
``"lam_max"``, ``"backlash"``, ``"trajectory"``), so tests and users can find them.
"""
# every constant is importable from here too; __all__ names the documented public API
from ._common import (BACKLASH_STYLE, DPI, FIGSIZE, IMPACT_COLORS,  # noqa: F401
                      IMPACT_LABELS, SPECIAL_MARKERS, save)
from .curves import frc
from .maps import (AXIS_NAMES, CURVE_STYLES, MAP_BAD_COLOR, MAP_CMAP, MAP_FIELDS,  # noqa: F401
                   MAP_FIXED_COLORS, SLICE_STYLES, chart, label_colors, label_map, map_slice,
                   metric_map, plot_curves)
from .timedomain import (DEFAULT_MARKER, DIRECTION_MARKERS, EXTREME_STYLES,  # noqa: F401
                         POINT_SIZE, SECTION_DENSE, SECTION_SIZE, SECTION_SIZE_DENSE,
                         bifurcation_diagram, phase_portrait)

__all__ = ["DIRECTION_MARKERS", "IMPACT_COLORS", "IMPACT_LABELS", "bifurcation_diagram", "frc",
           "phase_portrait", "save",
           "MAP_FIELDS", "MAP_FIXED_COLORS", "chart", "label_colors", "label_map", "map_slice", "metric_map",
           "plot_curves"]
