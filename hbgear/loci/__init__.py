"""Bifurcation loci: two-parameter continuation of codimension-1 points of periodic
orbits (docs: Bifurcation loci).

:func:`bifurcation_curve` follows a fold, period doubling, Neimark-Sacker or grazing
point in the plane ``(Omega, p)`` of the excitation frequency and a model parameter,
by shooting or by harmonic balance.  The package reads in the order of the computation:

- :mod:`~hbgear.loci.options`: :class:`LocusOptions`, the kinds, :class:`LocusError`;
- :mod:`~hbgear.loci.equations`: the orbit equations at any parameter value;
- :mod:`~hbgear.loci.systems`: the defining systems (extended residuals), and
  :mod:`~hbgear.loci.hbsystems` those of HB period doubling and Neimark-Sacker;
- :mod:`~hbgear.loci.locate`: the start on a branch;
- :mod:`~hbgear.loci.curve`: the continuation;
- :mod:`~hbgear.loci.codim2`: stability, codimension-2 points, :class:`LocusResult`.
"""
from .curve import bifurcation_curve
from .options import BOUNDARIES, EXTREMES, KINDS, METHOD_KINDS, METHODS, LocusError, LocusOptions
from .result import LocusResult

__all__ = ["BOUNDARIES", "EXTREMES", "KINDS", "METHODS", "METHOD_KINDS", "LocusError", "LocusOptions", "LocusResult",
           "bifurcation_curve"]
