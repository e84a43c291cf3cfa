"""The cross-check of a frequency-response curve by shooting
(:func:`hbgear.frc.frequency_response` with ``verify="shooting"``): every checked point
is solved again as a periodic orbit of the time-domain flow, from the HB state."""
from __future__ import annotations

import numpy as np

from ..shooting import periodic_orbit
from .points import _state_at_zero


def verify_by_shooting(model, result, every=1):
    """Re-solve points of an FRC by shooting from the HB state; the disagreement.

    Returns
    -------
    dict
        ``index``, ``omega``, ``converged``, ``stable_hb``, ``stable_shooting``,
        ``d_lam_min``, ``d_lam_max`` (HB minus shooting), ``max_abs_mu_hb``,
        ``max_abs_mu_shooting`` (lists, one entry per checked point), plus the
        summary ``stability_mismatches`` and ``max_d_lam``.
    """
    nu = result.subharmonic
    out = {k: [] for k in ("index", "omega", "converged", "stable_hb", "stable_shooting",
                           "d_lam_min", "d_lam_max", "max_abs_mu_hb", "max_abs_mu_shooting")}
    for i in range(0, result.omega.size, every):
        w = float(result.omega[i])
        orb = periodic_orbit(model, w, period=nu, guess=_state_at_zero(model, result.X[i], w, nu),
                             throw=False)
        out["index"].append(i)
        out["omega"].append(w)
        out["converged"].append(bool(orb.success))
        out["stable_hb"].append(bool(result.stable[i]))
        out["stable_shooting"].append(bool(orb.stable) if orb.success else None)
        ok = orb.success and orb.lam_min is not None
        out["d_lam_min"].append(float(result.lam_min[i] - orb.lam_min) if ok else float("nan"))
        out["d_lam_max"].append(float(result.lam_max[i] - orb.lam_max) if ok else float("nan"))
        out["max_abs_mu_hb"].append(float(np.max(np.abs(result.multipliers[i]))))
        out["max_abs_mu_shooting"].append(float(np.max(np.abs(orb.multipliers))) if orb.success
                                          else float("nan"))
    checked = [j for j, c in enumerate(out["converged"]) if c]
    out["stability_mismatches"] = int(sum(out["stable_hb"][j] != out["stable_shooting"][j]
                                          for j in checked))
    d = [max(abs(out["d_lam_min"][j]), abs(out["d_lam_max"][j])) for j in checked]
    out["max_d_lam"] = float(max(d)) if d else float("nan")
    out["not_converged"] = len(out["converged"]) - len(checked)
    return out
