"""Frequency-response curves by harmonic balance and pseudo-arclength continuation.

:func:`frequency_response` is the entry point.  The package reads in the order of
the computation:

- :mod:`~hbgear.frc.options`: :class:`FRCOptions` and :class:`FRCError`;
- :mod:`~hbgear.frc.driver`: the HB problem, the first point, the continuations from
  both ends of the range and the seeding of the gaps between them;
- :mod:`~hbgear.frc.branches`: merging the continuations, the uncovered intervals;
- :mod:`~hbgear.frc.points`: stability (Hill or monodromy) at every point, the
  bisection of its changes, the special points, the assembled result;
- :mod:`~hbgear.frc.result`: :class:`FRCResult`, its file format and its ``n/I`` states;
- :mod:`~hbgear.frc.verify`: the cross-check of the points by shooting.
"""
from .driver import frequency_response, make_problem
from .options import METHODS, MONODROMY_RTOL, FRCError, FRCOptions
from .result import FRCResult

__all__ = ["FRCError", "FRCOptions", "FRCResult", "METHODS", "MONODROMY_RTOL",
           "frequency_response", "make_problem"]
