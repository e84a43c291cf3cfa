"""Harmonic balance: the Fourier basis, multi-harmonic AFT, the describing function, Hill.

Every residual here has the form ``problem.residual(X, omega) -> (R, dR/dX, dR/dOmega)``
with analytic derivatives, for any :class:`~hbgear.model.system.System`.  The unknown
``X`` is harmonic-major: ``X.reshape(2H+1, n)[j]`` holds coefficient ``j`` of every DOF,
in the order ``[q0, qc1, qs1, ..., qcH, qsH]`` (:mod:`hbgear.hb.fourier`).

- :class:`Fourier` -- DFT matrices and the harmonic derivative operator.
- :class:`HBProblem` -- multi-harmonic balance with alternating frequency-time, ``H``
  harmonics of ``Omega / nu``, optional exact condensation onto the nonlinear DOFs.
- :class:`DFProblem` -- describing-function HB (mean + first harmonic), closed-form dead zone.
- :func:`hill` -- Floquet multipliers by Hill's method, with the dead-zone blocks of its
  matrix built from located contact arcs (:mod:`hbgear.hb.contact`).
- :mod:`hbgear.hb.reduction` -- the controllable and observable splits of the linearisations;
  :mod:`hbgear.hb.observed` -- the closed dynamics of the observed coordinates as a system of
  its own (re-exported by :mod:`hbgear.shooting`).
"""
from __future__ import annotations

from .aft import HBOptions, HBProblem
from .describing import DFProblem, deadzone_df
from .fourier import Fourier, default_samples, min_samples
from .hill import HillResult, hill, hill_matrices

__all__ = ["DFProblem", "Fourier", "HBOptions", "HBProblem", "HillResult", "deadzone_df",
           "default_samples", "hill", "hill_matrices", "min_samples"]
