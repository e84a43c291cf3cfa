"""The figures of the claims page: hbgear's numbers for the papers' quantitative claims.

Prints, for the ``miter7`` preset and variants of it (docs: Claims of the papers):

1. ``I/P`` runs of brute-force sweeps up ``Omega`` in [1.2, 1.7] at ``alpha = 0.1``
   (the low-``alpha`` band of *Parametric Solution Domain Structures for Bifurcation
   and Non-Meshing Dynamic Characteristics of Miter Gear Systems*; the slices at 0.2
   and 0.4 are ``examples/fig_bifurcation_alpha.py``);
2. the trends of NMDC, BMDC and DLC along stable period-1 orbits, in ``alpha`` at
   ``Omega = 1.45`` and in ``Omega`` at ``alpha = 0.2`` (shooting, each orbit seeded by
   the previous one);
3. where double-sided (``2/1``) orbits occur: sweeps over ``Omega`` in [0.4, 2.0] at a
   larger transmission error ``f_e`` and a lighter load ``f_m``, every ``2/1`` point
   solved again by shooting, with its BMDC, DLC and the mean-load bound
   ``1 / (c (1 - NMDC - BMDC))`` of the DLC;
4. the DLC of the near-harmonic orbit at the papers' BMDC of 0.38.

    python examples/claims_figures.py [--points N] [--out DIR]

About two minutes on one core after the kernels are compiled.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

import hbgear
from hbgear.model import preset
from hbgear.model.derivation import numeric_matrices

OMEGA_RANGE = (1.2, 1.7)        # the papers' I/P plane
LOW_ALPHA = 0.1                 # inside the papers' low band alpha < 0.15
TREND_OMEGA = 1.45              # inside the 1/1 region of the map at every alpha <= 0.3
TREND_ALPHAS = np.linspace(0.05, 0.30, 6)
TREND_ALPHA = 0.2
TREND_OMEGAS = np.linspace(1.40, 1.60, 5)
WIDE_RANGE = (0.4, 2.0)         # the scan for double-sided impacts
WIDE_POINTS = 33
HEAVY = ((0.6, 0.2), (0.8, 0.2), (1.0, 0.3))   # (f_e, f_m) of the scan
PAPER_BMDC = 0.38
PAPER_DLC = 2.8
LAM = 6
OUT = Path(__file__).resolve().parent / "out"


def label(p):
    return f"{p.impact_state}/{p.period if p.period else '-'}"


def runs(points):
    """Runs of equal labels in Omega order."""
    pts = sorted(points, key=lambda p: p.omega)
    out, start = [], 0
    for i in range(1, len(pts) + 1):
        if i == len(pts) or label(pts[i]) != label(pts[start]):
            lo, hi = pts[start].omega, pts[i - 1].omega
            out.append((f"{lo:.3f}" if i - 1 == start else f"{lo:.3f}-{hi:.3f}")
                       + f": {label(pts[start])}")
            start = i
    return ", ".join(out)


def row_coefficient(system):
    """The mesh row's coefficient ``c`` of ``k f(lam)`` (``a3`` or ``a3^2``)."""
    return float(numeric_matrices(system.params)[3][LAM])


def orbit_line(o, c):
    bound = 1.0 / (c * (1.0 - o.nmdc - o.bmdc))
    return (f"{o.label:>5}  NMDC {o.nmdc:.3f}  BMDC {o.bmdc:.3f}  DLC {o.dlc:6.2f}  "
            f"bound {bound:.2f}  lam [{o.lam_min:.2f}, {o.lam_max:.2f}]  stable {o.stable}")


def harmonic_estimate(bmdc, f_m, b, c):
    """DLC and front-contact fraction of ``lam = m + A cos`` with back-meshing duty ``bmdc``
    and elastic mean force ``f_m / c`` (``k = 1``, the damping part left out)."""
    def amplitude(phi):
        return 2 * b / (math.cos(math.pi * bmdc) + math.cos(math.pi * phi))

    def lobe(x):
        return math.sin(math.pi * x) - math.pi * x * math.cos(math.pi * x)

    phi = brentq(lambda p: amplitude(p) / math.pi * (lobe(p) - lobe(bmdc)) - f_m / c,
                 bmdc, 1 - bmdc - 1e-9)
    return amplitude(phi) * (1 - math.cos(math.pi * phi)) / f_m, phi


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--points", type=int, default=101, help="Omega points of the sweep (1.)")
    ap.add_argument("--out", type=Path, default=OUT, help="unused (no figures are written)")
    args = ap.parse_args(argv)

    print(f"1. sweep up, alpha = {LOW_ALPHA}, Omega in {OMEGA_RANGE}, {args.points} points")
    res = hbgear.sweep(preset("miter7", alpha=LOW_ALPHA), np.linspace(*OMEGA_RANGE, args.points),
                       direction="up")
    print("   " + runs(res.points))

    print(f"2. period-1 orbits at Omega = {TREND_OMEGA} against alpha")
    guess = None
    for a in TREND_ALPHAS:
        g = preset("miter7", alpha=float(a))
        o = hbgear.periodic_orbit(g, TREND_OMEGA, period=1, guess=guess, throw=False)
        guess = o.x0 if o.success else None
        print(f"   alpha {a:.2f}: " + (orbit_line(o, row_coefficient(g)) if o.success else o.message))
    print(f"   period-1 orbits at alpha = {TREND_ALPHA} against Omega")
    g = preset("miter7", alpha=TREND_ALPHA)
    guess = None
    for w in TREND_OMEGAS:
        o = hbgear.periodic_orbit(g, float(w), period=1, guess=guess, throw=False)
        guess = o.x0 if o.success else None
        print(f"   Omega {w:.2f}: " + (orbit_line(o, row_coefficient(g)) if o.success else o.message))

    print(f"3. double-sided orbits, Omega in {WIDE_RANGE}, alpha = 0.2")
    for fe, fm in HEAVY:
        g = preset("miter7", alpha=0.2, f_e=fe, f_m=fm)
        c = row_coefficient(g)
        res = hbgear.sweep(g, np.linspace(*WIDE_RANGE, WIDE_POINTS), direction="up")
        print(f"   f_e = {fe}, f_m = {fm}: " + runs(res.points))
        for p in sorted(res.points, key=lambda p: p.omega):
            if p.impact_state == 2 and p.period == 1:
                o = hbgear.periodic_orbit(g, p.omega, period=1, guess=p.state, throw=False)
                if o.success:
                    print(f"     Omega {p.omega:.2f}: " + orbit_line(o, c))

    c = row_coefficient(preset("miter7"))
    dlc, phi = harmonic_estimate(PAPER_BMDC, 0.5, 1.0, c)
    print(f"4. near-harmonic orbit with BMDC {PAPER_BMDC} (miter7 values): front fraction "
          f"{phi:.3f}, NMDC {1 - PAPER_BMDC - phi:.3f}, DLC {dlc:.2f} (the papers: {PAPER_DLC}); "
          f"BMDC {PAPER_BMDC} with DLC <= {PAPER_DLC} needs NMDC <= "
          f"{1 - PAPER_BMDC - 1 / (c * PAPER_DLC):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
