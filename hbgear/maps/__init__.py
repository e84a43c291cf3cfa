"""Design charts: state maps on a parameter plane (docs: Theory, maps and metrics).

The ``I/P`` maps (``method="shooting"``) are those of *Parametric Solution Domain
Structures for Bifurcation and Non-Meshing Dynamic Characteristics of Miter Gear
Systems* (section 3.4), the ``n/I`` planes (``method="harmonic_balance"``) those of
*Solution Domain Boundary Structure for Dynamic Characteristic Analysis of Miter Gear
Systems*. The old method names ``"cpnf"`` and ``"hb"`` are aliases.

- :func:`state_map` -- the ``I/P`` cell map by CPNF shooting continuation or
  the ``n/I`` plane by harmonic balance, one independent task per row, run
  in-process, on a process pool or on any ``concurrent.futures`` executor
  (a ``dask.distributed`` client), with every finished row stored at once
  and ``resume=True`` computing only the missing rows.
- :class:`StateMap` -- the cells' labels, ``P``, ``I``, NMDC, BMDC, DLC and
  the extremes of ``lam``, with the bifurcation points of every row.
"""
from .options import MAX_CELLS, METHOD_ALIASES, METHODS, MapOptions, method_name
from .rows import RowTask, compute_row
from .statemap import StateMap, load_map, state_map

__all__ = ["MAX_CELLS", "METHODS", "METHOD_ALIASES", "MapOptions", "RowTask", "StateMap",
           "compute_row", "load_map", "method_name", "state_map"]
