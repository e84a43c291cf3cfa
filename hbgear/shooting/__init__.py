"""Shooting: periodic orbits, Floquet stability, CPNF continuation, bifurcations
(docs: Theory, shooting; the method of *Parametric Solution Domain Structures for
Bifurcation and Non-Meshing Dynamic Characteristics of Miter Gear Systems*).

- :func:`periodic_orbit` -- Newton on ``G(X0) = X0 - Phi_PT(X0)`` with the monodromy
  from the variational equations; multipliers, stability and the metrics
  (I, NMDC, BMDC, DLC).
- :func:`continue_orbit` -- CPNF continuation along ``Omega`` or any model parameter
  (tangent predictor from the sensitivity equation; natural or pseudo-arclength).
- :mod:`hbgear.shooting.bifurcations` -- SN, PD, NS and grazing points, PD branch switching.
- :func:`lyapunov_exponent` -- the largest Lyapunov exponent, ``QP`` or ``C``.
- :func:`observed_system` -- the closed dynamics of the observed coordinates as a system of
  its own (the gear's 4 of 14 states), for transients and Lyapunov runs.
"""
from .bifurcations import psi_pd, psi_sn, switch_at_pd, unstable_count
from .branch import OrbitBranch
from .cpnf import CPNFOptions, continue_orbit
from .lyapunov import LyapunovOptions, LyapunovResult, lyapunov_exponent
from ..hb.observed import ObservedSystem, observed_system   # (a reduction of the system, used here)
from .orbit import OrbitResult, ShootingError, ShootingOptions, floquet, periodic_orbit
from .periodmap import ParameterFamily, PeriodMap

__all__ = ["CPNFOptions", "LyapunovOptions", "LyapunovResult", "ObservedSystem", "OrbitBranch", "OrbitResult",
           "ParameterFamily",
           "PeriodMap", "ShootingError", "ShootingOptions", "continue_orbit", "floquet",
           "lyapunov_exponent", "observed_system", "periodic_orbit", "psi_pd", "psi_sn", "switch_at_pd",
           "unstable_count"]
