"""The DOP853 kernel's dense output and the cubic Hermite tests of a step.

Evaluation of the 7th-order dense output of an accepted step (its coefficients ``Fd``
come from :func:`hbgear.timedomain._dop853.dense_coefficients`): the whole state, one
component, or a projection ``w . q``; and the cubic Hermite interpolant, from the
values and slopes at both ends of a step, with its interior extrema, which flags a
boundary crossing (:func:`hbgear.timedomain._kernel_events._first_exit`).

Written in the subset of Python that numba compiles; :mod:`hbgear.timedomain.backend`
jits it before the modules whose kernels call it.
"""
import math

from . import _dop853_coefficients as _coef

INTERP_POWER = _coef.INTERPOLATOR_POWER        # 7 coefficients of the dense output


def dense_eval(theta, y, Fd, out):
    """State at ``t + theta h`` from the dense output."""
    m = y.shape[0]
    for i in range(m):
        acc = 0.0
        for k in range(INTERP_POWER - 1, -1, -1):
            acc += Fd[k, i]
            if (INTERP_POWER - 1 - k) % 2 == 0:
                acc *= theta
            else:
                acc *= 1.0 - theta
        out[i] = acc + y[i]


def dense_dot(theta, y, Fd, w, offset):
    """``w . y[offset:offset+len(w)]`` at ``t + theta h`` from the dense output."""
    total = 0.0
    for j in range(w.shape[0]):
        i = offset + j
        if w[j] == 0.0:
            continue
        acc = 0.0
        for k in range(INTERP_POWER - 1, -1, -1):
            acc += Fd[k, i]
            if (INTERP_POWER - 1 - k) % 2 == 0:
                acc *= theta
            else:
                acc *= 1.0 - theta
        total += w[j] * (acc + y[i])
    return total


def hermite(theta, p0, p1, d0, d1):
    """Cubic Hermite on [0, 1] with values p0, p1 and (scaled) slopes d0, d1."""
    t2 = theta * theta
    t3 = t2 * theta
    return ((2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + theta) * d0
            + (-2 * t3 + 3 * t2) * p1 + (t3 - t2) * d1)


def hermite_extremum_thetas(p0, p1, d0, d1, out):
    """Interior roots in (0, 1) of the Hermite cubic's derivative; returns their count."""
    # p'(theta) = a theta^2 + b theta + c
    a = 6 * p0 + 3 * d0 - 6 * p1 + 3 * d1
    b = -6 * p0 - 4 * d0 + 6 * p1 - 2 * d1
    c = d0
    cnt = 0
    if abs(a) < 1e-300:
        if abs(b) > 1e-300:
            r = -c / b
            if 0.0 < r < 1.0:
                out[cnt] = r
                cnt += 1
        return cnt
    disc = b * b - 4 * a * c
    if disc < 0:
        return 0
    sq = math.sqrt(disc)
    for r in ((-b - sq) / (2 * a), (-b + sq) / (2 * a)):
        if 0.0 < r < 1.0:
            out[cnt] = r
            cnt += 1
    return cnt



def _dense_comp(theta, y, Fd, i):
    """Component ``i`` of the state at ``t + theta h`` from the dense output."""
    acc = 0.0
    for k in range(INTERP_POWER - 1, -1, -1):
        acc += Fd[k, i]
        if (INTERP_POWER - 1 - k) % 2 == 0:
            acc *= theta
        else:
            acc *= 1.0 - theta
    return acc + y[i]
