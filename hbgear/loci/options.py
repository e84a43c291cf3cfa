"""The options of :func:`~hbgear.loci.bifurcation_curve`, its kinds and methods, and
:class:`LocusError`."""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from ..defaults import LOCUS_BOUNDARIES as BOUNDARIES
from ..defaults import LOCUS_EXTREMES as EXTREMES
from ..defaults import LOCUS_KINDS as KINDS
from ..defaults import LOCUS_METHODS as METHODS
from ..errors import HbgearError

# the kinds each method continues (HB: PD through the balance of the doubled period,
# NS through Hill's quadratic eigenproblem)
METHOD_KINDS = {"shooting": KINDS, "hb": KINDS}
# special-point kinds of branches that name a start of each locus kind
START_KINDS = {"fold": ("fold", "sn"), "pd": ("pd",), "ns": ("ns",), "grazing": ("grazing",)}


class LocusError(HbgearError):
    """A bifurcation curve could not be started or continued (``err.result``: the
    :class:`~hbgear.loci.LocusResult`, None when no start was found)."""


def _positive(name, value):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) \
            or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


@dataclass(frozen=True)
class LocusOptions:
    """Options of :func:`~hbgear.loci.bifurcation_curve`.

    Parameters
    ----------
    ds, ds_min, ds_max : float
        Steps of the pseudo-arclength continuation of the extended system, in the
        scaled unknowns (:class:`~hbgear.continuation.ContinuationOptions`).
    max_steps : int
        Accepted steps per continuation leg.
    tol : float
        RMS residual tolerance of the extended system's corrector.
    omega : (float, float) or None
        The plane's Omega range: the curve ends where it leaves it.  None: from half to
        twice the start's Omega.
    window : float
        Half-width, relative to Omega, of the branch computed at the start's second
        parameter to locate the codim-1 point from an ``(Omega, value)`` pair.
    fd_state : float
        Relative step of the directional differences of the Jacobian along the null
        (or eigen) vector (the second derivatives of the defining systems).
    fd_param : float
        Relative step of the forward difference in the second parameter.
    stability : bool
        Multipliers at every point of the curve (shooting: the monodromy's; HB: Hill's).
    max_legs : int
        Continuations from the start: the first runs to the upper end of the range,
        the second to the lower one; a leg that turns back past the start is followed
        by one more leg in the other direction.
    """

    ds: float = 0.02
    ds_min: float = 1e-6
    ds_max: float = 0.05
    max_steps: int = 400
    tol: float = 1e-8
    omega: tuple | None = None
    window: float = 0.08
    fd_state: float = 1e-6
    fd_param: float = 1e-6
    stability: bool = True
    max_legs: int = 4

    def __post_init__(self):
        for name in ("ds", "ds_min", "ds_max", "tol", "window", "fd_state", "fd_param"):
            _positive(name, getattr(self, name))
        if not self.ds_min <= self.ds <= self.ds_max:
            raise ValueError(f"need ds_min <= ds <= ds_max, got {self.ds_min!r}, {self.ds!r}, "
                             f"{self.ds_max!r}")
        for name in ("max_steps", "max_legs"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        if self.omega is not None:
            lo, hi = _pair("omega", self.omega)
            if not 0 < lo < hi:
                raise ValueError(f"omega must be a range 0 < lo < hi, got {self.omega!r}")
            object.__setattr__(self, "omega", (lo, hi))
        if not isinstance(self.stability, bool):
            raise ValueError(f"stability must be a bool, got {self.stability!r}")


def _pair(name, value):
    try:
        lo, hi = value
        lo, hi = float(lo), float(hi)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair of numbers (lo, hi), got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
        raise ValueError(f"{name} must be a finite range lo < hi, got {value!r}")
    return lo, hi
