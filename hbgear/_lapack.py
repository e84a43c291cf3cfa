"""LAPACK's ``gesv`` and ``geev`` for the small dense systems of the solvers, through the
cheapest wrapper at hand.

Both :mod:`numpy.linalg` and scipy's direct LAPACK wrappers call the same routines, and
give the same numbers (bitwise, on the tests' random systems); scipy's cost less per
call at the sizes of a continuation (a few microseconds), but importing ``scipy.linalg``
costs about 0.2 s, more than all the linear algebra of a short FRC.  So these functions
use scipy's wrappers where ``scipy.linalg`` is loaded already (a process that runs
numba's kernels has it: numba loads it), and :mod:`numpy.linalg` otherwise; they never
import scipy themselves.
"""
from __future__ import annotations

import sys

import numpy as np

_SCIPY = []     # (dgesv, dgeev) once scipy.linalg is loaded


def _scipy():
    if not _SCIPY and sys.modules.get("scipy.linalg") is not None:
        from scipy.linalg.lapack import dgeev, dgesv
        _SCIPY.append((dgesv, dgeev))
    return _SCIPY[0] if _SCIPY else None


def solve(A, b):
    """The solution of ``A x = b`` (A (n, n), b (n,), float), LAPACK's ``dgesv``.

    Raises
    ------
    numpy.linalg.LinAlgError
        Where LAPACK meets a zero pivot (as :func:`numpy.linalg.solve`).
    """
    fns = _scipy()
    if fns is None:
        return np.linalg.solve(A, b)
    x, info = fns[0](A, b)[2:]
    if info > 0:
        raise np.linalg.LinAlgError("Singular matrix")
    if info < 0:                                   # a bad argument: numpy's own message
        return np.linalg.solve(A, b)
    return x


def eigvals(A):
    """Eigenvalues of the real square matrix ``A`` (LAPACK's ``dgeev``), complex array."""
    fns = _scipy()
    if fns is not None:
        wr, wi, _, _, info = fns[1](A, compute_vl=0, compute_vr=0)
        if info == 0:
            return wr + 1j * wi
    return np.linalg.eigvals(A).astype(complex, copy=False)


__all__ = ["eigvals", "solve"]
