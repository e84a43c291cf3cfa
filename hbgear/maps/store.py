"""The output store of a map: one ``.npz`` file per finished row plus a manifest.

Layout of a store directory::

    manifest.json        the plane (names and grids), method, direction, model, options
    row_000000.npz       row 0 (written as soon as it is finished)
    ...

Every file is written to a temporary name in the same directory and moved
into place with :func:`os.replace`, which is atomic on POSIX and Windows: an
interruption (even ``kill -9``) leaves either the whole row or none of it.
A resume with a different plane, method, model or options is refused; a store
written under the old method names (``cpnf``, ``hb``) or the old builder
``hbgear.model.seed003.seed003_system`` resumes under the new ones.
"""
from __future__ import annotations

import json
import os
import tempfile

import numpy as np

from .options import method_name

MANIFEST = "manifest.json"
ROW_PATTERN = "row_{:06d}.npz"
FORMAT_VERSION = 1
# builders renamed since a store may have been written: old -> new
BUILDER_ALIASES = {"hbgear.model.seed003.seed003_system": "hbgear.model.bevel.bevel_system"}


def manifest(task0, xgrid, ygrid):
    """The manifest dict of a map (what a resume must match)."""
    return dict(format=FORMAT_VERSION, x=[task0.xname, [float(v) for v in xgrid]],
                y=[task0.yname, [float(v) for v in ygrid]], method=task0.method,
                direction=task0.direction,
                model=dict(builder=f"{task0.builder.__module__}.{task0.builder.__qualname__}",
                           params=repr(task0.params)),
                options=repr(task0.options))


def _current_names(found):
    """A stored manifest with the old method and builder names replaced by the new ones."""
    found = dict(found)
    if isinstance(found.get("method"), str):
        try:
            found["method"] = method_name(found["method"])
        except ValueError:
            pass
    model = found.get("model")
    if isinstance(model, dict) and model.get("builder") in BUILDER_ALIASES:
        found["model"] = dict(model, builder=BUILDER_ALIASES[model["builder"]])
    return found


def _atomic_write(path, write):
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp_", dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


class RowStore:
    """A directory of finished rows.

    Parameters
    ----------
    path : str or os.PathLike
    expected : dict
        The manifest of the map to compute.
    resume, overwrite : bool
        An existing store is resumed (its manifest must equal ``expected``),
        or with ``overwrite`` its rows are deleted; with neither it raises.
    """

    def __init__(self, path, expected, resume=False, overwrite=False):
        if resume and overwrite:
            raise ValueError("resume and overwrite are exclusive, got both True")
        self.path = os.fspath(path)
        mpath = os.path.join(self.path, MANIFEST)
        if os.path.isfile(self.path):
            raise ValueError(f"store must be a directory, got the file {self.path!r}")
        exists = os.path.exists(mpath)
        if exists and not (resume or overwrite):
            raise ValueError(f"store {self.path!r} exists: pass resume=True or overwrite=True")
        if exists and resume:
            with open(mpath) as fh:
                found = _current_names(json.load(fh))
            diff = sorted(k for k in set(found) | set(expected) if found.get(k) != expected.get(k))
            if diff:
                raise ValueError(f"cannot resume store {self.path!r}: it differs in {diff}")
        os.makedirs(self.path, exist_ok=True)
        if exists and overwrite:
            for name in os.listdir(self.path):
                if name.startswith("row_") and name.endswith(".npz"):
                    os.remove(os.path.join(self.path, name))
        if not (exists and resume):
            text = json.dumps(expected, indent=1).encode()
            _atomic_write(mpath, lambda fh: fh.write(text))

    def row_path(self, i):
        return os.path.join(self.path, ROW_PATTERN.format(i))

    def has(self, i):
        return os.path.exists(self.row_path(i))

    def write(self, i, row):
        arrays = {k: np.asarray(v) for k, v in row.items()}
        _atomic_write(self.row_path(i), lambda fh: np.savez(fh, **arrays))

    def read(self, i):
        with np.load(self.row_path(i), allow_pickle=False) as z:
            return {k: z[k] for k in z.files}


def read_manifest(path):
    with open(os.path.join(os.fspath(path), MANIFEST)) as fh:
        return json.load(fh)


__all__ = ["RowStore", "manifest", "read_manifest"]
