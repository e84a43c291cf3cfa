"""Options of :func:`hbgear.frc.frequency_response` and the error it raises."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..continuation import ContinuationOptions
from ..defaults import FRC_METHODS
from ..errors import FRCError  # noqa: F401  (defined with the package's other errors)
from ..model.params import check_omega
from ..solve import SolverOptions

GRAZING_BAND = 0.02     # relative distance of lam_min/lam_max to +-b within which steps shrink
GRAZING_FACTOR = 0.35   # step factor inside the band (the DF is only C1 at grazing)
LARGE_RATIO = 3.0       # with unbounded_ratio: above 3x the start's |X| the step cap grows with
                        # |X| (ContinuationOptions.large_norm); the bounded curves of the hb
                        # planes stay below 2.7x
MONODROMY_RTOL = 1e-8    # the monodromy of stability="monodromy" (from the HB state, itself off
                         # the true orbit by the truncation): multipliers to ~1e-8 (BENCHMARKS.md,
                         # shooting), as ShootingOptions.jacobian_rtol
METHODS = FRC_METHODS
STABILITY_METHODS = ("hill", "monodromy", True, False, None)
CORRECTOR_TOL = 1e-12   # RMS residual of the corrector: near a resonance (|A^-1| ~ 1/(2 zeta))
                        # 1e-9 left points 2e-8 off the exact linear FRF
HILL_HARMONICS = 7      # truncation of Hill's matrix (see FRCOptions.hill_harmonics): on the
                        # 7-DOF gear its multipliers differ from the full H = 15 by < 3e-4
                        # (4 harmonics: 1.7e-3 on the middle branch); the reduced problem is
                        # 60-dimensional instead of 124 (about 2 ms per point instead of 7)


@dataclass(frozen=True)
class FRCOptions:
    r"""Options of :func:`frequency_response`.

    Parameters
    ----------
    continuation : ContinuationOptions
        Step control of the pseudo-arclength continuation.
    solver : SolverOptions
        The Broyden solver of the first point.
    stability : {"hill", "monodromy", False}
        Multipliers at every point: Hill's method on the linearisation about the HB
        solution (``True`` means ``"hill"``; :mod:`hbgear.hb.reduction` makes it about
        2.5 ms per point on the 7-DOF gear), or the monodromy matrix of one period
        integrated from the HB state by the time integrator (on the gear's observed
        system, :func:`hbgear.shooting.observed_system`: about 0.1 ms per point at
        ``monodromy_rtol=1e-5``; for models the integrator cannot run, Hill is used),
        or none.  Both handle
        tooth friction (Hill through the friction couplings of
        :func:`hbgear.hb.reduction.coupling_pairs`).
    both_ends : bool
        Continue from both ends of the range and merge.
    grazing_band : float
        Steps shrink when ``lam_min`` or ``lam_max`` is within this fraction of
        ``b`` from a boundary.
    hill_harmonics : int or None
        Harmonics of Hill's matrix (None: all of the solution's).  The central
        exponents converge fast: at 7 harmonics the 7-DOF gear's multipliers
        agree with the time-domain monodromy to 3e-4.
    unbounded_ratio : float or None
        Stop a branch (reason "unbounded") where :math:`\|X\|_\infty` exceeds this
        multiple of its first point's: a branch that grows without bound towards an
        asymptote (a forced response at the edge of a parametric-instability tongue
        of the full-contact linear system, where the dead zone no longer matters).
        The Omega interval the curve then leaves uncovered is
        :attr:`FRCResult.unresolved`.  None: no bound.
    locate_stability : float or None
        Bisect the branch between consecutive points whose stability or impact state
        differ until they are at most this far apart in Omega (new points are corrected
        on the branch, with their multipliers), so that :meth:`FRCResult.state_at` places
        the change within it.  None: no refinement.
    monodromy_rtol : float
        Relative tolerance of the integration of ``stability="monodromy"`` (its
        absolute tolerance is 1e-2 of it); the multipliers are about this accurate.
    """

    continuation: ContinuationOptions = field(default_factory=lambda: ContinuationOptions(
        ds=0.02, ds_min=1e-7, ds_max=0.08, max_steps=4000, tol=CORRECTOR_TOL))
    solver: SolverOptions = field(default_factory=lambda: SolverOptions(tol=1e-10, max_iter=60))
    stability: object = "hill"
    both_ends: bool = True
    grazing_band: float = GRAZING_BAND
    hill_harmonics: int | None = HILL_HARMONICS
    unbounded_ratio: float | None = None
    locate_stability: float | None = None
    monodromy_rtol: float = MONODROMY_RTOL

    def __post_init__(self):
        if self.stability not in STABILITY_METHODS:
            raise ValueError(f"stability must be one of {STABILITY_METHODS}, got {self.stability!r}")
        if self.hill_harmonics is not None and (isinstance(self.hill_harmonics, bool)
                                                or int(self.hill_harmonics) != self.hill_harmonics
                                                or self.hill_harmonics < 1):
            raise ValueError(f"hill_harmonics must be an integer >= 1 or None, got {self.hill_harmonics!r}")
        if not isinstance(self.continuation, ContinuationOptions):
            raise ValueError(f"continuation must be a ContinuationOptions, got {self.continuation!r}")
        if not isinstance(self.solver, SolverOptions):
            raise ValueError(f"solver must be a SolverOptions, got {self.solver!r}")
        if self.unbounded_ratio is not None and not (
                isinstance(self.unbounded_ratio, (int, float)) and not isinstance(self.unbounded_ratio, bool)
                and math.isfinite(self.unbounded_ratio) and self.unbounded_ratio > 1):
            raise ValueError(f"unbounded_ratio must be None or a finite number > 1, "
                             f"got {self.unbounded_ratio!r}")
        if self.locate_stability is not None and not (
                isinstance(self.locate_stability, (int, float)) and not isinstance(self.locate_stability, bool)
                and math.isfinite(self.locate_stability) and self.locate_stability > 0):
            raise ValueError(f"locate_stability must be None or a finite number > 0, "
                             f"got {self.locate_stability!r}")
        if not (math.isfinite(self.grazing_band) and self.grazing_band >= 0):
            raise ValueError(f"grazing_band must be finite and >= 0, got {self.grazing_band!r}")
        if not (isinstance(self.monodromy_rtol, (int, float)) and not isinstance(self.monodromy_rtol, bool)
                and 1e-14 <= self.monodromy_rtol <= 1e-3):
            raise ValueError(f"monodromy_rtol must be a number in [1e-14, 1e-3], got {self.monodromy_rtol!r}")


def _check_range(omega):
    try:
        lo, hi = (float(v) for v in omega)
    except (TypeError, ValueError):
        raise ValueError(f"omega must be a pair (lo, hi), got {omega!r}") from None
    check_omega(lo, "omega lo")
    check_omega(hi, "omega hi")
    if not hi > lo:
        raise ValueError(f"omega range must have lo < hi, got ({lo}, {hi})")
    return lo, hi
