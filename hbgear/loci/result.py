"""What :func:`~hbgear.loci.bifurcation_curve` returns: :class:`LocusResult`."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def _num(v):
    v = float(v)
    return v if np.isfinite(v) else None


@dataclass(frozen=True)
class LocusResult:
    """A curve of codimension-1 points in the plane ``(Omega, param)``.

    Attributes
    ----------
    kind : {"fold", "pd", "ns", "grazing"}
    method : {"shooting", "hb"}
    param : str
        The second parameter.
    omega, value : ndarray, shape (m,)
        The curve, in curve order (increasing ``value`` at the start).
    state : ndarray, shape (m, n)
        The orbit's state at phase 0 (shooting) or its harmonics (HB, condensed onto
        ``lam`` for the gear) at each point.
    extra : ndarray, shape (m, k)
        The further unknowns: the grazing phase :math:`\\varphi = \\Omega t_g` (k = 1),
        the Neimark-Sacker angle :math:`\\theta` (k = 1); empty otherwise.
    multipliers : ndarray of complex, shape (m, r)
        Floquet multipliers along the curve (shooting: of the monodromy; HB: Hill's);
        NaN where not computed.
    stable : ndarray of bool, shape (m,)
        All multipliers inside the unit circle except the critical one(s) of the locus.
    lam_min, lam_max : ndarray, shape (m,)
        Extremes of ``lam`` over the orbit (NaN without a mesh).
    special_points : list of SpecialPoint
        The codimension-2 points met (``p`` is the second parameter, ``data["omega"]``
        Omega): ``"cusp"`` (the fold's quadratic coefficient changes sign: two fold
        curves meet), ``"grazing"`` (a fold, PD or NS curve meets a grazing curve),
        ``"fold"``, ``"pd"`` (a grazing curve meets one), ``"turn"`` (the curve's
        extreme in the second parameter), ``"end"`` (``data["reason"]``: the curve
        left the plane, or the branch stops existing).
    success, status, message
        ``success`` when both ends of the curve are ends of the plane (its range in the
        second parameter, or its Omega range) or turning points back into it.
    nfev : int
        Evaluations of the orbit equations (each a period map or an HB residual).
    seconds : float
    level : float or None
        For grazing: the boundary (``+b`` or ``-b``) and ``extreme`` its name.
    period : int
        ``P`` of the orbits (shooting: the start's minimal period; HB: the sub-harmonic
        index).
    """

    kind: str
    method: str
    param: str
    omega: np.ndarray
    value: np.ndarray
    state: np.ndarray
    extra: np.ndarray
    multipliers: np.ndarray
    stable: np.ndarray
    lam_min: np.ndarray
    lam_max: np.ndarray
    special_points: list = field(default_factory=list)
    success: bool = True
    status: int = 0
    message: str = ""
    nfev: int = 0
    seconds: float = 0.0
    level: float | None = None
    extreme: str | None = None
    period: int = 1

    def __len__(self):
        return int(self.omega.size)

    def points(self):
        """The points as dicts ``{"omega", param, "lam_min", "lam_max", "stable"}``."""
        return [{"omega": float(w), self.param: float(v), "lam_min": _num(a), "lam_max": _num(b),
                 "stable": bool(s)}
                for w, v, a, b, s in zip(self.omega, self.value, self.lam_min, self.lam_max,
                                         self.stable)]

    def special_point_dicts(self):
        out = []
        for sp in self.special_points:
            d = {"kind": sp.kind, "omega": _num(sp.data.get("omega", np.nan)), self.param: _num(sp.p),
                 "index": int(sp.index)}
            for k, v in sp.data.items():
                if k != "omega" and isinstance(v, (str, bool, int, float, np.floating)):
                    d[k] = v if isinstance(v, (str, bool)) else _num(v)
            out.append(d)
        return out

    def to_dict(self):
        """The JSON form: ``{"kind", "method", "param", "points", "special_points",
        "success", "status", "message", "nfev", "seconds"}``."""
        return {"kind": self.kind, "method": self.method, "param": self.param,
                "period": int(self.period),
                "points": self.points(), "special_points": self.special_point_dicts(),
                "success": bool(self.success), "status": int(self.status),
                "message": self.message, "nfev": int(self.nfev),
                "seconds": float(self.seconds)}

    def plot(self, ax=None, **kwargs):
        """Draw the curve in the plane (:func:`hbgear.plots.plot_curves`)."""
        from ..plots import plot_curves
        return plot_curves([self], ax=ax, **kwargs)
