"""A cell whose Lyapunov run reads ``QP`` with a negative exponent: the map looks for a weakly
attracting orbit behind it (:func:`hbgear.maps.cells._orbit_behind`).

Each orbit it finds is held to the motion itself: a long transient from the state the sweep
had at the cell, integrated by the switching kernel at tight tolerances, approaches the orbit
at the rate of its leading multiplier (or stays on it).  Without the check such cells read
``QP``: their exponents, ``ln |mu| / (P T)``, lie inside the classification's zero band."""
import numpy as np
import pytest

import hbgear.maps.cells as cells
from hbgear import preset
from hbgear.maps import MapOptions, state_map
from hbgear.shooting import ShootingOptions, periodic_orbit
from hbgear.timedomain import Flow, IntegratorOptions

TIGHT = IntegratorOptions(rtol=1e-12, atol=1e-14, propagator=False)


@pytest.fixture
def checks(monkeypatch):
    """Record every check: (Omega, the full state handed to it, orbit found or None)."""
    seen = []
    orig = cells._orbit_behind

    def record(task, xv, f0, x, ly, full, red, shooting):
        found, end = orig(task, xv, f0, x, ly, full, red, shooting)
        if ly.label == "QP" and ly.exponent < 0:
            seen.append((xv, full(x), None if found is None else found[0]))
        return found, end
    monkeypatch.setattr(cells, "_orbit_behind", record)
    return seen


def _labels_without_check(monkeypatch, row, options=None):
    monkeypatch.setattr(cells, "QP_ORBIT_CHECK", False)
    sm = state_map(preset("miter7"), *row, options=options)
    monkeypatch.setattr(cells, "QP_ORBIT_CHECK", True)
    return sm.label[0].tolist()


def _distances(alpha, omega, x, x0, P, chunks, periods):
    """The distance (max norm) of the motion from ``x`` to the nearest of the ``P`` Poincare
    points of the orbit through ``x0`` (the motion may settle on any phase of it), after each
    chunk of ``periods`` orbit periods."""
    model = preset("miter7")
    flow = Flow(model.builder(model.params.replace(alpha=alpha)), omega, TIGHT)
    T = flow.period
    _, cycle = flow.advance(np.array(x0), 0.0, P * T, T * np.arange(P))
    out, y = [], np.array(x, dtype=float)
    for _ in range(chunks):
        y, _ = flow.advance(y, 0.0, periods * P * T)
        out.append(float(np.min(np.max(np.abs(cycle - y), axis=1))))
    return np.array(out)


@pytest.mark.parametrize("observed", [False, True])
def test_the_weakly_attracting_orbit_at_a_neimark_sacker_edge(checks, monkeypatch, observed):
    # alpha = 0.45 below the Neimark-Sacker point of the 1/1 orbit (Omega ~ 1.545): its
    # multipliers have modulus 0.9988, an exponent of -3e-4 per tau, inside the zero band
    row = ("omega", np.linspace(1.52, 1.56, 9)), ("alpha", [0.45])
    opts = MapOptions(observed=observed)
    before = _labels_without_check(monkeypatch, row, opts)
    del checks[:]
    sm = state_map(preset("miter7"), *row, options=opts)
    after = sm.label[0].tolist()
    assert before[:7] == ["QP"] * 7 and before[7:] == ["1/1"] * 2
    assert after[:5] == ["QP"] * 5 and after[5:] == ["1/1"] * 4
    found = [(w, x, o) for w, x, o in checks if o is not None]
    assert len(found) == 1 and found[0][0] == pytest.approx(1.545)
    assert any(o is None for _, _, o in checks)          # the tori below keep their label
    w, x, orbit = found[0]
    assert orbit.stable and orbit.period == 1
    mu = float(np.max(np.abs(orbit.multipliers)))
    assert 0.995 < mu < 1.0
    # 4000 periods from the sweep's state: the distance's envelope (it spirals in, modulated
    # by the rotation of the complex pair) falls as |mu|^k predicts, 0.9988^3000 = 0.03
    # (the check's orbit is the observed system's with observed=True: the map's cell holds
    # the model's state)
    d = _distances(0.45, w, x, sm.state[0, 5], 1, 20, 200)
    first, last = d[:5].max(), d[-5:].max()
    assert last < 0.2 * first, d
    assert 0.2 < (last / first) / mu ** 3000 < 5.0, (d, mu)
    # the map's cell is that orbit, with the metrics of a solved orbit
    assert sm.period[0, 5] == 1 and np.isfinite(sm.dlc[0, 5])


def test_a_long_period_orbit_the_sweep_is_reaching(checks, monkeypatch):
    # alpha = 0.41, Omega = 1.295: after a QP cell the short Lyapunov run reads a clear QP,
    # but the sweep is closing on a stable period-32 orbit (|mu| = 0.69, exponent -2e-3 per tau)
    row = ("omega", np.linspace(1.26, 1.30, 9)), ("alpha", [0.41])
    before = _labels_without_check(monkeypatch, row)
    del checks[:]
    sm = state_map(preset("miter7"), *row)
    after = sm.label[0].tolist()
    assert before[7] == "QP" and after[7] == "1/32"
    assert [a for a, b in zip(after, before) if a != b] == ["1/32"]
    (w, x, orbit), = [c for c in checks if c[2] is not None]
    assert w == pytest.approx(1.295) and orbit.period == 32 and orbit.stable
    # 1600 periods from the sweep's state: onto the orbit at the rate of its multiplier
    # the map's state is the orbit's to the solve's accuracy; the motion is held to the
    # orbit solved again at tight tolerances from it
    model = preset("miter7")
    exact = periodic_orbit(model.builder(model.params.replace(alpha=0.41)), w, 32, sm.state[0, 7],
                           options=ShootingOptions(integrator=TIGHT, tol=1e-13,
                                                   jacobian_rtol=1e-10), throw=False)
    assert exact.success and exact.period == 32
    assert np.max(np.abs(exact.x0 - sm.state[0, 7])) < 1e-9
    d = _distances(0.41, w, x, exact.x0, 32, 5, 10)
    mu = float(np.max(np.abs(orbit.multipliers)))
    assert np.all(np.diff(d) < 0) and d[-1] < 1e-9, d
    assert 0.1 < (d[-1] / d[0]) / mu ** 40 < 10.0, (d, mu)
