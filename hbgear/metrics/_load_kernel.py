"""The dynamic load coefficient's refined maximum in scalar loops, for numba.

The same arithmetic as the numpy form in :mod:`hbgear.metrics.load` (the mesh load
``k f(lam) + 2 xi_h lam'`` at the samples, its discrete local maxima on the periodic
samples, and each of the largest refined by the interpolating polynomial of a stencil
that lies in one contact regime), without its per-call array and list overhead: it runs
for every orbit of a map.  The tests hold the two forms equal to rounding.  Plain Python:
:func:`hbgear._backend.jit_functions` compiles it, and only where numba is in use.
"""
from __future__ import annotations

import math

import numpy as np

# dlc peak refinement: quartic through 5 samples (error O(h**5)), falling back
# to a parabola through 3 when a contact boundary (kink of f) lies in the stencil.
PEAK_HALF_WIDTHS = (2, 1)
# Number of largest discrete local maxima of |load| refined: another peak can
# only overtake the sample maximum if it is nearly tied with it.
PEAK_CANDIDATES = 3
# ... and only those within this fraction of the sample maximum: between samples a
# peak rises above its samples by ~(pi q / N)^2 / 2 for a feature of q cycles per
# period sampled N times (3 % for q = 20 at N = 256), so 5 % leaves none out.
PEAK_TIE = 0.05
PEAK_NEWTON_ITER = 60     # Newton steps for the largest root of the stencil polynomial's derivative
UNIFORM_TOL = 1e-12       # a stencil whose scaled instants are this close to uniform is one


def real_roots(cs, out):
    """The real roots of the polynomial ``cs`` (highest power first, degree <= 3) into
    ``out``; returns their number.  A cubic's largest real root by Newton's method from
    above its Cauchy bound (monotone convergence), then the deflated quadratic in closed
    form (as :func:`hbgear.metrics.load._real_roots`)."""
    s = 0
    while s < cs.shape[0] and cs[s] == 0.0:
        s += 1
    deg = cs.shape[0] - 1 - s
    if deg <= 0:
        return 0
    if deg == 1:
        out[0] = -cs[s + 1] / cs[s]
        return 1
    if deg == 2:
        return _quadratic_roots(cs[s], cs[s + 1], cs[s + 2], out, 0)
    a = cs[s]
    c1, c2, c3 = cs[s + 1] / a, cs[s + 2] / a, cs[s + 3] / a
    x = 1.0 + max(abs(c1), abs(c2), abs(c3))        # above every real root
    for _ in range(PEAK_NEWTON_ITER):
        f = ((x + c1) * x + c2) * x + c3
        df = (3 * x + 2 * c1) * x + c2
        if df == 0.0:
            break
        step = f / df
        x -= step
        if abs(step) <= 1e-15 * (1.0 + abs(x)):
            break
    scale = 1.0 + abs(c1) + abs(c2) + abs(c3)
    if abs(((x + c1) * x + c2) * x + c3) > 1e-12 * scale * (1.0 + abs(x)) ** 3:
        # Newton wandered (a complex pair close to the real root): the eigenvalue solve
        r = np.roots(np.array([1.0, c1, c2, c3], dtype=np.complex128))
        k = 0
        for v in r:
            if abs(v.imag) <= 1e-12 * (1.0 + abs(v)):
                out[k] = v.real
                k += 1
        return k
    out[0] = x
    b = c1 + x                  # x^3 + c1 x^2 + c2 x + c3 = (x - r)(x^2 + b x + c)
    return 1 + _quadratic_roots(1.0, b, c2 + x * b, out, 1)


def _quadratic_roots(a, b, c, out, at):
    """The real roots of ``a x^2 + b x + c`` (``a != 0``) into ``out[at:]``; their number."""
    disc = b * b - 4 * a * c
    if disc < 0:
        return 0
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    if q == 0.0:
        out[at] = 0.0
        return 1
    out[at] = q / a
    out[at + 1] = c / q
    return 2


