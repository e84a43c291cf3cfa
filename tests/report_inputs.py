"""The inputs of the explorer's tests, written by the command line as a user would:
a small map store, an FRC file and a sweep file (made once per session)."""
import contextlib
import io
import json

import numpy as np

from hbgear.cli import main

MAP_GRID = "1.25:1.7:6,0.1:0.45:5"   # 6 x 5 cells of miter7: 1/1, 0/1, 1/10 and QP, in ~1 s
FRC_ARGS = ["--preset", "spur1dof", "--omega", "0.3:2.0", "--harmonics", "5"]
SWEEP_ARGS = ["--preset", "miter7", "--set", "alpha=0.2", "--omega", "1.3:1.5:5"]
_MADE = {}


def _quiet(argv):
    with contextlib.redirect_stdout(io.StringIO()):
        return main(argv)


def inputs(tmp_path_factory):
    """``{"map": store, "frc": file, "sweep": file}``, made on first use."""
    if not _MADE:
        root = tmp_path_factory.mktemp("report_inputs")
        store, frc, sweep = root / "store", root / "frc.json", root / "sweep.json"
        assert _quiet(["map", "--preset", "miter7", "--plane", "omega:alpha", "--grid",
                       MAP_GRID, "--out", str(store), "--quiet"]) == 0
        assert _quiet(["frc", *FRC_ARGS, "--out", str(frc)]) == 0
        assert _quiet(["sweep", *SWEEP_ARGS, "--out", str(sweep)]) == 0
        _MADE.update(map=store, frc=frc, sweep=sweep)
    return dict(_MADE)


def page_data(path):
    """The data a page holds (its ``hbgear-data`` script element)."""
    text = open(path, encoding="utf-8").read()
    start = text.index('<script id="hbgear-data" type="application/json">')
    start = text.index(">", start) + 1
    return json.loads(text[start:text.index("</script>", start)])


def close(a, b, rtol=5e-6):
    """Page numbers (6 significant digits, None for NaN) against the store's."""
    a = np.array([np.nan if v is None else v for v in np.ravel(a)], dtype=float)
    b = np.asarray(b, dtype=float).ravel()
    same_nan = np.isnan(a) == np.isnan(b)
    ok = np.isnan(a) | (np.abs(a - b) <= rtol * np.maximum(1.0, np.abs(b)))
    return bool(np.all(same_nan) and np.all(ok))


__all__ = ["close", "inputs", "page_data"]
