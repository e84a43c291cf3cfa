"""The branches of a frequency-response curve: merging the two continuations from the
ends of the range, and the Omega intervals they leave uncovered.

:func:`_merge` keeps the points of one continuation that are not on the other (within
``DUPLICATE_TOL`` of its polyline, which follows the Hermite interpolant on bends);
:func:`_open_intervals`, :func:`_joined` and :func:`_asymptote` find what is not covered
and whether a branch seeded in a gap accounts for it (:func:`hbgear.frc.frequency_response`).
"""
from __future__ import annotations

import numpy as np

DUPLICATE_TOL = 1e-3    # relative distance to the other branch below which a point is already on it
CLOSED = ("end of range", "left the range")   # stop reasons of a branch that joins the range's ends
MERGE_CHUNK = 2_000_000  # elements of the point-to-chord array formed at once (16 MB)


def _chord_distance(U, D, within=None):
    """Distance of every row of ``D`` (k, d) to the polyline through the rows of ``U``,
    in chunks of ``D`` (two max_steps branches would otherwise need an array of
    k x m x d doubles: 95 GB for 20 000-point branches).

    With ``within``, only the distances up to ``within`` are exact: a chord whose last
    coordinate (the parameter ``p``) stays farther than ``within`` from a point's is
    farther than ``within`` from it, and is not measured; a point with no chord left
    reads ``inf``.  That is all :func:`_merge` asks (a point on the other branch or not),
    for the few chords at a point's ``p`` instead of all of them."""
    if U.shape[0] == 1:
        return np.max(np.abs(D - U[0]), axis=1)
    a, d = U[:-1], U[1:] - U[:-1]                      # chords
    dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    out = np.empty(D.shape[0])
    step = max(1, MERGE_CHUNK // max(1, a.size))
    if within is not None:
        lo = np.minimum(U[:-1, -1], U[1:, -1]) - within
        hi = np.maximum(U[:-1, -1], U[1:, -1]) + within
        step = max(1, MERGE_CHUNK // max(1, a.shape[0]))
    for k in range(0, D.shape[0], step):
        Dk = D[k:k + step]
        if within is not None:                        # the (point, chord) pairs near in p
            pk = Dk[:, -1:]
            i, j = np.nonzero((pk >= lo) & (pk <= hi))
            t = np.clip(np.einsum("ij,ij->i", Dk[i] - a[j], d[j]) / dd[j], 0.0, 1.0)
            dist = np.linalg.norm(Dk[i] - (a[j] + t[:, None] * d[j]), axis=1)
            o = np.full(Dk.shape[0], np.inf)
            np.minimum.at(o, i, dist)
            out[k:k + step] = o
            continue
        t = np.clip(np.einsum("kij,ij->ki", Dk[:, None, :] - a[None], d) / dd, 0.0, 1.0)
        near = a[None] + t[..., None] * d[None]
        out[k:k + step] = np.min(np.linalg.norm(Dk[:, None, :] - near, axis=2), axis=1)
    return out


MERGE_SAG = 0.25         # a chord whose Hermite midpoint sags by more than this fraction of the
MERGE_REFINE = 8         # duplicate tolerance from it is replaced by this many Hermite sub-chords


def _polyline(br, tol):
    """The points ``(x, p)`` of a branch as a polyline close to the curve: a long chord on
    a bend (the continuation's steps reach 0.08 in scaled arclength, and a chord's sag
    grows with the square of its length) is replaced by sub-chords of the cubic Hermite
    through its ends and their tangents, so that a point of the other continuation on the
    same curve is recognised within ``tol``."""
    U = np.column_stack([br.x, br.p])
    tangent = getattr(br, "tangent", None)
    if U.shape[0] < 2 or tangent is None or tangent.shape != U.shape:
        return U
    sc = np.append(np.broadcast_to(br.scale, (U.shape[1] - 1,)), 1.0)
    T = tangent * sc                                  # d(x, p)/ds, s the scaled arclength
    L = np.linalg.norm(np.diff(U / sc, axis=0), axis=1)[:, None]
    a, b, ta, tb = U[:-1], U[1:], L * T[:-1], L * T[1:]
    sag = np.linalg.norm((ta - tb) / 8.0, axis=1)     # Hermite midpoint - chord midpoint
    bent = np.flatnonzero(sag > MERGE_SAG * tol)
    if bent.size == 0:
        return U
    s = np.arange(1, MERGE_REFINE)[:, None] / MERGE_REFINE
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    pieces = np.split(U, bent + 1)
    out = [pieces[0]]
    for i, piece in zip(bent, pieces[1:]):
        out.append(h00 * a[i] + h10 * ta[i] + h01 * b[i] + h11 * tb[i])
        out.append(piece)
    return np.vstack(out)


def _merge(up, down, scale):
    """Mask of the points of ``down`` that are not on ``up`` (None if there are none).

    ``up`` may be one branch or a list of branches (the points must be on none of them).
    A point is on a branch when it lies within ``DUPLICATE_TOL * scale`` of the
    chord between two consecutive points (so the two continuations'
    different step sequences along one curve do not count as new points); on a bend
    the chords follow the curve's Hermite interpolant (:func:`_polyline`).
    """
    if down is None or down.x.shape[0] == 0:
        return None
    D = np.column_stack([down.x, down.p])
    keep = np.ones(D.shape[0], dtype=bool)
    for br in (up if isinstance(up, list) else [up]):
        tol = DUPLICATE_TOL * scale * max(1.0, float(np.sqrt(D.shape[1])))
        keep &= _chord_distance(_polyline(br, tol), D, within=tol) > tol
    return keep if keep.any() else None


def _open_intervals(runs, lo, hi):
    """The Omega intervals the continuations from the ends leave uncovered.

    ``runs`` holds ``(branch or None, p0, p_end)``.  A branch that reached ``p_end`` or
    returned beyond ``p0`` is closed.  Two open ends (a branch stopped at ``p``, or a
    start that did not converge, at ``p0``) leave the arc between them, at least the
    interval between their parameters; one open end leaves the interval from it to the
    end of the range it was heading for.
    """
    ends = []
    for br, p0, p1 in runs:
        if br is None:
            ends.append((p0, 1.0 if p1 > p0 else -1.0))
        elif br.stop_reason not in CLOSED:
            heading = float(np.sign(br.tangent[-1][-1])) or (1.0 if p1 > p0 else -1.0)
            ends.append((float(br.p[-1]), heading))
    if not ends:
        return []
    if len(ends) == 1:
        p, heading = ends[0]
        return [(p, hi) if heading > 0 else (lo, p)]
    ps = [p for p, _ in ends]
    return [(min(ps), max(ps))] if max(ps) > min(ps) else []


JOIN_TOL = 1e-2         # relative distance below which a seeded branch passes through a stop point


def _joined(runs, found):
    """Whether the branches ``found`` in a gap account for the open ends of ``runs``.

    An end that stopped "unbounded" climbs an asymptote: its missing arc is the sliver up
    to it (:func:`_asymptote`), so it needs nothing from the gap.  Any other open end (a
    step too small, max steps, a start that did not converge) is accounted for only when
    a found branch passes through its stop point (or, for a failed start, reaches it):
    otherwise the arc that continues it may lie anywhere in the gap and the gap's states
    stay unknown, whatever else the seed found.
    """
    for br, p0, _ in runs:
        if br is not None and br.stop_reason in CLOSED + ("unbounded",):
            continue
        if br is None:
            ok = any(np.any(np.isclose(f.p, p0, rtol=0, atol=1e-12)) for f in found)
        else:
            y = np.append(br.x[-1], br.p[-1])[None]
            scale = 1.0 + float(np.max(np.abs(br.x[-1])))
            ok = any(_chord_distance(np.column_stack([f.x, f.p]), y)[0] <= JOIN_TOL * scale
                     for f in found if f.p.size)
        if not ok:
            return False
    return True


def _asymptote(br):
    r"""The Omega interval between where an unbounded branch stopped and its asymptote,
    estimated from the last two points with :math:`\|x\| \approx c / |p^* - p|`
    (a pole of the full-contact linear response): it holds solutions not computed."""
    p1, p2 = float(br.p[-2]), float(br.p[-1])
    n1, n2 = float(np.max(np.abs(br.x[-2]))), float(np.max(np.abs(br.x[-1])))
    p_star = (p2 * n2 - p1 * n1) / (n2 - n1) if n2 > n1 else p2
    if not np.isfinite(p_star) or abs(p_star - p2) > 10 * abs(p2 - p1) + 1e-12:
        p_star = p2 + 10 * (p2 - p1)    # no pole-like growth: a wider, conservative interval
    return (min(p2, p_star), max(p2, p_star))


def _subtract(interval, covered):
    """``interval`` less the union of the closed intervals ``covered`` (a list of pairs)."""
    out = [interval]
    for u, v in covered:
        nxt = []
        for a, c in out:
            if v <= a or u >= c:
                nxt.append((a, c))
                continue
            if u > a:
                nxt.append((a, u))
            if v < c:
                nxt.append((v, c))
        out = nxt
    return out
