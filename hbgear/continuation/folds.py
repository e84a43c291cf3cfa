"""Folds and corners of a branch: the fold located by the Illinois method on
:math:`dp/ds`, corners of piecewise-smooth branches (bisected, and stepped past when
the orthogonal hyperplane misses the outgoing leg), and points located between two
branch points (:func:`point_between`)."""
from __future__ import annotations


import numpy as np

from .corrector import _Arc, _checked
from .options import (CORNER_MAX_COS, CORNER_MIN_SINE, ContinuationOptions, FOLD_CORNER_P_TOL,
                      FOLD_JUMP_RATIO, FOLD_JUMP_SHRINK, FOLD_MAX_ITER, MAX_CORRECTION)
from .records import SpecialPoint


def _locate_fold(arc, i, ya, ta, yb, tb, tol):
    """Fold between points i (ya, ta) and i + 1 (yb, tb): root of dp/ds along the arc.

    The Illinois variant of regula falsi (Dahlquist & Bjorck 1974, section 6.2.2) on
    :math:`\\sigma \\mapsto t_{n+1}(\\sigma)`, bracketed by the two points' known values
    (the point at :math:`\\sigma_b = t_a \\cdot (y_b - y_a)` corrected from
    :math:`y_a + \\sigma_b t_a` is :math:`y_b` itself), so every iteration costs one
    corrector.  Converged when :math:`|t_{n+1}| \\le` ``tol``; p is extremal there, so its
    error is of second order in that of :math:`\\sigma`.

    Where the AFT samples a dead zone, the branch is only piecewise smooth and a fold can
    be a corner: :math:`t_{n+1}` jumps across zero (on the gear from +7.6e-3 to -6.6e-3).
    When the bracket has shrunk tenfold while the smaller :math:`|t_{n+1}|` at its ends has
    not halved (:data:`FOLD_JUMP_RATIO`), the fold is taken as a corner and bisected until the bound
    :math:`(\\sigma_b - \\sigma_a) \\max|t_{n+1}|` on the error in p is below
    :data:`FOLD_CORNER_P_TOL` :math:`\\max(1, |p|)`; the point with the extreme p is
    reported (``corner``).
    """
    a, fa = 0.0, float(ta[-1])
    b, fb = float(ta @ (yb - ya)), float(tb[-1])
    length, f_end = b - a, min(abs(fa), abs(fb))
    true_a, true_b = abs(fa), abs(fb)           # |dp/ds| at the ends (fa is halved by Illinois)
    sgn = 1.0 if fa > 0 else -1.0               # p is a maximum (+) or a minimum (-) at the fold
    best = (abs(fb), yb, tb) if abs(fb) < abs(fa) else (abs(fa), ya, ta)
    extreme = (sgn * yb[-1], yb, tb) if sgn * yb[-1] > sgn * ya[-1] else (sgn * ya[-1], ya, ta)
    corner = located = False
    for _ in range(FOLD_MAX_ITER):
        if corner and abs(b - a) * max(true_a, true_b) <= FOLD_CORNER_P_TOL * max(1.0, abs(ya[-1])):
            located = True
            break
        c = 0.5 * (a + b) if corner or fb == fa else b - fb * (b - a) / (fb - fa)
        out = arc.correct(ya + c * ta, ta)
        if out is None:
            break
        fc = float(out[1][-1])
        if abs(fc) < best[0]:
            best = (abs(fc), out[0], out[1])
        if sgn * out[0][-1] > extreme[0]:
            extreme = (sgn * out[0][-1], out[0], out[1])
        if abs(fc) <= tol:
            located = True
            break
        if corner:              # bisection: keep the sign change
            if fc * fb < 0:
                a, fa, true_a = c, fc, abs(fc)
            else:
                b, fb, true_b = c, fc, abs(fc)
            continue
        if fc * fb < 0:
            a, fa, true_a = b, fb, true_b
        else:
            fa *= 0.5           # Illinois: halve the retained end's value
        b, fb, true_b = c, fc, abs(fc)
        # a jump: the bracket shrank tenfold and |dp/ds| did not fall at either end
        if abs(b - a) <= FOLD_JUMP_SHRINK * length:
            # a jump: the bracket shrank tenfold and |dp/ds| at its ends did not fall by half
            corner = min(true_a, true_b) > FOLD_JUMP_RATIO * f_end
            length, f_end = abs(b - a), min(true_a, true_b)
    _, y, t = extreme if corner else best
    return SpecialPoint(kind="fold", p=float(y[-1]), index=i, x=arc.x(y),
                        bracket=(float(ya[-1]), float(yb[-1])),
                        data={"tangent": t, "dp_ds": float(t[-1]), "located": located,
                              "corner": corner})


