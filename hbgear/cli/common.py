"""What every ``hbgear`` sub-command shares: the model from ``--preset``/``--set``, the
ranges, the common options, and the JSON/CSV output."""
from __future__ import annotations

import csv
import json
import sys

import numpy as np

from ..errors import HbgearError
from ..model import DEFAULT_PRESET, PRESET_ALIASES, PRESETS, preset_name, preset_params
from ..model.params import check_omega


class CliError(ValueError, HbgearError):
    """A bad command-line value (a ValueError, and an HbgearError); reported as ``hbgear: error: ...`` with exit code 2."""


def parse_value(text):
    """``--set`` values: JSON literals (numbers, lists, true/false) or plain strings."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def parse_sets(items):
    """``["alpha=0.2", "b=1"]`` -> ``{"alpha": 0.2, "b": 1.0}``."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise CliError(f"--set expects key=value, got {item!r}")
        key, value = item.split("=", 1)
        key = key.strip()
        if not key:
            raise CliError(f"--set expects key=value, got {item!r}")
        value = parse_value(value.strip())
        if isinstance(value, list):
            value = tuple(tuple(v) if isinstance(v, list) else v for v in value)
        elif isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        out[key] = value
    return out


def parse_range(text, name="--omega", need_count=True):
    """``lo:hi:n`` (inclusive, n points) -> array; ``lo:hi`` when ``need_count`` is False."""
    parts = text.split(":")
    try:
        if need_count:
            if len(parts) != 3:
                raise ValueError
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        else:
            if len(parts) != 2:
                raise ValueError
            lo, hi, n = float(parts[0]), float(parts[1]), 2
    except ValueError:
        form = "lo:hi:n" if need_count else "lo:hi"
        raise CliError(f"{name} must be written {form}, got {text!r}") from None
    if not np.isfinite(lo) or not np.isfinite(hi):
        raise CliError(f"{name} bounds must be finite, got {text!r}")
    if n < 1 or (n > 1 and not hi > lo):
        raise CliError(f"{name} must have lo < hi and n >= 1, got {text!r}")
    if n == 1 and hi != lo:
        raise CliError(f"{name} with n = 1 needs lo == hi, got {text!r}")
    if need_count:
        return np.linspace(lo, hi, n)
    return lo, hi


def load_model_file(path):
    """The ``model`` function of the Python file ``path``: ``model(**params)`` returns a
    System (built with :func:`hbgear.model.build`); ValueError when the file is missing,
    fails to import or defines no callable ``model``."""
    import importlib.util
    import os
    if not os.path.isfile(path):
        raise CliError(f"--model file {path!r} does not exist")
    name = "_hbgear_user_model_" + "".join(c if c.isalnum() else "_" for c in
                                            os.path.splitext(os.path.basename(path))[0])
    found = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(found)
    try:
        found.loader.exec_module(module)
    except Exception as err:
        raise CliError(f"--model file {path!r} failed to load: {type(err).__name__}: {err}") from None
    fn = getattr(module, "model", None)
    if not callable(fn):
        raise CliError(f"--model file {path!r} defines no function model(**params) returning "
                       f"a System")
    return fn


def user_model(path, sets):
    """The System of ``model(**sets)`` from the file ``path`` (:func:`load_model_file`),
    with the parameters ``sets`` validated by the model's own parameter set."""
    from ..model import System
    fn = load_model_file(path)
    system = fn()
    if not isinstance(system, System):
        raise CliError(f"model() of {path!r} must return a System, got {type(system).__name__}")
    if sets:
        if system.params is None or system.builder is None:
            raise CliError(f"the model of {path!r} has no parameters to --set "
                           f"(build it with hbgear.model.build)")
        system = system.replace(**sets)
    return system


def build_model(args):
    """The System and the frequency ``omega`` (or None) from ``--preset``/``--model`` and
    ``--set``."""
    sets = parse_sets(args.set)
    omega = sets.pop("omega", None)
    if omega is not None:
        omega = check_omega(omega)
    if getattr(args, "model", None):
        system = user_model(args.model, sets)
        args.preset = system.name
        return system, omega
    builder, _ = PRESETS[preset_name(args.preset)]
    params = preset_params(args.preset).replace(**sets)
    return builder(params), omega


def print_json(obj):
    sys.stdout.write(json.dumps(obj, indent=None if isinstance(obj, list) else 1) + "\n")


def save(obj, path, rows=None):
    if path.endswith(".csv") and rows:
        with open(path, "w", newline="") as fh:
            fields = list(dict.fromkeys(k for row in rows for k in row))   # every row's keys
            writer = csv.DictWriter(fh, fieldnames=fields)
            writer.writeheader()
            for row in rows:
                writer.writerow({k: (json.dumps(v) if isinstance(v, list) else v) for k, v in row.items()})
    else:
        with open(path, "w") as fh:
            json.dump(obj, fh, indent=1)


def add_common(parser):
    names = [n for n in PRESETS if n not in PRESET_ALIASES]
    aliases = ", ".join(f"{old} = {new}" for old, new in PRESET_ALIASES.items())
    parser.add_argument("--preset", default=DEFAULT_PRESET, choices=names + list(PRESET_ALIASES),
                        metavar="{" + ",".join(names) + "}",
                        help=f"parameter preset (default: {DEFAULT_PRESET}); the old names are "
                             f"aliases: {aliases}")
    parser.add_argument("--model", metavar="FILE.py",
                        help="a Python file whose model(**params) returns a System built with "
                             "hbgear.model.build (in place of --preset); --set sets its parameters")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="override a parameter (repeatable); keys are the preset's (or the "
                             "--model's) field names and omega")
    parser.add_argument("--json", action="store_true", help="print a JSON result on stdout and nothing else")
    parser.add_argument("--out", metavar="FILE", help="save the result (JSON, or CSV for .csv)")
    parser.add_argument("--rtol", type=float, default=1e-10, help="integrator relative tolerance")


def state_names(system):
    """The column names of a state: the coordinates and their velocities (``x1 ... x1' ...``)."""
    return list(system.dof_names) + [d + "'" for d in system.dof_names]


def state_rows(system, tau, x):
    """Rows ``{tau, x1, ..., x1', ...}`` of a sampled trajectory, for :func:`save` as CSV."""
    names = state_names(system)
    return [dict(tau=float(t), **{k: float(v) for k, v in zip(names, xi)}) for t, xi in zip(tau, x)]
