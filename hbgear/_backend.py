"""The numerical backend: numba-compiled kernels, or the numpy/scipy fallback.

Every compiled path in hbgear (the switching DOP853 integrator and its grid
propagators, the compiled continuation step, the condensed AFT residual) asks
:func:`get_backend` whether to run compiled.  The answer is ``"numba"`` when numba
imports and ``"scipy"`` otherwise; the environment variable ``HBGEAR_NO_NUMBA=1``, or
:func:`set_backend`, forces the fallback.  Both paths give the same answers to the
tolerance asked for (the tests hold each kernel equal to its numpy reference).

The harmonic-balance residuals start in numpy in a fresh process and change to their
compiled kernels once these pay (:func:`use_compiled`): loading numba and its cached
kernels takes about 0.8 s, longer than a whole FRC of the gear in numpy, so a short run
never loads numba and a long one loses at most that much.

Kernels are plain Python that numba compiles on first use (:func:`jit_functions`),
with numba's on-disk cache, so ``import hbgear`` compiles nothing.  numba keys a
cached function on its own source file only; a kernel that calls another module's
functions inlines them, so :func:`invalidate_stale_cache` drops a module's cache when
any of the sources it depends on changed.
"""
from __future__ import annotations

import importlib.util
import os
import sys

BACKENDS = ("numba", "scipy")
_STATE = {"backend": None, "numpy_calls": 0}
# numpy evaluations a process makes where a compiled kernel could serve, before it loads
# numba's kernels: 1000 condensed exact-AFT residuals of the gear (two evaluations each,
# 0.37 ms in numpy against 0.05 ms compiled), about two FRCs of the gear or 0.8 s of their
# work in numpy, what loading numba and the cached kernels costs (0.8 s; BENCHMARKS.md,
# start-up).  A run that needs fewer never pays numba's start; one that needs more pays
# at most about twice the least it could have (the ski-rental rule).
COMPILE_AFTER = 2000
STAMP_SUFFIX = ".sha256"   # <module>.sha256 in the module's __pycache__: hash of its sources


def numba_available():
    """Whether numba can be imported (found on the path, without importing it; an entry
    ``sys.modules["numba"] = None`` blocks it, as it blocks the import)."""
    if "numba" in sys.modules:
        return sys.modules["numba"] is not None
    try:
        return importlib.util.find_spec("numba") is not None
    except (ImportError, ValueError):
        return False


def get_backend():
    """The active backend name, ``"numba"`` or ``"scipy"``."""
    if _STATE["backend"] is None:
        wanted = "scipy" if os.environ.get("HBGEAR_NO_NUMBA", "") not in ("", "0") else "numba"
        _STATE["backend"] = wanted if numba_available() else "scipy"
    return _STATE["backend"]


def set_backend(name):
    """Select ``"numba"`` (compiled kernels) or ``"scipy"`` (the numpy/scipy fallback).

    Raises
    ------
    ValueError
        For an unknown name, or ``"numba"`` where numba cannot be imported.
    """
    if name not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {name!r}")
    if name == "numba" and not numba_available():
        raise ValueError("backend 'numba' needs numba, which is not installed "
                         "(pip install numba)")
    _STATE["backend"] = name
    return name


def use_compiled():
    """Whether a function with both forms runs its compiled kernel now (else its numpy form).

    No with the ``scipy`` backend.  With ``numba``: yes once numba is loaded in this process
    (any kernel loaded it: the others then come from numba's cache in milliseconds), or once
    this process has answered no :data:`COMPILE_AFTER` times; each no counts one numpy
    evaluation.  The two forms agree to rounding (the tests hold every kernel to its numpy
    form), so the answer moves the numbers by rounding only; :func:`compile_now` makes a long
    run start compiled.
    """
    if get_backend() != "numba":
        return False
    if sys.modules.get("numba") is not None or _STATE["numpy_calls"] >= COMPILE_AFTER:
        return True
    _STATE["numpy_calls"] += 1
    return False


def compile_now():
    """Answer yes to every later :func:`use_compiled` (with the numba backend): for runs long
    enough that the kernels pay from the start, such as a map's rows."""
    _STATE["numpy_calls"] = max(_STATE["numpy_calls"], COMPILE_AFTER)


def source_digest(paths):
    """SHA-256 of the files ``paths``, in order."""
    import hashlib              # (here: only a kernel's first load needs it, not a cold start)
    h = hashlib.sha256()
    for path in paths:
        with open(path, "rb") as fh:
            h.update(fh.read())
    return h.hexdigest()


def invalidate_stale_cache(module_file, sources):
    """Drop numba's on-disk cache of the kernel module ``module_file`` when any of
    ``sources`` (its own file and every file whose functions it inlines) changed.

    The hash of ``sources`` is kept next to the cache, in
    ``__pycache__/<module>.sha256``; a read-only install is left alone (numba then
    compiles in memory).
    """
    import glob
    here = os.path.dirname(os.path.abspath(module_file))
    name = os.path.splitext(os.path.basename(module_file))[0]
    digest = source_digest(sources)
    cache = os.path.join(here, "__pycache__")
    stamp = os.path.join(cache, name + STAMP_SUFFIX)
    try:
        with open(stamp) as fh:
            if fh.read().strip() == digest:
                return False
    except OSError:
        pass
    try:
        for f in glob.glob(os.path.join(cache, name + ".*.nb[ic]")):
            os.remove(f)
        os.makedirs(cache, exist_ok=True)
        with open(stamp, "w") as fh:
            fh.write(digest)
    except OSError:
        pass
    return True


def jit_functions(module, names, sources=()):
    """Compile the functions ``names`` of ``module`` with numba, in place.

    numba resolves globals when a function compiles, so a kernel's helpers must be
    replaced by their jitted versions in the module namespace before the kernel that
    calls them compiles: ``names`` are jitted in order, and a module whose kernels
    call another module's must be jitted after it.  ``sources`` are the files the
    module's cache depends on besides its own.
    """
    import numba

    invalidate_stale_cache(module.__file__, [module.__file__, *sources])
    jit = numba.njit(cache=True, nogil=True)
    for name in names:
        setattr(module, name, jit(getattr(module, name)))
    return module


__all__ = ["BACKENDS", "COMPILE_AFTER", "compile_now", "get_backend", "invalidate_stale_cache",
           "jit_functions", "numba_available", "set_backend", "use_compiled"]
