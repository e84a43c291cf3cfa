"""The shooting cell map's labels against a brute-force census of attractors.

At 30 cells drawn at random from the 101 x 101 ``I/P`` map of the miter gear on
``(Omega, alpha) = [1.2, 1.7] x [0.05, 0.55]`` the map's label (computed by running
:func:`hbgear.state_map` on the rows that hold the cells: the rows are independent tasks,
so a row is the same whichever other rows are computed) must be the label of one of the
attractors that plain time integration (:func:`hbgear.simulate`) settles on from several
initial states: the static state, the map's states of the two neighbouring cells, and
large-amplitude kicks.  The attractors are classified here, by the repetition of their
own Poincaré section and by the sampled ``lam`` against ``+-b``: no shooting, no
continuation, no Floquet multipliers, no Lyapunov exponent.
"""
import numpy as np
import pytest

from hbgear import simulate, state_map
from hbgear.model import preset
from hbgear.timedomain import static_state

LAM = 6
OMEGA = np.linspace(1.2, 1.7, 101)
ALPHA = np.linspace(0.05, 0.55, 101)
ROWS, PER_ROW = 6, 5                 # 30 cells
TRANSIENT = 500                      # periods discarded from each start, per chunk
CHUNKS = 8                           # up to 4000 periods until the period settles
RECORD = 36                          # periods recorded: periods up to 18 repeat twice
SPP = 64                             # samples per recorded period
PMAX = 18
REPEAT_RTOL = 1e-6
GRAZE = 0.01                         # |lam_min -+ b| < GRAZE b: either side counts


def census_label(g, omega, x0):
    """``(I, P)`` of the attractor reached from ``x0`` (``P = 0``: nothing repeats up to
    PMAX periods), with I the impact digit of the sampled minimum, or a tuple of the
    digits allowed within the grazing band."""
    b = g.params.b
    x = np.asarray(x0, dtype=float)
    # multipliers near the unit circle settle slowly, and a transient spiralling in with a
    # complex multiplier of angle 2 pi / 6 repeats after 6 periods (to the tolerance) before
    # it repeats after the orbit's own 2: the period counts once two chunks agree on it
    previous = None
    for _ in range(CHUNKS):
        x = simulate(g, omega, x, periods=TRANSIENT, samples_per_period=1).state
        rec = simulate(g, omega, x, periods=RECORD, samples_per_period=SPP)
        sec = rec.x[::SPP]                               # the Poincaré section, RECORD + 1 points
        scale = REPEAT_RTOL * (1.0 + np.max(np.abs(sec)))
        P = next((p for p in range(1, PMAX + 1) if np.max(np.abs(sec[p:] - sec[:-p])) <= scale), 0)
        if P and P == previous:
            break
        previous, x = P, rec.state
    m = float(rec.x[:, LAM].min())
    digits = set()
    for v in (m - GRAZE * b, m, m + GRAZE * b):
        digits.add(0 if v > b else (1 if v > -b else 2))
    return tuple(sorted(digits)), P


def _matches(label, found):
    """Whether the map's label names one of the census attractors ``found``."""
    for part in label.split("|"):
        if part in ("QP", "C", "P"):      # not periodic up to the map's pmax, or periodic above
            if any(P == 0 or P > 8 for _, P in found):
                return True
            continue
        i, p = part.split("/")
        digit, period = int(i[0]), int(p)
        if any(period == P and digit in digits for digits, P in found):
            return True
    return False


@pytest.mark.slow
def test_shooting_map_labels_are_attractors_of_plain_time_integration():
    """Each sampled cell's map label is one of the attractors found by the multi-start
    census; the coexistence of attractors is reported."""
    rng = np.random.default_rng(20240)
    rows = np.sort(rng.choice(ALPHA.size, ROWS, replace=False))
    m = state_map(preset("miter7"), x=("omega", OMEGA), y=("alpha", ALPHA[rows]),
                  method="shooting", workers=2)
    assert m.label.shape == (ROWS, OMEGA.size)
    bad, coexist = [], 0
    for r, i in enumerate(rows):
        g = preset("miter7", alpha=float(ALPHA[i]))
        for j in np.sort(rng.choice(np.arange(1, OMEGA.size - 1), PER_ROW, replace=False)):
            w = float(OMEGA[j])
            x_static = static_state(g)
            starts = [x_static]
            for jj in (j - 1, j + 1):
                if np.all(np.isfinite(m.state[r, jj])):
                    starts.append(m.state[r, jj])
            kick = x_static.copy()
            kick[2 * LAM + 1] += 5.0 * w
            starts.append(kick)
            found = {census_label(g, w, x0) for x0 in starts}
            kinds = {(d[0], P) for d, P in found}
            coexist += len(kinds) > 1
            label = str(m.label[r, j])
            ok = _matches(label, found)
            print(f"alpha {ALPHA[i]:.3f} Omega {w:.3f}: map {label:8s} census "
                  f"{sorted(found)}{'' if ok else '  <-- MISMATCH'}")
            if not ok:
                bad.append((float(ALPHA[i]), w, label, sorted(found)))
    print(f"{ROWS * PER_ROW} cells: {coexist} with coexisting attractors, mismatches {bad}")
    assert not bad
