"""Design charts: state maps on a parameter plane (issue 5; seed 000, 3.4; seed 004).

- :func:`state_map` -- the ``I/P`` cell map by CPNF shooting continuation or
  the ``n/I`` plane by harmonic balance, one independent task per row, run
  in-process, on a process pool or on any ``concurrent.futures`` executor
  (a ``dask.distributed`` client), with every finished row stored at once
  and ``resume=True`` computing only the missing rows.
- :class:`StateMap` -- the cells' labels, ``P``, ``I``, NMDC, BMDC, DLC and
  the extremes of ``lam``, with the bifurcation points of every row.
"""
from .options import MAX_CELLS, MapOptions
from .rows import RowTask, compute_row
from .statemap import StateMap, load_map, state_map

__all__ = ["MAX_CELLS", "MapOptions", "RowTask", "StateMap", "compute_row", "load_map",
           "state_map"]
