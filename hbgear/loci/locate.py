"""The start of a locus: the codimension-1 point on the branch at the start's value of
the second parameter (:func:`locate_start`)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..continuation import SpecialPoint
from ..frc import FRCOptions, frequency_response
from ..shooting import CPNFOptions, continue_orbit
from .options import START_KINDS

TRIVIAL_TOL = 1e-12   # |Phi(0)|, |dPhi/dOmega(0)| below this: the orbit X = 0 is trivial
TRIVIAL_SCAN = 41     # samples of the test function over the window, for a trivial orbit
SHOOTING_DETECT = {"fold": ("sn",), "pd": ("pd",), "ns": ("ns",), "grazing": ("grazing",)}


@dataclass
class Start:
    """A located codim-1 point: ``omega``, ``value`` of the second parameter, the orbit
    state ``x``, and for grazing the boundary's sign, the extreme's name and phase."""

    omega: float
    value: float
    x: np.ndarray
    sign: float = 0.0
    extreme: str | None = None
    phase: float = 0.0
    level: float = 0.0


def _matches(sp, kind, extreme, boundary):
    if sp.kind not in START_KINDS[kind]:
        return False
    if kind != "grazing":
        return True
    ext, sign = _grazing_side(sp)
    return (extreme is None or ext == extreme) and (boundary is None or
                                                    sign == (1.0 if boundary == "+b" else -1.0))


def _grazing_side(sp):
    ext = sp.data.get("extreme")
    if "boundary" in sp.data:
        sign = 1.0 if sp.data["boundary"] == "+b" else -1.0
    else:
        sign = 1.0 if sp.data.get("level", 1.0) > 0 else -1.0
    return ext, sign


def _shooting_points(eq, model, omega, opts, kind):
    """The located points of the branches through the window, continued from both ends
    (where several orbits coexist, a branch from one end may miss a fold that the other
    reaches); the second branch only when the first finds none."""
    lo, hi = omega * (1 - opts.window), omega * (1 + opts.window)
    out = []
    for a, b in ((lo, hi), (hi, lo)):
        br = continue_orbit(model, a, b, period=eq.period,
                            options=CPNFOptions(shooting=eq.options, detect=SHOOTING_DETECT[kind]),
                            throw=False)
        out += [(sp, sp.x) for sp in br.special_points if sp.data.get("located", True)] \
            if br.p.size else []
        if out:
            break
    return out


def is_trivial(eq, omega, value):
    """Whether ``X = 0`` is the orbit at ``(omega, value)`` and stays it as Omega moves (a
    homogeneous linear system, such as the Mathieu equation)."""
    if eq.method != "shooting":
        return False
    ev = eq.evaluate(np.zeros(eq.n), omega, value, 2)
    return ev is not None and np.max(np.abs(ev.G)) <= TRIVIAL_TOL \
        and np.max(np.abs(ev.GW)) <= TRIVIAL_TOL


def _trivial_points(eq, omega, value, opts, kind):
    """The sign changes of :math:`\\det(I \\mp M)` of the orbit ``X = 0`` on the Omega
    window, by a scan and Brent's method (a branch of ``X = 0`` is not isolated where a
    multiplier is +1, so the branch's own detection does not apply)."""
    from scipy.optimize import brentq   # here: scipy.optimize is slow to import

    if kind not in ("fold", "pd"):
        return []
    n = eq.n
    sign = 1.0 if kind == "fold" else -1.0

    def f(w):
        ev = eq.evaluate(np.zeros(n), w, value, 1)
        M = np.eye(n) - ev.GX
        return float(np.linalg.det(np.eye(n) - sign * M))

    ws = np.linspace(omega * (1 - opts.window), omega * (1 + opts.window), TRIVIAL_SCAN)
    fs = [f(w) for w in ws]
    out = []
    for i in range(ws.size - 1):
        if fs[i] * fs[i + 1] < 0:
            w = brentq(f, ws[i], ws[i + 1], xtol=1e-13)
            out.append((SpecialPoint(kind="sn" if kind == "fold" else "pd", p=float(w), index=i,
                                     x=np.zeros(n), bracket=(ws[i], ws[i + 1])), np.zeros(n)))
    return out


def _hb_points(eq, model, omega, opts, value, kind):
    lo, hi = omega * (1 - opts.window), omega * (1 + opts.window)
    H, nu, N, aft = eq.settings
    res = frequency_response(model, omega=(lo, hi), method="aft", harmonics=H, subharmonic=nu,
                             samples=N, aft=aft, options=FRCOptions(stability="hill" if kind in ("pd", "ns") else False),
                             throw=False)
    pb = eq.problem(value)
    out = []
    for sp in res.special_points:
        if sp.x is not None and np.size(sp.x) == eq.n:
            out.append((sp, np.asarray(sp.x, float)))
            continue
        i = min(sp.index, res.omega.size - 2)
        w0, w1 = res.omega[i], res.omega[i + 1]
        t = 0.0 if w1 == w0 else min(max((sp.p - w0) / (w1 - w0), 0.0), 1.0)
        Xf = (1 - t) * res.X[i] + t * res.X[i + 1]
        out.append((sp, pb.restrict(Xf) if pb.size != Xf.size else Xf))
    return out


def _phase(eq, x, omega, value, sign, extreme):
    phases, lam = eq.samples(x, omega, value)
    j = int(np.argmin(lam) if extreme == "lam_min" else np.argmax(lam))
    return float(phases[j])


def locate_start(eq, model, start, name, kind, opts, extreme, boundary):
    """The :class:`Start` of the locus, or a string saying why there is none."""
    if isinstance(start, SpecialPoint):
        if start.kind not in START_KINDS[kind]:
            raise ValueError(f"start must be a special point of kind {START_KINDS[kind]} for "
                             f"kind {kind!r}, got {start.kind!r}")
        omega = float(start.data.get("omega", start.p))
        value = float(getattr(model.params, name))
        given = start if start.x is not None and np.size(start.x) == eq.n else None
        if kind == "grazing":
            extreme, sign = _grazing_side(start)
            boundary = "+b" if sign > 0 else "-b"
    else:
        try:
            omega, value = (float(v) for v in start)
        except (TypeError, ValueError):
            raise ValueError(f"start must be a SpecialPoint or (omega, value), got {start!r}") from None
        if not omega > 0:
            raise ValueError(f"start omega must be > 0, got {omega!r}")
        given = None
    at = model.replace(**{name: value})
    if given is not None:
        cands = [(given, np.asarray(given.x, float))]
    elif is_trivial(eq, omega, value):
        cands = _trivial_points(eq, omega, value, opts, kind)
    elif eq.method == "shooting":
        cands = _shooting_points(eq, at, omega, opts, kind)
    else:
        cands = _hb_points(eq, at, omega, opts, value, kind)
    cands = [(sp, x) for sp, x in cands if _matches(sp, kind, extreme, boundary)]
    if not cands:
        return (f"the branch at {name} = {value:g} has no {kind} point within "
                f"{opts.window:g} Omega of {omega:g}")
    sp, x = min(cands, key=lambda c: abs(float(c[0].data.get("omega", c[0].p)) - omega))
    w = float(sp.data.get("omega", sp.p))
    out = Start(omega=w, value=value, x=np.asarray(x, float))
    if kind == "grazing":
        if at.mesh is None:
            raise ValueError("a grazing locus needs a model with a mesh (a dead zone)")
        out.extreme, out.sign = _grazing_side(sp)
        out.level = out.sign * at.mesh.b
        out.phase = _phase(eq, out.x, w, value, out.sign, out.extreme)
    return out
