"""The data of the pages of a frequency-response curve and of a brute-force sweep.

An FRC page holds every point's harmonics (the file's ``X``), so the page
rebuilds a point's time history itself,

.. math::

    q(\\tau) = q_0 + \\sum_{k=1}^{H} q_{c,k} \\cos k\\theta + q_{s,k} \\sin k\\theta,
    \\qquad \\theta = (\\Omega/\\nu)\\,\\tau

(the harmonic-major layout of :mod:`hbgear.hb.fourier`).
"""
from __future__ import annotations

import numpy as np

from .mapdata import rounded
from .sources import read_json

LAM_NAME = "lam"          # the mesh coordinate's name in the gear models
MATCH_SAMPLES = 256       # phase samples of the check that finds lam among the DOFs


def lam_dof(res):
    """The index of ``lam`` among the DOFs of an FRC: by name, else the DOF whose
    rebuilt extremes match the stored ``lam_min`` and ``lam_max`` best."""
    names = list(res.dof_names)
    if LAM_NAME in names:
        return names.index(LAM_NAME)
    m, n = res.omega.size, res.n
    if m == 0 or n <= 1:
        return 0
    H = (res.X.shape[1] // n - 1) // 2
    theta = np.linspace(0.0, 2.0 * np.pi, MATCH_SAMPLES, endpoint=False)
    k = np.arange(1, H + 1)
    basis = np.concatenate([np.ones((theta.size, 1)),
                            np.stack([np.cos(np.outer(theta, k)), np.sin(np.outer(theta, k))],
                                     axis=2).reshape(theta.size, 2 * H)], axis=1)
    err = np.zeros(n)
    for p in range(m):
        q = basis @ res.X[p].reshape(2 * H + 1, n)
        err += np.abs(q.min(axis=0) - res.lam_min[p]) + np.abs(q.max(axis=0) - res.lam_max[p])
    return int(np.argmin(err))


def frc_data(path):
    """The page data of the FRC file ``path`` (:meth:`hbgear.frc.FRCResult.save`)."""
    from ..frc import FRCResult

    try:
        res = FRCResult.load(path)
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"source {str(path)!r} is not a complete FRC file ({err})") from None
    m, n = res.omega.size, res.n
    H = (res.X.shape[1] // n - 1) // 2 if m else int(res.harmonics)
    amp = res.amplitude if m else np.zeros((0, n))
    mu = res.multipliers
    return dict(kind="frc", system=res.system_name, method=res.method, harmonics=H,
                subharmonic=int(res.subharmonic), dof_names=list(res.dof_names),
                b=res.b, lam_dof=lam_dof(res), success=bool(res.success), message=res.message,
                omega=rounded(res.omega, 10), branch=res.branch.tolist(),
                stable=[bool(v) for v in res.stable], impact=res.impact_state.tolist(),
                lam_min=rounded(res.lam_min), lam_max=rounded(res.lam_max),
                amplitude=[rounded(amp[:, d]) for d in range(n)],
                X=[rounded(row, 8) for row in res.X],
                mu=[[[float(f"{z.real:.6g}"), float(f"{z.imag:.6g}")] if np.isfinite(z) else None
                     for z in row] for row in mu],
                special=[dict(kind=s.kind, omega=float(s.p), index=int(s.index))
                         for s in res.special_points],
                unresolved=[[float(a), float(c)] for a, c in res.unresolved])


SWEEP_FIELDS = ("omega", "period", "label", "impact_state", "lam_min", "lam_max", "nmdc", "bmdc",
                "dlc", "direction", "success")


def sweep_data(path):
    """The page data of a sweep file (``hbgear sweep --out FILE.json``, or its ``--json`` rows)."""
    obj = read_json(path)
    rows = obj["points"] if isinstance(obj, dict) else obj
    points = []
    for k, r in enumerate(rows):
        if not isinstance(r, dict) or "omega" not in r:
            raise ValueError(f"source {str(path)!r}: point {k} is not a sweep point, got {r!r}"[:200])
        p = {}
        for key in SWEEP_FIELDS:
            v = r.get(key)
            if key in ("omega", "lam_min", "lam_max", "nmdc", "bmdc", "dlc"):
                v = rounded([np.nan if v is None else v])[0]
            p[key] = v
        p["direction"] = p["direction"] or "up"
        p["poincare"] = rounded(r.get("poincare") or [])
        points.append(p)
    meta = obj if isinstance(obj, dict) else {}
    return dict(kind="sweep", preset=meta.get("preset"), set=meta.get("set") or [],
                points=points)


__all__ = ["frc_data", "lam_dof", "sweep_data"]
