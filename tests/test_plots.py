"""Tests of hbgear.plots: what is drawn matches the data, and the core stays matplotlib-free."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")

from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.markers import MarkerStyle  # noqa: E402

from hbgear import plots  # noqa: E402
from hbgear.model import preset  # noqa: E402
from hbgear.timedomain import (PhasePortrait, SweepOptions, SweepPoint, SweepResult,  # noqa: E402
                             phase_portrait, sweep)

import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
B = 1.0
FAST = SweepOptions(transient=50, transient_next=20, pmax=4)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _point(omega, state, poincare):
    poincare = np.asarray(poincare, dtype=float)
    lo = poincare.min() - 0.3 if poincare.size else np.nan
    hi = poincare.max() + 0.3 if poincare.size else np.nan
    return SweepPoint(omega, poincare.size if poincare.size <= 2 else 0, poincare, lo, hi,
                      state, np.zeros(2))


@pytest.fixture
def sweeps():
    """An up and a down sweep covering every impact state, one failed point included."""
    up = SweepResult([_point(1.2, 0, [1.5]), _point(1.3, 1, [0.4, 1.8]),
                      _point(1.4, 2, np.linspace(-1.5, 2.0, 7)), _point(1.5, 1, [0.7])], "up")
    down = SweepResult([_point(1.5, 1, [0.8]), _point(1.4, -1, []),
                        _point(1.3, 2, [-1.2, 0.3, 2.1]), _point(1.2, 0, [1.6])], "down")
    return [up, down]


def _poincare_collections(ax):
    return [c for c in ax.collections if c.get_gid() == "poincare"]


def _lines(ax, gid):
    return [ln for ln in ax.get_lines() if ln.get_gid() == gid]


def _marker_vertices(marker):
    m = MarkerStyle(marker)
    return m.get_path().transformed(m.get_transform()).vertices


def test_bifurcation_png_is_written(sweeps, tmp_path):
    ax = plots.bifurcation_diagram(sweeps, b=B, title="test")
    target = tmp_path / "new" / "folder" / "bif.png"
    path = plots.save(ax, target)
    assert path == str(target) and target.is_file()
    assert target.read_bytes()[:8] == PNG_MAGIC
    assert ax.get_title() == "test"
    assert "Omega" in ax.get_xlabel() and "lambda" in ax.get_ylabel()


def test_bifurcation_points_colours_and_markers(sweeps):
    ax = plots.bifurcation_diagram(sweeps, b=B)
    cols = _poincare_collections(ax)
    total = sum(np.size(p.poincare) for r in sweeps for p in r.points)
    assert sum(len(c.get_offsets()) for c in cols) == total == 16
    by_state = {}
    for res in sweeps:
        for p in res.points:
            key = (res.direction, p.impact_state)
            by_state.setdefault(key, []).extend((p.omega, v) for v in p.poincare)
    seen = set()
    for c in cols:
        xy = np.asarray(c.get_offsets())
        direction, state = c.get_label().split(": ")
        state = int(state)
        seen.add((direction, state))
        # every point of the collection is one of that sweep's points with that state
        np.testing.assert_allclose(sorted(map(tuple, xy)), sorted(by_state[(direction, state)]))
        face = c.get_facecolor()
        assert len(face) == 1
        np.testing.assert_allclose(face[0][:3], to_rgba(plots.IMPACT_COLORS[state])[:3])
        marker = plots.DIRECTION_MARKERS[direction]
        np.testing.assert_allclose(c.get_paths()[0].vertices, _marker_vertices(marker))
    assert seen == {k for k, v in by_state.items() if v}  # the failed point draws nothing
    assert {plots.IMPACT_COLORS[s] for s in (0, 1, 2)} == {"#2ca02c", "#1f77b4", "#d62728"}


def test_bifurcation_legend_backlash_and_extremes(sweeps):
    ax = plots.bifurcation_diagram(sweeps, b=B)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    for name in ("0: no impact", "1: single-sided", "2: double-sided", "sweep up", "sweep down"):
        assert name in texts
    levels = sorted(ln.get_ydata()[0] for ln in _lines(ax, "backlash"))
    assert levels == [-B, B]
    for ln in _lines(ax, "backlash"):
        assert ln.get_linestyle() == "--" and np.ptp(ln.get_ydata()) == 0
    lo = _lines(ax, "lam_min")
    assert len(lo) == 2 and len(_lines(ax, "lam_max")) == 2
    pts = sorted(sweeps[0].points, key=lambda p: p.omega)
    np.testing.assert_allclose(lo[0].get_xdata(), [p.omega for p in pts])
    np.testing.assert_allclose(lo[0].get_ydata(), [p.lam_min for p in pts])


def test_bifurcation_options_and_errors(sweeps):
    ax = plots.bifurcation_diagram(sweeps[0], show_extremes=False)
    assert not _lines(ax, "backlash") and not _lines(ax, "lam_min") and not _lines(ax, "lam_max")
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "sweep up" not in texts  # one direction: no marker legend
    _, ax2 = plt.subplots()
    assert plots.bifurcation_diagram(sweeps, ax=ax2) is ax2
    with pytest.raises(ValueError, match="non-empty"):
        plots.bifurcation_diagram([])
    with pytest.raises(ValueError, match="SweepResult"):
        plots.bifurcation_diagram(42)
    with pytest.raises(ValueError, match="b must be finite and > 0, got -1"):
        plots.bifurcation_diagram(sweeps, b=-1.0)


def test_real_sweep_plot(tmp_path):
    res = sweep(preset("spur1dof"), [0.6, 0.8, 1.0, 1.2], options=FAST)
    ax = res.plot(b=B)
    cols = _poincare_collections(ax)
    assert sum(len(c.get_offsets()) for c in cols) == sum(p.poincare.size for p in res.points)
    colour_of = {p.omega: to_rgba(plots.IMPACT_COLORS[p.impact_state]) for p in res.points}
    for c in cols:
        for x, _ in c.get_offsets():
            np.testing.assert_allclose(c.get_facecolor()[0], colour_of[x])
    path = plots.save(ax.figure, tmp_path / "sweep")  # no suffix: PNG
    assert path.endswith(".png") and Path(path).read_bytes()[:8] == PNG_MAGIC


def test_phase_portrait_hand_made(tmp_path):
    tau = np.linspace(0, 4 * np.pi, 201)
    pp = PhasePortrait(1.0, tau, 1.5 + np.cos(tau), -np.sin(tau), np.array([2.5, 2.5, 2.5]),
                       np.zeros(3), 1, B)
    ax = plots.phase_portrait(pp)
    (traj,) = _lines(ax, "trajectory")
    np.testing.assert_array_equal(traj.get_xdata(), pp.lam)
    np.testing.assert_array_equal(traj.get_ydata(), pp.dlam)
    (dots,) = _poincare_collections(ax)
    np.testing.assert_allclose(dots.get_offsets(), np.column_stack([pp.poincare_lam,
                                                                    pp.poincare_dlam]))
    assert dots.get_zorder() > traj.get_zorder()
    assert dots.get_sizes()[0] == plots.SECTION_SIZE  # periodic: large dots
    assert sorted(ln.get_xdata()[0] for ln in _lines(ax, "backlash")) == [-B, B]
    assert "P = 1" in ax.get_title()
    path = plots.save(ax, tmp_path / "pp.png")
    assert Path(path).read_bytes()[:8] == PNG_MAGIC


def test_phase_portrait_real():
    pp = phase_portrait(preset("spur1dof"), 0.6, transient=50, periods=8, samples_per_period=32)
    ax = pp.plot(title="spur")
    assert ax.get_title() == "spur"
    assert len(_poincare_collections(ax)[0].get_offsets()) == pp.poincare_lam.size == 9
    assert len(_lines(ax, "backlash")) == 2
    bad = PhasePortrait(1.0, np.zeros(3), np.zeros(3), np.zeros(4), np.zeros(1), np.zeros(1), 0)
    with pytest.raises(ValueError, match="same shape"):
        plots.phase_portrait(bad)
    ax = plots.phase_portrait(PhasePortrait(1.0, np.zeros(3), np.zeros(3), np.zeros(3),
                                            np.zeros(1), np.zeros(1), 0))
    assert not _lines(ax, "backlash") and "P = -" in ax.get_title()
    many = PhasePortrait(1.0, np.zeros(3), np.zeros(3), np.zeros(3), np.arange(40.0),
                         np.zeros(40), 0, B)
    (dots,) = _poincare_collections(plots.phase_portrait(many))
    assert dots.get_sizes()[0] == plots.SECTION_SIZE_DENSE < plots.SECTION_SIZE


def test_save_rejects_non_figures(tmp_path):
    with pytest.raises(ValueError, match="Figure or Axes"):
        plots.save("not a figure", tmp_path / "x.png")


def test_core_does_not_import_matplotlib():
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    code = ("import sys, hbgear, hbgear.timedomain, hbgear.model, hbgear.metrics, hbgear.cli; "
            "assert 'matplotlib' not in sys.modules, 'matplotlib imported'")
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
