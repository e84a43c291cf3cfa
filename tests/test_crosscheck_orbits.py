"""Double-sided (back-flank) orbits and period-2 attractors, checked by plain time integration.

The one-pass metrics of :func:`hbgear.periodic_orbit` (``nmdc``, ``bmdc``, ``dlc``: from
the region times the switching integrator accumulates and the refined peak of the mesh
force) are compared with their definitions (:mod:`hbgear.metrics`) evaluated here by
counting the samples of a finely sampled period of :func:`hbgear.simulate`: the fraction
of samples with ``|lam| <= b`` (NMDC) and with ``lam < -b`` (BMDC), and the largest
``|k(tau) f(lam) + 2 xi_h lam'| / f_m`` over the samples (DLC).  No Hermite interpolation,
no crossing instants, no region timers: only the model's state at uniform instants.
"""
import math

import numpy as np
import pytest

from hbgear import periodic_orbit, simulate, sweep
from hbgear.model import preset
from hbgear.timedomain import SweepOptions, static_state

LAM = 6                 # lam's index in the state [q, q'] of the 7-DOF gear
FINE = 20000            # samples of the reference period
# a sample count misses at most one sample per crossing of +-b (4 crossings of a
# double-sided period-1 orbit): 4 / FINE = 2e-4; the DLC peak between samples of spacing
# h is off by ~ |load''| h^2 / 8 (~1e-6 here)
DUTY_TOL = 3e-4
DLC_RTOL = 1e-4

# (f_e, f_m, Omega, start): larger transmission error and smaller mean load than the preset
# (f_e = 0.2, f_m = 0.5), where the teeth hit their back flanks once a period.  "rest"
# starts at the static state; "kick" with lam' = 6 Omega on top of it (the 2/1 orbit at
# f_e = 0.5 coexists with a single-sided 1/1 one, which the static start reaches).
DOUBLE_SIDED = [(0.8, 0.1, 1.1, "rest"), (0.8, 0.1, 1.3, "rest"), (0.5, 0.2, 1.25, "kick")]


def _start(g, omega, how):
    x = static_state(g)
    if how == "kick":
        x[2 * LAM + 1] += 6.0 * omega
    return x


def _reference_metrics(g, omega, x0, period=1):
    """NMDC, BMDC, DLC of the orbit through x0 by counting FINE samples per period."""
    p = g.params
    tr = simulate(g, omega, x0, periods=period, samples_per_period=FINE // period)
    lam, dlam = tr.x[:-1, LAM], tr.x[:-1, 2 * LAM + 1]     # the last sample repeats the first
    tau = tr.tau[:-1]
    k = 1.0 + p.alpha * np.cos(omega * tau)                 # k = 1 + alpha cos(Omega tau)
    f = np.where(lam > p.b, lam - p.b, np.where(lam < -p.b, lam + p.b, 0.0))
    load = k * f + 2.0 * p.xi_h * dlam
    return dict(nmdc=float(np.mean(np.abs(lam) <= p.b)), bmdc=float(np.mean(lam < -p.b)),
                dlc=float(np.max(np.abs(load)) / p.f_m), mean_load=float(np.mean(load) / p.f_m),
                closure=float(np.max(np.abs(tr.state - x0))))


@pytest.mark.parametrize("f_e,f_m,omega,start", DOUBLE_SIDED)
def test_double_sided_orbit_metrics_match_their_definitions(f_e, f_m, omega, start):
    """A 2/1 orbit reached by a transient, refined by shooting: its label, and its one-pass
    NMDC, BMDC and DLC against the sample counts of a 20000-sample period."""
    g = preset("miter7", f_e=f_e, f_m=f_m)
    tr = simulate(g, omega, _start(g, omega, start), periods=400, samples_per_period=8)
    orb = periodic_orbit(g, omega, period=1, guess=tr.state)
    assert np.max(np.abs(orb.x0 - tr.state)) < 1e-6       # the transient had settled on it
    assert orb.stable and orb.label == "2/1", (orb.label, orb.stable)
    ref = _reference_metrics(g, omega, orb.x0)
    print(f"f_e {f_e} f_m {f_m} Omega {omega}: nmdc {orb.nmdc:.5f} ({ref['nmdc']:.5f}), "
          f"bmdc {orb.bmdc:.5f} ({ref['bmdc']:.5f}), dlc {orb.dlc:.5f} ({ref['dlc']:.5f}), "
          f"mean load / f_m {ref['mean_load']:.4f}")
    assert ref["closure"] < 1e-8
    assert ref["bmdc"] > 0.02 and orb.bmdc > 0.02              # genuinely on the back flank
    assert abs(orb.nmdc - ref["nmdc"]) < DUTY_TOL
    assert abs(orb.bmdc - ref["bmdc"]) < DUTY_TOL
    assert orb.dlc == pytest.approx(ref["dlc"], rel=DLC_RTOL)
    assert orb.dlc >= ref["dlc"] * (1 - 1e-9)                 # the refined peak is not lower
    # the time fractions in contact on either flank and in the gap add up to one
    assert 0.0 < 1.0 - orb.nmdc - orb.bmdc < 1.0
    # DLC is normalised by f_m, not by the mean mesh force, which is 1.064 f_m on all three
    # orbits (measured)
    assert ref["mean_load"] == pytest.approx(1.0642, abs=1e-3)


def test_sweep_meets_a_period_two_orbit():
    """alpha = 0.4, Omega 1.20 .. 1.21 (below the PD at 1.3466 the period-1 orbit of the
    sweep has doubled): the sweep reports period 2, and an independent plain run from its
    end state closes after two periods, not after one; its section holds two points far
    apart.  The period-2 orbit's metrics also match their sample-count definitions."""
    g = preset("miter7", alpha=0.4)
    pts = sweep(g, [1.20, 1.205, 1.21], direction="up",
                options=SweepOptions(transient=1000, transient_next=1000)).points
    for p in pts:
        assert p.period == 2, (p.omega, p.period)
        assert p.label == "1/2"
        tr = simulate(g, p.omega, p.state, periods=2, samples_per_period=1)
        x0, x1, x2 = tr.x
        assert np.max(np.abs(x1 - x0)) > 0.05                   # not of period 1 ...
        assert np.max(np.abs(x2 - x0)) < 1e-7                   # ... but of period 2
        assert np.ptp(p.poincare) > 0.05
        assert np.allclose(sorted(p.poincare), sorted([x0[LAM], x1[LAM]]), atol=1e-6)
    orb = periodic_orbit(g, 1.205, period=2, guess=pts[1].state)
    assert orb.stable and orb.label == "1/2"
    ref = _reference_metrics(g, 1.205, orb.x0, period=2)
    assert ref["closure"] < 1e-8
    assert abs(orb.nmdc - ref["nmdc"]) < 2 * DUTY_TOL and orb.bmdc == ref["bmdc"] == 0.0
    assert orb.dlc == pytest.approx(ref["dlc"], rel=DLC_RTOL)
