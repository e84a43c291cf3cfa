"""What a period map returns (:class:`MapValue`), and the name of its default
parameter, the excitation frequency (:data:`OMEGA`)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

OMEGA = "omega"


@dataclass
class MapValue:
    """The period map at one state.

    Attributes
    ----------
    x1 : ndarray, shape (2n,)
        :math:`\\Phi(X_0)`.
    monodromy : ndarray, shape (2n, 2n) or None
    dphi_dp : ndarray, shape (2n,) or None
        :math:`d\\Phi/dp` at fixed :math:`X_0`.
    lam_min, lam_max : float
        Extremes of the observed coordinate (``lam`` for a gear) over ``[0, PT]``.
    exact : bool
        Whether ``x1`` and the extremes have the state integrator's accuracy
        (False: they come from the looser tangent run).
    """

    x1: np.ndarray
    monodromy: np.ndarray | None
    dphi_dp: np.ndarray | None
    lam_min: float
    lam_max: float
    exact: bool = True
