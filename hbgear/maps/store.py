"""The output store of a map: one ``.npz`` file per finished row plus a manifest.

Layout of a store directory::

    manifest.json        the plane (names and grids), method, direction, model, options
    row_000000.npz       row 0 (written as soon as it is finished)
    ...
    curves.json          the boundary curves (``state_map(..., curves=True)``), if any

Every file is written to a temporary name in the same directory and moved
into place with :func:`os.replace`, which is atomic on POSIX and Windows: an
interruption (even ``kill -9``) leaves either the whole row or none of it.

The manifest's ``"checksums"`` records the SHA-256 of every row file when it is
written.  A resume verifies each stored row against it (and that it loads):
a row damaged later (truncated, overwritten, copied in part) is recomputed, and
the resume says which.  A store written before the checksums (or a row whose
checksum did not reach the manifest) is verified by loading the row.
A resume with a different plane, method, model or options is refused; a store
The curves' SHA-256 is the ``"curves"`` entry of ``"checksums"``; a store without
curves (written before them) loads with none.  A store
written under the old method names (``cpnf``, ``hb``) or the old builder
``hbgear.model.seed003.seed003_system`` resumes under the new ones.
"""
from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
import zipfile
import zlib

import numpy as np

from .options import method_name

MANIFEST = "manifest.json"
ROW_PATTERN = "row_{:06d}.npz"
CURVES = "curves.json"    # the map's boundary curves (hbgear.maps.curves), when computed;
CURVES_KEY = "curves"     # its SHA-256 is the checksums' entry of this key
FORMAT_VERSION = 1
CHECKSUMS = "checksums"   # manifest key: {row index: SHA-256 hex of its file}, not compared
                          # on resume (it grows as rows are written)
CHECKSUM_CHUNK = 1 << 20  # bytes read at a time when hashing a row file
# what a damaged .npz raises on np.load or on reading an array: a truncated or garbled zip
# (BadZipFile, EOFError, zlib.error), a short read (OSError), a bad array header (ValueError)
ROW_LOAD_ERRORS = (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError, zlib.error)
# MapOptions fields added since a store may have been written, as their default's repr
# (the last fields of MapOptions, in order): a store written before them resumes
ADDED_OPTION_FIELDS = ("observed=False",)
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
    opts = found.get("options")
    if isinstance(opts, str):      # fields added to MapOptions since, at their defaults
        for tail in ADDED_OPTION_FIELDS:
            name = tail.split("=")[0] + "="
            if opts.startswith("MapOptions(") and opts.endswith(")") and name not in opts:
                opts = opts[:-1] + ", " + tail + ")"
        found["options"] = opts
    return found


def file_sha256(path):
    """The SHA-256 hex digest of the file at ``path``."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(CHECKSUM_CHUNK), b""):
            h.update(chunk)
    return h.hexdigest()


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
        self._manifest = dict(expected)
        self.checksums = {}
        if exists and resume:
            try:
                with open(mpath) as fh:
                    found = _current_names(json.load(fh))
            except (OSError, ValueError) as err:
                raise ValueError(f"cannot resume store {self.path!r}: its {MANIFEST} is "
                                 f"unreadable ({err})") from None
            stored = found.pop(CHECKSUMS, None)
            diff = sorted(k for k in set(found) | set(expected) if found.get(k) != expected.get(k))
            if diff:
                raise ValueError(f"cannot resume store {self.path!r}: it differs in {diff}")
            if isinstance(stored, dict):
                self.checksums = {str(k): str(v) for k, v in stored.items()}
        os.makedirs(self.path, exist_ok=True)
        if exists and overwrite:
            for name in os.listdir(self.path):
                if name.startswith("row_") and name.endswith(".npz"):
                    os.remove(os.path.join(self.path, name))
        if not (exists and resume):
            self._write_manifest()

    def _write_manifest(self):
        text = json.dumps(dict(self._manifest, **{CHECKSUMS: self.checksums}), indent=1).encode()
        _atomic_write(os.path.join(self.path, MANIFEST), lambda fh: fh.write(text))

    def row_path(self, i):
        return os.path.join(self.path, ROW_PATTERN.format(i))

    def has(self, i):
        return os.path.exists(self.row_path(i))

    def write(self, i, row):
        """Write row ``i`` atomically and record its SHA-256 in the manifest."""
        arrays = {k: np.asarray(v) for k, v in row.items()}
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        data = buf.getvalue()
        _atomic_write(self.row_path(i), lambda fh: fh.write(data))
        self.checksums[str(int(i))] = hashlib.sha256(data).hexdigest()
        self._write_manifest()

    def write_curves(self, curves):
        """Write the map's curves (:mod:`hbgear.maps.curves`) atomically, with their SHA-256."""
        data = json.dumps(curves).encode()
        _atomic_write(os.path.join(self.path, CURVES), lambda fh: fh.write(data))
        self.checksums[CURVES_KEY] = hashlib.sha256(data).hexdigest()
        self._write_manifest()

    def read_curves(self):
        """``(curves, problem)``: the stored curves ([] for a store without them), and None
        or what is wrong with the file (a checksum mismatch, or a file that does not load)."""
        path = os.path.join(self.path, CURVES)
        if not os.path.exists(path):
            return [], None
        want = self.checksums.get(CURVES_KEY)
        if want is not None and file_sha256(path) != want:
            return [], "curves.json: checksum mismatch"
        try:
            with open(path) as fh:
                return json.load(fh), None
        except (OSError, ValueError) as err:
            return [], f"curves.json does not load ({err})"

    def read(self, i):
        """Row ``i`` as a dict of arrays (raises on a damaged file: see :meth:`check`)."""
        with np.load(self.row_path(i), allow_pickle=False) as z:
            return {k: z[k] for k in z.files}

    def check(self, i):
        """Verify row ``i``: ``(row, problem)``.

        Returns
        -------
        row : dict or None
            The row's arrays when the file is present, matches its recorded
            checksum (if any) and loads; else None.
        problem : str or None
            None for a sound row, ``"missing"``, or what is wrong with the file
            (a checksum mismatch, or the error that loading it raised).
        """
        path = self.row_path(i)
        if not os.path.exists(path):
            return None, "missing"
        want = self.checksums.get(str(int(i)))
        if want is not None:
            try:
                got = file_sha256(path)
            except OSError as err:
                return None, f"unreadable ({err})"
            if got != want:
                return None, f"checksum mismatch (SHA-256 {got[:12]}..., recorded {want[:12]}...)"
        try:
            return self.read(i), None
        except ROW_LOAD_ERRORS as err:
            return None, f"does not load ({type(err).__name__}: {err})"


def read_manifest(path):
    with open(os.path.join(os.fspath(path), MANIFEST)) as fh:
        return json.load(fh)


__all__ = ["RowStore", "file_sha256", "manifest", "read_manifest"]
