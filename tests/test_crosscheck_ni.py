"""The harmonic-balance ``n/I`` maps against a brute-force census of the attractors.

At sampled cells of the four planes (alpha, b, f_e, f_m against Omega) the map's
``n/I`` label (``state_map(..., method="harmonic_balance")``: one frequency response
of the AFT residual, Floquet stability of each HB point, ``FRCResult.states_at``
counting the stable segments that cover the cell) is compared with a census made
in the time domain only:

* transients of the equations of motion (:class:`hbgear.timedomain.Flow`) from
  several initial states that owe nothing to the harmonic balance: the static
  state with a small asymmetric disturbance, the static state scaled, large
  kicks of the mesh coordinate and its velocity, and the end of a transient at a
  neighbouring Omega carried over (a two-step sweep from below and from above);
* each transient's end refined by shooting at period 1 from it
  (``periodic_orbit(..., period=1, guess=end)``), kept when Newton converges to
  a stable orbit of minimal period 1;
* the orbits deduplicated by their state at phase 0.

``n`` counts the stable period-1 HB solutions (``FRCResult.subharmonic`` is 1 on the
maps' rows), so the census counts the stable period-1 orbits; ``I`` is compared
with their impact states (``OrbitResult.impact_state`` from the orbit's own
``lam`` extrema).

Independence: the two sides share the model and the definition of the impact
state only.  The census never sees an HB state (no start is built from the
harmonic coefficients), its orbits are solved by shooting with the time
integrator, and stability is the integrated monodromy of the orbit found,
not the HB monodromy of the truncated Fourier series.  The census can miss an
orbit whose basin none of the starts reaches (it is a lower bound of ``n``);
such cells are reported and allowed, a systematic disagreement is not.
"""
import time

import numpy as np
import pytest

from hbgear import periodic_orbit, preset
from hbgear.maps import state_map
from hbgear.timedomain import Flow, IntegratorOptions
from hbgear.timedomain.integrate import static_state

# the four planes' ranges (hbgear/maps/options.py, bench/bench_hb_map.py), Omega in [0.2, 2.5]
PLANES = {"alpha": (0.0, 0.6), "b": (0.1, 1.5), "f_e": (0.0, 0.5), "f_m": (0.1, 1.0)}
# sampled cells: the quarter and three-quarter values of each plane's range, Omega on a
# fixed grid across the plane's Omega range (chosen before looking at any label)
FRACTIONS = (0.1, 0.4, 0.7, 0.95)
OMEGAS = np.linspace(0.3, 2.4, 22)
TRANSIENT = 300           # periods of each census transient
CARRY = 150               # periods at the neighbouring Omega of a carried start
RANDOM_KICKS = 6          # starts with random large kicks
NEIGHBOUR = 0.08          # Omega offset of the carried starts
SAME = 1e-5               # two orbits are one when their phase-0 states agree to this (relative)
MAX_N_DISAGREE = 1 / 3    # a larger share of cells disagreeing on n is systematic


def starts(model, omega, integrator):
    """Initial states of the census at one cell: none is derived from the harmonic balance."""
    xs = static_state(model)
    n = model.ndof
    rng = np.random.default_rng(1)
    tiny = 1e-6 * rng.standard_normal(2 * n)    # leaves the invariant (mirror) subspace
    out = [("static", xs + tiny)]
    for s in (0.0, 0.5, 2.0):
        out.append((f"static x {s}", s * xs + tiny))
    # large kicks of the mesh coordinate lam (the last displacement) and its velocity
    k = n - 1
    b = float(model.params.b)
    for a, v in ((3.0 * b, 0.0), (-3.0 * b, 0.0), (0.0, 4.0 * b * omega), (2.0 * b, -3.0 * b * omega)):
        x = xs + tiny
        x[k] += a
        x[n + k] += v
        out.append((f"kick {a:+.2g},{v:+.2g}", x))
    # random large kicks of every coordinate (the resonant impacting orbits' basins lie far
    # from the static state: at alpha = 0.42, Omega = 0.5 only these reach the 2/1 orbit)
    for _ in range(RANDOM_KICKS):
        x = xs + tiny
        x[k] += rng.uniform(-8.0, 8.0) * b
        x[n + k] += rng.uniform(-8.0, 8.0) * b * omega
        x[:k] += rng.uniform(-1.0, 1.0, k) * b
        out.append(("random kick", x))
    # a transient at a neighbouring Omega, carried over (a two-step sweep up and down)
    for dw in (-NEIGHBOUR, NEIGHBOUR):
        w = omega + dw
        if w <= 0.05:
            continue
        flow = Flow(model, w, integrator)
        for name, x0 in (("carried", xs + tiny), ("carried kick", out[5][1])):
            x1, _ = flow.advance(x0, 0.0, CARRY * flow.period)
            out.append((f"{name} from {w:.3f}", x1))
    return out


