"""One self-contained HTML page: the explorer's script and style and the data, inline.

The page loads nothing: its Content-Security-Policy forbids every source but the
inline script and style and ``data:`` images, so it works offline and keeps
working when the file is copied to another machine or mailed.
"""
from __future__ import annotations

import html
import json
import os
import sys
import time
from dataclasses import dataclass, field
from importlib import resources

from .sources import FRC, MAP, SWEEP, model_from_manifest, source_kind

STATIC = ("explorer.css", "plot.js", "explorer.js")   # the style, the drawing helpers, the pages
CSP = ("default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
       "img-src data: blob:")
# the package's version, from the parent package (always imported before its subpackages;
# importing it here would close an import cycle through its lazy public names)
__version__ = sys.modules[__name__.split(".")[0]].__version__
MAX_PAGE_BYTES = 20e6     # the page's size limit: the map's orbits shrink to stay under it


@dataclass
class ReportResult:
    """What :func:`write_report` wrote.

    Attributes
    ----------
    path : str
        The HTML file.
    kind : {"map", "frc", "sweep"}
    bytes : int
        Its size.
    orbits : int
        Orbits stored in the page (map pages; 0 otherwise).
    failed : int
        Precomputed cells whose orbit could not be solved (the page lists them).
    seconds, orbit_seconds : float
        Wall time of the whole report and of its orbits.
    notes : list of str
        What the page says about its data (e.g. a model that could not be rebuilt).
    success, status, message
    """

    path: str
    kind: str
    bytes: int
    orbits: int = 0
    failed: int = 0
    seconds: float = 0.0
    orbit_seconds: float = 0.0
    notes: list = field(default_factory=list)
    success: bool = True
    status: int = 0
    message: str = ""

    def to_dict(self):
        return dict(path=self.path, kind=self.kind, bytes=self.bytes, orbits=self.orbits,
                    failed=self.failed, seconds=self.seconds, orbit_seconds=self.orbit_seconds,
                    notes=list(self.notes), success=self.success, message=self.message)


def static_text(name):
    """The text of the package data file ``static/name``."""
    return resources.files("hbgear.report").joinpath("static", name).read_text(encoding="utf-8")


def _json_for_script(obj):
    """JSON that cannot end its ``<script>`` element early (``<`` written as ``\\u003c``)."""
    text = json.dumps(obj, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def render(data, title):
    """The HTML text of a page showing ``data``."""
    css, plot, js = (static_text(n) for n in STATIC)
    t = html.escape(title)
    return (f"<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<meta http-equiv=\"Content-Security-Policy\" content=\"{CSP}\">\n"
            f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<meta name=\"generator\" content=\"hbgear {__version__}\">\n"
            f"<title>{t}</title>\n<style>\n{css}\n</style>\n</head>\n<body>\n"
            f"<header><h1>{t}</h1><p id=\"subtitle\"></p></header>\n"
            f"<main id=\"app\"></main>\n"
            f"<script id=\"hbgear-data\" type=\"application/json\">{_json_for_script(data)}"
            f"</script>\n<script>\n{plot}\n</script>\n<script>\n{js}\n</script>\n"
            f"</body>\n</html>\n")


def _check_out(out):
    if not isinstance(out, (str, os.PathLike)) or not os.fspath(out):
        raise ValueError(f"out must be a file path, got {out!r}")
    out = os.fspath(out)
    if os.path.isdir(out):
        raise ValueError(f"out must be a file path, got the directory {out!r}")
    folder = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(folder):
        raise ValueError(f"out: the folder {folder!r} does not exist")
    return out


def _map(source, model, orbits, cells):
    from ..maps import load_map
    from ..maps.options import MapOptions
    from ..maps.store import read_manifest
    from .mapdata import map_data

    sm = load_map(source)
    manifest = read_manifest(source)
    notes = []
    options = MapOptions()
    if model is None:
        try:
            model, options = model_from_manifest(manifest)
        except (ValueError, TypeError) as err:
            notes.append(f"the model was not rebuilt ({err})")
    else:
        try:
            _, options = model_from_manifest(manifest)
        except (ValueError, TypeError):
            pass
    curves = manifest.get("curves") if isinstance(manifest.get("curves"), list) else None
    data, info = map_data(sm, model, options, orbits=orbits, cells=cells, curves=curves)
    data["notes"] = notes + data["notes"]
    data["system"] = getattr(model, "name", "")
    return data, info


def write_report(source, out, *, cells=None, orbits=None, model=None, title=None):
    """Write the explorer page of a map store, an FRC file or a sweep file.

    Parameters
    ----------
    source : str or os.PathLike
        A map store (``hbgear map --out STORE``), an FRC file (``hbgear frc --out
        FILE.json``, :meth:`hbgear.frc.FRCResult.save`) or a sweep file
        (``hbgear sweep --out FILE.json``).
    out : str or os.PathLike
        The HTML file to write.
    cells : str or list of dict, optional
        Map cells whose orbits the page must hold: ``"omega=1.5,alpha=0.2;..."``
        or ``[{"omega": 1.5, "alpha": 0.2}, ...]`` (the nearest grid cell each).
    orbits : int, optional
        Orbits precomputed besides ``cells`` (default
        :data:`~hbgear.report.mapdata.DEFAULT_ORBITS`): the label representatives,
        the metric extremes, the cells next to the bifurcations and a sub-grid.
    model : System, optional
        The map's model, when the store's cannot be rebuilt from its manifest
        (a model of one's own); default the store's.
    title : str, optional

    Returns
    -------
    ReportResult

    Raises
    ------
    ValueError
        A source that is none of the three, a bad ``out``, ``cells`` or ``orbits``,
        or ``cells``/``orbits`` given for a page that is not a map's.
    """
    from .curvedata import frc_data, sweep_data
    from .mapdata import DEFAULT_ORBITS

    t0 = time.perf_counter()
    kind = source_kind(source)
    out = _check_out(out)
    if kind != MAP and (cells is not None or orbits is not None):
        raise ValueError(f"cells and orbits apply to map stores, got a {kind} file {source!r}")
    if kind != MAP and model is not None:
        raise ValueError(f"model applies to map stores, got a {kind} file {source!r}")
    info = {}
    if kind == MAP:
        data, info = _map(source, model, DEFAULT_ORBITS if orbits is None else orbits, cells)
    elif kind == FRC:
        data = frc_data(source)
    else:
        data = sweep_data(source)
    name = os.path.basename(os.path.normpath(os.fspath(source)))
    if title is None:
        title = {MAP: "Design chart", FRC: "Frequency response", SWEEP: "Sweep"}[kind] + \
            f": {name}"
    data.update(source=name, version=__version__)
    text = render(data, str(title))
    tmp = out + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(tmp, out)
    size = os.path.getsize(out)
    notes = list(data.get("notes", []))
    msg = f"wrote {out} ({size / 1e6:.2f} MB)"
    if size > MAX_PAGE_BYTES:
        notes.append(f"the page is {size / 1e6:.1f} MB, over {MAX_PAGE_BYTES / 1e6:.0f} MB: "
                     "pass fewer orbits")
    return ReportResult(out, kind, size, orbits=info.get("orbits", 0), failed=info.get("failed", 0),
                        seconds=time.perf_counter() - t0,
                        orbit_seconds=info.get("orbit_seconds", 0.0), notes=notes, message=msg)


__all__ = ["ReportResult", "render", "write_report"]
