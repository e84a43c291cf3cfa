"""The mesh force and the dynamic load coefficient of :mod:`hbgear.metrics`: the dead zone
of the element table and the maximum of the load, refined between samples by the
interpolating polynomial of a stencil around each of the largest sample maxima."""
from __future__ import annotations

import numpy as np

from .._backend import get_backend, use_compiled
from ..model.elements import KINDS as _ELEMENT_KINDS
from . import _load_kernel
from ._load_kernel import PEAK_CANDIDATES, PEAK_HALF_WIDTHS, PEAK_TIE, UNIFORM_TOL  # noqa: F401
from .signal import _scalar

_DEAD_ZONE = _ELEMENT_KINDS["deadzone"]   # the mesh force's characteristic, from the element table


# ---------------------------------------------------------------- dead zone / load
def dead_zone(lam, b):
    """Backlash dead-zone function, vectorised.

    .. math::

        f(\\lambda) = \\begin{cases} \\lambda - b & \\lambda > b \\\\
        0 & |\\lambda| \\le b \\\\ \\lambda + b & \\lambda < -b \\end{cases}

    ``lam``: array_like of any shape; returns an array of the same shape.  This is
    the ``"deadzone"`` kind's ``g`` of the element table (:mod:`hbgear.model.elements`).
    """
    b = _scalar("b", b)
    return _DEAD_ZONE.g(lam, b)


def _polynomial_max(coef, lo, hi):
    """Largest value of the polynomial ``coef`` (highest power first, degree <= 4) at its
    stationary points in ``(lo, hi)``; ``-inf`` if there are none
    (:func:`hbgear.metrics._load_kernel.polynomial_max`: a cubic's largest real root by
    Newton's method from above its Cauchy bound, then the deflated quadratic)."""
    return float(_load_kernel.polynomial_max(np.asarray(coef, dtype=float), lo, hi))


# the stencil's scaled instants when the samples are uniform, -1 .. 1, and the inverse of
# their Vandermonde matrix (the interpolant's coefficients are then one product)
_UNIFORM_NODES = {w: np.linspace(-1.0, 1.0, 2 * w + 1).tolist() for w in PEAK_HALF_WIDTHS}
_UNIFORM_INVERSE = {w: np.linalg.inv(np.vander(np.linspace(-1.0, 1.0, 2 * w + 1)))
                    for w in PEAK_HALF_WIDTHS}


def _peak(tau, y, regime, i):
    """Refined maximum of samples ``y`` (shape (N,), periodic) near index ``i``.

    A quartic (else a parabola) through the stencil around ``i`` is maximised
    on ``[t_{i-1}, t_{i+1}]``, provided the stencil lies in one contact regime.
    (Scalar arithmetic on the few samples of a stencil: it runs for every orbit of a map.)
    """
    n, span = tau.size - 1, float(tau[-1] - tau[0])
    t_i = float(tau[i])
    for w in PEAK_HALF_WIDTHS:
        j = range(i - w, i + w + 1)
        k = [m % n for m in j]
        r0 = regime[k[w]]
        if any(regime[m] != r0 for m in k):
            continue
        t = [float(tau[km]) + span * (jm // n) - t_i for jm, km in zip(j, k)]
        scale = max(abs(t[0]), abs(t[-1]))
        ts = [v / scale for v in t]
        yk = y[k]
        if max(abs(a - b) for a, b in zip(ts, _UNIFORM_NODES[w])) <= UNIFORM_TOL:
            coef = (_UNIFORM_INVERSE[w] @ yk).tolist()
        else:                                           # the interpolant of the 2w + 1 points
            coef = np.linalg.solve(np.vander(np.array(ts)), yk).tolist()
        return max(float(y[i]), _polynomial_max(coef, ts[w - 1], ts[w + 1]))
    return float(y[i])


def _dlc(tau, lam, dlam, k, b, xi_h, f_m):
    """Dynamic load coefficient, maximum refined between samples (compiled where numba is in
    use: :mod:`hbgear.metrics._load_kernel`, the same arithmetic)."""
    fn = _kernel() if use_compiled() else None
    if fn is not None and np.ndim(tau) == 1:
        tau = np.ascontiguousarray(tau, dtype=float)
        kk = np.full(tau.shape, float(k)) if np.ndim(k) == 0 else np.ascontiguousarray(k, float)
        return fn(tau, np.ascontiguousarray(lam, dtype=float),
                  np.ascontiguousarray(dlam, dtype=float), kk, float(b), float(xi_h),
                  _UNIFORM_INVERSE[2], _UNIFORM_INVERSE[1]) / f_m
    return _refined_max(tau, *_load_samples(lam, dlam, k, b, xi_h)) / f_m


_KERNEL = []


def _kernel():
    """The numba-compiled :func:`hbgear.metrics._load_kernel.refined_max` (compiled, or
    loaded from numba's cache, once), or None without numba (or with the ``scipy``
    backend)."""
    if get_backend() != "numba":
        return None
    if not _KERNEL:
        from .._backend import jit_functions
        jit_functions(_load_kernel, ("_quadratic_roots", "real_roots", "polynomial_max", "peak",
                                     "refined_max"))
        _KERNEL.append(_load_kernel.refined_max)
    return _KERNEL[0]


def _dlc_rows(tau, lam, dlam, k, b, xi_h, f_m):
    """:func:`_dlc` of every row of the sample arrays (m, N): the array operations once for
    all rows, the peak refinement row by row."""
    load, a, is_max, regime = _load_samples(lam, dlam, k, b, xi_h)
    return np.array([_refined_max(tau[r], load[r], a[r], is_max[r], regime[r])
                     for r in range(a.shape[0])]) / f_m


def _load_samples(lam, dlam, k, b, xi_h):
    """The mesh load ``k f(lam) + 2 xi_h lam'`` at the samples (the last axis), its modulus
    without the last sample (which repeats the first), the discrete local maxima of that
    modulus on the periodic samples and the contact regime -1, 0, +1 of every sample."""
    load = k * dead_zone(lam, b) + 2.0 * xi_h * dlam
    a = np.abs(load[..., :-1])
    n = a.shape[-1]
    is_max = (a >= a[..., np.arange(-1, n - 1)]) & (a >= a[..., (np.arange(n) + 1) % n])
    return load, a, is_max, _DEAD_ZONE.region(lam, b)


def _refined_max(tau, load, a, is_max, regime):
    """The largest ``|load|`` of one orbit, refined between samples around the largest
    sample maxima (:data:`PEAK_CANDIDATES` of them, within :data:`PEAK_TIE`)."""
    cand = np.flatnonzero(is_max)
    cand = cand[np.argsort(a[cand])[::-1][:PEAK_CANDIDATES]]
    cand = cand[a[cand] >= (1.0 - PEAK_TIE) * a[cand[0]]] if cand.size else cand
    return max(_peak(tau, np.sign(load[i]) * load, regime, i) if load[i] else 0.0
               for i in cand)