def census(model, omega):
    """The stable period-1 orbits the multi-start finds: a list of OrbitResult, deduplicated,
    and a count of the starts that settled elsewhere (not on a stable period-1 orbit)."""
    integrator = IntegratorOptions()
    flow = Flow(model, omega, integrator)
    found, elsewhere = [], 0
    for _, x0 in starts(model, omega, integrator):
        x1, _ = flow.advance(x0, 0.0, TRANSIENT * flow.period)
        if not np.all(np.isfinite(x1)):
            elsewhere += 1
            continue
        orbit = periodic_orbit(model, omega, 1, x1, throw=False)
        if not (orbit.success and orbit.stable and orbit.period == 1):
            elsewhere += 1
            continue
        scale = 1.0 + np.max(np.abs(orbit.x0))
        if all(np.max(np.abs(orbit.x0 - o.x0)) > SAME * scale for o in found):
            found.append(orbit)
    return found, elsewhere


def hb_labels(name, value):
    """The HB map's n and I over one row of the sampled Omega cells."""
    sm = state_map(preset("miter7"), ("omega", OMEGAS), (name, [value]),
                   method="harmonic_balance")
    return sm


def compare_plane(name):
    lo, hi = PLANES[name]
    rows = []
    for f in FRACTIONS:
        value = lo + f * (hi - lo)
        sm = hb_labels(name, value)
        model = preset("miter7", **{name: value})
        for j, w in enumerate(OMEGAS):
            n_hb = int(sm.n[0, j])
            states_hb = [] if n_hb <= 0 else [int(s) for s in sm.label[0, j].split("/")[1].split("-")]
            orbits, elsewhere = census(model, float(w))
            states = sorted((o.impact_state for o in orbits), reverse=True)
            rows.append(dict(name=name, value=value, omega=float(w), hb=str(sm.label[0, j]),
                             n_hb=n_hb, I_hb=states_hb, n=len(orbits), I=states,
                             elsewhere=elsewhere))
    return rows


def summarize(rows):
    known = [r for r in rows if r["n_hb"] >= 0]
    n_bad = [r for r in known if r["n"] != r["n_hb"]]
    i_bad = [r for r in known if r["n"] == r["n_hb"] and r["I"] != r["I_hb"]]
    lines = [f"{r['name']}={r['value']:.4g} Omega={r['omega']:.3f}: HB {r['hb']}, census "
             f"{r['n']}/{'-'.join(map(str, r['I'])) or '-'} ({r['elsewhere']} starts elsewhere)"
             + ("; census below HB: a basin too small for the multi-start, or an HB orbit "
                "the dynamics lacks" if r["n"] < r["n_hb"] else "")
             for r in n_bad + i_bad]
    return known, n_bad, i_bad, lines


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(PLANES))
def test_hb_map_cells_match_a_multistart_census(name):
    """At 88 cells of the plane (4 rows of 22), the HB map's n (stable period-1 HB solutions) equals the
    number of distinct stable period-1 orbits that transients from non-HB starts settle on
    (refined by shooting), and I their impact states.  A census below n where every start
    went to the other attractors is a basin too small for the multi-start (the census
    is a lower bound); more than a third of the cells disagreeing on n, or a census above
    n (a stable orbit the HB map does not have), or any disagreement on I with the same n,
    fails."""
    t0 = time.perf_counter()
    rows = compare_plane(name)
    known, n_bad, i_bad, lines = summarize(rows)
    report = (f"{name}: {len(known) - len(n_bad)}/{len(known)} cells agree on n, "
              f"{len(known) - len(n_bad) - len(i_bad)}/{len(known)} on n/I "
              f"({time.perf_counter() - t0:.1f} s)\n  " + "\n  ".join(lines))
    print(report)
    assert len(known) >= len(rows) - 2, report
    assert len(n_bad) <= MAX_N_DISAGREE * len(known), "systematic disagreement on n:\n" + report
    above = [r for r in n_bad if r["n"] > r["n_hb"]]
    assert not above, "the census finds stable period-1 orbits the HB map lacks:\n" + report
    # a cell where the census found fewer: the missing orbits' basins reached by no start
    assert not i_bad, "same n, other impact states:\n" + report


if __name__ == "__main__":       # the figures of the report: python tests/test_crosscheck_ni.py
    import sys
    for plane in sys.argv[1:] or sorted(PLANES):
        t = time.perf_counter()
        rows = compare_plane(plane)
        known, n_bad, i_bad, lines = summarize(rows)
        print(f"{plane}: n agrees {len(known) - len(n_bad)}/{len(known)}, n/I agrees "
              f"{len(known) - len(n_bad) - len(i_bad)}/{len(known)}, {time.perf_counter() - t:.1f} s")
        for r in rows:
            print("   ", r)
        sys.stdout.flush()
