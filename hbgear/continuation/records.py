"""What a continuation returns: the :class:`Branch` and its :class:`SpecialPoint` records."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class SpecialPoint:
    """A special point of a branch.

    Attributes
    ----------
    kind : str
        "fold" and "corner" here; other modules add "pd", "ns", "bp", "grazing".
    p : float
        Parameter at the point.
    index : int
        The point lies on the arc between ``branch[index]`` and ``branch[index + 1]``.
    x : ndarray, shape (n,)
        State at the point.
    bracket : tuple of float
        Parameters of the two neighbouring branch points. A fold is an
        extremum of p, so it brackets the fold in arclength, not in p.
    data : dict
        Extra data: for a fold the ``tangent``, ``dp_ds``, ``located``, and ``corner``
        (True where dp/ds jumps across zero instead of passing through it).
    """

    kind: str
    p: float
    index: int
    x: np.ndarray
    bracket: tuple
    data: dict = field(default_factory=dict)


@dataclass
class Branch:
    """A continued branch, unstable parts included.

    Attributes
    ----------
    x : ndarray, shape (m, n)
    p : ndarray, shape (m,)
    tangent : ndarray, shape (m, n+1)
        Unit tangents in scaled coordinates ``(x / scale, p)``, along the branch.
    nit : ndarray of int, shape (m,)
        Corrector iterations of each point (first point: Newton from x0).
    ds : ndarray, shape (m,)
        Step that led to each point (0 for the first).
    special_points : list of SpecialPoint
    success, status, message
        ``status`` is ``END_OF_RANGE`` or ``LEFT_RANGE`` (success),
        ``STEP_TOO_SMALL``, ``MAX_STEPS`` or ``INITIAL_FAILED``.
    stop_reason : str
        One of ``STOP_REASONS``.
    data : list of dict
        What ``point_hook`` returned at each point ({} without a hook).
    scale : ndarray, shape (n,)
    """

    x: np.ndarray
    p: np.ndarray
    tangent: np.ndarray
    nit: np.ndarray
    ds: np.ndarray
    special_points: list
    success: bool
    status: int
    message: str
    stop_reason: str
    data: list
    scale: np.ndarray

    @property
    def folds(self):
        """The special points of kind "fold"."""
        return [sp for sp in self.special_points if sp.kind == "fold"]