def polynomial_max(coef, lo, hi):
    """Largest value of the polynomial ``coef`` (highest power first, degree <= 4) at its
    stationary points in ``(lo, hi)``; ``-inf`` if there are none."""
    deg = coef.shape[0] - 1
    d1 = np.empty(deg)
    for m in range(deg):
        d1[m] = coef[m] * (deg - m)
    roots = np.empty(3)
    best = -math.inf
    for q in range(real_roots(d1, roots)):
        r = roots[q]
        if lo < r < hi:
            acc = 0.0
            for c in coef:
                acc = acc * r + c
            best = max(best, acc)
    return best


def peak(tau, load, sign, regime, i, inverse2, inverse1):
    """Refined maximum of ``sign * load`` (periodic samples) near index ``i``: a quartic
    (else a parabola) through the stencil around ``i``, maximised on ``[t_{i-1}, t_{i+1}]``,
    provided the stencil lies in one contact regime.  ``inverse2``, ``inverse1``: the
    inverses of the Vandermonde matrices of the uniform 5- and 3-point stencils."""
    n = tau.shape[0] - 1
    span = tau[n] - tau[0]
    t_i = tau[i]
    for w in PEAK_HALF_WIDTHS:
        width = 2 * w + 1
        r0 = regime[i % n]
        same = True
        for m in range(i - w, i + w + 1):
            if regime[m % n] != r0:
                same = False
                break
        if not same:
            continue
        t = np.empty(width)
        yk = np.empty(width)
        for q in range(width):
            jm = i - w + q
            km = jm % n
            t[q] = tau[km] + span * (jm // n) - t_i
            yk[q] = sign * load[km]
        scale = max(abs(t[0]), abs(t[width - 1]))
        uniform = True
        for q in range(width):
            t[q] = t[q] / scale
            if abs(t[q] - (-1.0 + q / w)) > UNIFORM_TOL:
                uniform = False
        coef = np.empty(width)
        if uniform:
            inv = inverse2 if w == 2 else inverse1
            for r in range(width):
                acc = 0.0
                for q in range(width):
                    acc += inv[r, q] * yk[q]
                coef[r] = acc
        else:                                           # the interpolant of the 2w + 1 points
            V = np.empty((width, width))
            for r in range(width):
                for q in range(width):
                    V[r, q] = t[r] ** (width - 1 - q)
            coef[:] = np.linalg.solve(V, yk)
        return max(sign * load[i], polynomial_max(coef, t[w - 1], t[w + 1]))
    return sign * load[i]


def refined_max(tau, lam, dlam, k, b, xi_h, inverse2, inverse1):
    """The largest ``|load|`` of one orbit from its samples ``tau, lam, dlam, k`` (shape
    (N,), the last sample repeating the first), refined between samples around the
    largest sample maxima (:data:`PEAK_CANDIDATES` of them, within :data:`PEAK_TIE`)."""
    N = tau.shape[0]
    n = N - 1
    load = np.empty(N)
    regime = np.empty(N, dtype=np.int64)
    for m in range(N):
        u = lam[m]
        if u > b:
            g, r = u - b, 1
        elif u < -b:
            g, r = u + b, -1
        else:
            g, r = 0.0, 0
        load[m] = k[m] * g + 2.0 * xi_h * dlam[m]
        regime[m] = r
    # the largest discrete local maxima of |load| on the periodic samples, largest first
    best = np.full(PEAK_CANDIDATES, -1.0)
    where = np.full(PEAK_CANDIDATES, -1)
    for m in range(n):
        a = abs(load[m])
        if a < abs(load[m - 1 if m > 0 else n - 1]) or a < abs(load[m + 1 if m + 1 < n else 0]):
            continue
        if a <= best[PEAK_CANDIDATES - 1]:
            continue
        q = PEAK_CANDIDATES - 1
        while q > 0 and best[q - 1] < a:
            best[q] = best[q - 1]
            where[q] = where[q - 1]
            q -= 1
        best[q] = a
        where[q] = m
    out = -math.inf
    for q in range(PEAK_CANDIDATES):
        i = where[q]
        if i < 0 or best[q] < (1.0 - PEAK_TIE) * best[0]:
            continue
        v = 0.0
        if load[i] != 0.0:
            v = peak(tau, load, 1.0 if load[i] > 0 else -1.0, regime, i, inverse2, inverse1)
        out = max(out, v)
    return out