def _polyline_distance(V, z):
    """Distance of the point ``z`` to the polyline through the rows of ``V``."""
    if V.shape[0] == 1:
        return float(np.linalg.norm(z - V[0]))
    a, d = V[:-1], np.diff(V, axis=0)
    t = np.clip(np.einsum("ij,ij->i", z - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300),
                0.0, 1.0)
    return float(np.min(np.linalg.norm(z - a - t[:, None] * d, axis=1)))


def _corner_step(arc, y, t, ds_fail, ds_try, previous=None):
    """A step across a corner of the branch at ``y`` (see :data:`CORNER_TRIGGER`).

    The prediction ``y + ds_fail t`` of the failed step lies past the corner, so the null
    vector of the Jacobian there is the tangent of the outgoing leg.  It is tried in both
    orientations (first the one against ``t``: a turn of more than 90 degrees, the case
    the ordinary corrector cannot pass), with steps from ``ds_try`` down to ``ds_fail``.
    The new point must leave by ``CORNER_MIN_SINE`` of its distance both the incoming
    tangent line and the incoming leg as traced (``previous``: the last points, ``y``
    last): on a bend the tangent line test alone lets a step that retraces the branch
    backwards pass for a corner.

    Returns
    -------
    ((y_new, t_new, nit), ds, cos_turn) or None
        ``cos_turn`` is the cosine between ``t`` and the direction of the step taken.
    """
    try:
        t_out = arc.tangent(y + ds_fail * t, -t)
    except (ValueError, np.linalg.LinAlgError):
        return None
    if not np.all(np.isfinite(t_out)) or abs(float(t_out @ t)) > CORNER_MAX_COS:
        return None
    for c in (t_out, -t_out):
        ds_c = max(ds_try, ds_fail)
        while ds_c >= ds_fail:
            out = arc.correct(y + ds_c * c, c, max_move=MAX_CORRECTION * ds_c)
            if out is not None:
                d = out[0] - y
                length = float(np.linalg.norm(d))
                if (length > 0 and np.linalg.norm(d - (d @ t) * t) >= CORNER_MIN_SINE * length
                        and (previous is None
                             or _polyline_distance(previous, out[0]) >= CORNER_MIN_SINE * length)):
                    return out, ds_c, float(c @ t)
            ds_c *= 0.25
    return None


def point_between(residual, branch, i, fraction, options=None):
    """A branch point between points ``i`` and ``i + 1`` of ``branch``: the corrector of a
    step of ``fraction`` of the chord's projection on the tangent at ``i``.

    Used to refine a branch where something changes between two points (a stability
    change located by bisection, :func:`hbgear.frc.frequency_response`).

    Parameters
    ----------
    residual : callable
        The residual the branch was continued with.
    branch : Branch
    i : int
        ``0 <= i < len(branch.p) - 1``.
    fraction : float
        In (0, 1).
    options : ContinuationOptions, optional
        Corrector tolerance and iterations.

    Returns
    -------
    (x, p, tangent) or None
        None when the corrector fails (e.g. across a corner).
    """
    opts = ContinuationOptions() if options is None else options
    m = branch.p.size
    if not (isinstance(i, (int, np.integer)) and 0 <= i < m - 1):
        raise ValueError(f"i must be an index in [0, {m - 2}], got {i!r}")
    if not 0 < fraction < 1:
        raise ValueError(f"fraction must be in (0, 1), got {fraction!r}")
    n = branch.x.shape[1]
    arc = _Arc(_checked(residual, n), branch.scale, opts)
    ya = np.append(branch.x[i] / branch.scale, branch.p[i])
    yb = np.append(branch.x[i + 1] / branch.scale, branch.p[i + 1])
    ta = branch.tangent[i]
    sigma = fraction * float(ta @ (yb - ya))
    if sigma <= 0:
        return None
    out = arc.correct(ya + sigma * ta, ta, max_move=MAX_CORRECTION * sigma)
    if out is None:
        return None
    y, t, _ = out
    return arc.x(y), float(y[-1]), t


def _corner_point(ya, ta, yb, tb):
    """The corner between the legs through ``ya`` (tangent ``ta``) and ``yb`` (``tb``): the
    midpoint of the shortest segment between the two lines (exact for straight legs)."""
    A = np.column_stack([ta, -tb])
    s = np.linalg.lstsq(A, yb - ya, rcond=None)[0]
    yc = 0.5 * (ya + s[0] * ta + yb + s[1] * tb)
    # a corner lies between the two points; otherwise keep the last point before it
    return yc if np.linalg.norm(yc - ya) <= np.linalg.norm(yb - ya) else ya
