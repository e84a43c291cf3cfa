"""The design-chart explorer: one self-contained HTML page of a map, an FRC or a sweep.

:func:`write_report` writes a page that holds its own script, style and data
and loads nothing, so it opens offline in any browser and can be shared as one
file (docs: The design-chart explorer).

- a map store: the label map and the NMDC, BMDC and DLC maps with the
  bifurcation points (and the continued bifurcation curves a map may hold),
  a hover readout, and for a selected cell its orbit ``lam(tau)`` with the
  contact intervals, its phase portrait with the Poincaré points, its Floquet
  multipliers and the slices through it along both axes;
- an FRC file: every DOF's amplitude and the extremes of ``lam``, stable solid
  and unstable dashed, the special points, and a point's time history rebuilt
  from its harmonics in the page;
- a sweep file: the brute-force bifurcation diagram and its metrics.
"""
from .mapdata import DEFAULT_ORBITS, ORBIT_SAMPLES
from .page import ReportResult, write_report

__all__ = ["DEFAULT_ORBITS", "ORBIT_SAMPLES", "ReportResult", "write_report"]
