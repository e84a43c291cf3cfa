"""What a report reads: a map store, an FRC file or a sweep file, and the model of a store.

A map store's manifest (:mod:`hbgear.maps.store`) names the model's builder
(``"module.function"``) and holds the ``repr`` of its parameters and of the
map's options.  :func:`model_from_manifest` rebuilds both without ``eval``:
the ``repr`` is parsed with :mod:`ast` and only literals and calls of the
package's own parameter and option dataclasses are accepted.
"""
from __future__ import annotations

import ast
import dataclasses
import importlib
import json
import os

MAP = "map"
FRC = "frc"
SWEEP = "sweep"
KINDS = (MAP, FRC, SWEEP)

# the modules whose dataclasses a manifest's repr may call (parameters and options)
TRUSTED_MODULES = ("hbgear.model", "hbgear.model.builder", "hbgear.maps", "hbgear.shooting",
                   "hbgear.continuation", "hbgear.frc", "hbgear.solve", "hbgear.timedomain")
_LITERAL_NAMES = {"nan": float("nan"), "inf": float("inf"), "True": True, "False": False,
                  "None": None}


def source_kind(source):
    """``"map"``, ``"frc"`` or ``"sweep"``: what the path ``source`` holds.

    Raises
    ------
    ValueError
        ``source`` does not exist, or is none of the three.
    """
    from ..maps.store import MANIFEST

    if not isinstance(source, (str, os.PathLike)):
        raise ValueError(f"source must be a path (a map store, an FRC or a sweep file), "
                         f"got {source!r}")
    path = os.fspath(source)
    if os.path.isdir(path):
        if os.path.isfile(os.path.join(path, MANIFEST)):
            return MAP
        raise ValueError(f"source {path!r} is a directory without {MANIFEST}: not a map store")
    if not os.path.isfile(path):
        raise ValueError(f"source {path!r} does not exist")
    if path.lower().endswith(".csv"):
        raise ValueError(f"source {path!r} is a CSV file, which holds no harmonics or section "
                         "points: write the FRC or sweep as JSON (--out FILE.json)")
    obj = read_json(path)
    if isinstance(obj, dict) and obj.get("format") == "hbgear-frc":
        return FRC
    if isinstance(obj, dict) and isinstance(obj.get("points"), list):
        return SWEEP
    if isinstance(obj, list) and obj and isinstance(obj[0], dict) and "poincare" in obj[0]:
        return SWEEP        # the rows of ``hbgear sweep --json``
    raise ValueError(f"source {path!r} is neither a map store, an FRC file (hbgear frc --out "
                     "FILE.json) nor a sweep file (hbgear sweep --out FILE.json)")


def read_json(path):
    """The JSON object in ``path`` (ValueError naming the file when it is not JSON)."""
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise ValueError(f"source {os.fspath(path)!r} is not a readable JSON file ({err})") \
            from None


def _trusted_class(name):
    for modname in TRUSTED_MODULES:
        obj = getattr(importlib.import_module(modname), name, None)
        if isinstance(obj, type) and dataclasses.is_dataclass(obj):
            return obj
    raise ValueError(f"the repr calls {name!r}, which is not a parameter or option class "
                     "of the package")


def _evaluate(node):
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.Name) and node.id in _LITERAL_NAMES:
        return _LITERAL_NAMES[node.id]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _evaluate(node.operand)
        return -v if isinstance(node.op, ast.USub) else +v
    if isinstance(node, (ast.Tuple, ast.List)):
        items = [_evaluate(e) for e in node.elts]
        return tuple(items) if isinstance(node, ast.Tuple) else items
    if isinstance(node, ast.Dict):
        return {_evaluate(k): _evaluate(v) for k, v in zip(node.keys, node.values)}
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        cls = _trusted_class(node.func.id)
        args = [_evaluate(a) for a in node.args]
        kwargs = {k.arg: _evaluate(k.value) for k in node.keywords}
        return cls(*args, **kwargs)
    raise ValueError(f"the repr holds an expression that is not a literal: {ast.dump(node)[:80]}")


def parse_repr(text):
    """The object whose ``repr`` is ``text`` (literals and the package's dataclasses only)."""
    try:
        tree = ast.parse(str(text), mode="eval")
    except SyntaxError as err:
        raise ValueError(f"cannot parse the repr {str(text)[:80]!r}: {err}") from None
    return _evaluate(tree.body)


def model_from_manifest(m):
    """``(model, options)``: the System and MapOptions a store was computed with.

    Raises
    ------
    ValueError
        The builder is not importable or the parameters or options do not parse.
    """
    model = m.get("model") or {}
    path = str(model.get("builder", ""))
    modname, _, fname = path.rpartition(".")
    if not modname.startswith("hbgear."):
        raise ValueError(f"the store's builder {path!r} is not one of the package's: pass the "
                         "model to the report")
    try:
        builder = getattr(importlib.import_module(modname), fname)
    except (ImportError, AttributeError):
        raise ValueError(f"the store's builder {path!r} cannot be imported") from None
    params = parse_repr(model.get("params", ""))
    options = parse_repr(m.get("options", "MapOptions()"))
    return builder(params), options


__all__ = ["FRC", "KINDS", "MAP", "SWEEP", "model_from_manifest", "parse_repr", "read_json",
           "source_kind"]
