"""Two-parameter continuation of codimension-1 points: :func:`bifurcation_curve`
(docs: Bifurcation loci).

From a start (a special point of a branch, or an ``(Omega, value)`` pair near
one), the codim-1 point is located on the branch through it at the start's
second parameter (:func:`hbgear.continue_orbit` or :func:`hbgear.frequency_response`
over a short Omega window), its defining system is set up
(:mod:`hbgear.loci.systems`) and continued by :func:`hbgear.continuation.continuation`
in the second parameter, first towards the upper end of its range, then towards the
lower one.  The codimension-2 points are read off the curve
(:mod:`hbgear.loci.codim2`).
"""
from __future__ import annotations

import time

import numpy as np

from ..continuation import ContinuationOptions, continuation
from ..errors import INCOMPLETE, INITIAL_FAILED, SUCCESS
from ..shooting import ShootingOptions
from ..shooting.orbit import _minimal_period
from .codim2 import END_PLANE, assemble
from .equations import HBEquations, ShootingEquations
from .locate import is_trivial, locate_start
from .options import (BOUNDARIES, EXTREMES, KINDS, METHOD_KINDS, METHODS, LocusError,
                      LocusOptions, _pair)
from .hbsystems import HBNSLocus, HBPDLocus
from .systems import BorderedLocus, GrazingLocus, NSLocus


class _LeftPlane(Exception):
    pass


def _check(model, second, kind, method):
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if kind not in METHOD_KINDS[method]:
        raise ValueError(f"kind {kind!r} is not available with method {method!r} "
                         f"(it has {METHOD_KINDS[method]})")
    try:
        name, rng = second
    except (TypeError, ValueError):
        raise ValueError(f"second must be (name, (lo, hi)), got {second!r}") from None
    params = getattr(model, "params", None)
    if not isinstance(name, str) or params is None or not hasattr(params, name):
        known = sorted(vars(params)) if params is not None else []
        raise ValueError(f"second must name a parameter of the model {known}, got {name!r}")
    if name == "omega":
        raise ValueError("second must be a model parameter, not 'omega' (the first axis)")
    lo, hi = _pair("second range", rng)
    return name, lo, hi


def _make_locus(kind, eq, trivial, opts, start):
    y0 = np.append(np.zeros(0) if trivial else start.x, start.omega)
    if kind == "pd" and eq.method == "hb":
        return HBPDLocus(eq, opts, y0, start.value), y0
    if kind in ("fold", "pd"):
        return BorderedLocus(eq, trivial, opts, 1 if kind == "fold" else -1, y0, start.value), y0
    if kind == "ns":
        loc = (HBNSLocus(eq, opts, y0, start.value) if eq.method == "hb"
               else NSLocus(eq, trivial, opts, y0, start.value))
        return loc, np.concatenate([y0, loc.start_extra])
    if trivial:
        raise ValueError("a grazing locus needs an orbit with a mesh, not the trivial orbit X = 0")
    return GrazingLocus(eq, opts, start.sign), np.append(y0, start.phase)


def _leg(locus, y0, p0, p_end, opts, wlo, whi, record):
    """One continuation of the locus from ``(y0, p0)`` towards ``p_end``: ``(reason, message)``."""
    copts = ContinuationOptions(ds=opts.ds, ds_min=opts.ds_min, ds_max=opts.ds_max,
                                max_steps=opts.max_steps, tol=opts.tol, locate_folds=False)

    def hook(y, p):
        data = locus.accept(y, p)
        record.append((y.copy(), float(p), data))
        w = float(y[locus.nx])
        if not wlo <= w <= whi:
            raise _LeftPlane(f"Omega = {w:.6g} left the plane [{wlo:g}, {whi:g}]")
        return {}

    try:
        br = continuation(locus.residual, y0, p0, p_end, options=copts, point_hook=hook)
    except _LeftPlane as e:
        return END_PLANE, str(e)
    return br.stop_reason, br.message


def bifurcation_curve(model, start, second=("alpha", (0.05, 0.55)), *, kind="fold",
                      method="shooting", period=1, harmonics=15, subharmonic=1, samples=None,
                      aft="auto", extreme=None, boundary=None, options=None, shooting=None,
                      throw=True):
    """Continue a codimension-1 point of periodic orbits in the plane ``(Omega, second)``.

    Parameters
    ----------
    model : System
        The model; its value of the second parameter is the start's, unless ``start``
        is an ``(Omega, value)`` pair.
    start : SpecialPoint or (float, float)
        A special point of an Omega branch (:attr:`hbgear.shooting.OrbitBranch.special_points`
        of kind ``"sn"``, ``"pd"``, ``"ns"``, ``"grazing"``, or
        :attr:`hbgear.FRCResult.special_points` of kind ``"fold"``, ``"grazing"``), or
        ``(Omega, value)`` near one: the point of the requested kind nearest ``Omega`` on
        the branch at ``value`` is taken.
    second : (str, (float, float))
        The second parameter (a field of ``model.params``) and its range.
    kind : {"fold", "pd", "ns", "grazing"}
    method : {"shooting", "hb"}
        Periodic orbits of period ``P`` by shooting, or harmonic-balance solutions (AFT):
        every kind (PD through the balance of twice the period, NS by Hill's method).
    period : int
        ``P`` (shooting).
    harmonics, subharmonic, samples, aft
        The HB truncation (:func:`hbgear.frequency_response`).
    extreme : {"lam_min", "lam_max"}, optional
    boundary : {"+b", "-b"}, optional
        For ``kind="grazing"``: which extreme of ``lam`` touches which boundary
        (default: the grazing point nearest the start).
    options : LocusOptions, optional
    shooting : ShootingOptions, optional
        Tolerances of the period maps.
    throw : bool
        Raise :class:`~hbgear.loci.LocusError` when the result has ``success=False``
        (no start found, or the curve stops inside the plane).

    Returns
    -------
    LocusResult
    """
    t0 = time.perf_counter()
    name, lo, hi = _check(model, second, kind, method)
    opts = LocusOptions() if options is None else options
    if not isinstance(opts, LocusOptions):
        raise ValueError(f"options must be a LocusOptions, got {options!r}")
    if extreme is not None and extreme not in EXTREMES:
        raise ValueError(f"extreme must be one of {EXTREMES}, got {extreme!r}")
    if boundary is not None and boundary not in BOUNDARIES:
        raise ValueError(f"boundary must be one of {BOUNDARIES}, got {boundary!r}")
    if isinstance(period, bool) or int(period) != period or period < 1:
        raise ValueError(f"period must be an integer >= 1, got {period!r}")
    if method == "shooting":
        eq = ShootingEquations(model, name, int(period), shooting or ShootingOptions())
    else:
        # Hill's eigenproblem of an NS locus needs every DOF's harmonics: no condensation
        eq = HBEquations(model, name, harmonics, subharmonic, samples, aft,
                         condense=False if kind == "ns" else None)
    found = locate_start(eq, model, start, name, kind, opts, extreme, boundary)
    if isinstance(found, str):
        msg = f"no {kind} point to start from: {found}"
        if throw:
            raise LocusError(msg, None, INITIAL_FAILED)
        return assemble(eq, kind, name, [], [], None, opts, INITIAL_FAILED, msg, t0)
    if method == "shooting" and eq.period > 1:     # a period-P orbit may repeat sooner
        d = _minimal_period(eq.family(found.value).at(found.omega), found.x, eq.options)
        if d < eq.period:
            eq = ShootingEquations(model, name, d, eq.options)
    if not lo <= found.value <= hi:
        raise ValueError(f"the start's {name} = {found.value:g} is outside the range "
                         f"[{lo:g}, {hi:g}]")
    wlo, whi = opts.omega if opts.omega is not None else (found.omega / 2, found.omega * 2)
    trivial = is_trivial(eq, found.omega, found.value)
    halves = []
    for first_target in (hi, lo):     # each half starts from the start's own bordering
        locus, y0 = _make_locus(kind, eq, trivial, opts, found)
        y, p, target = y0, found.value, first_target
        points, stop = [], ("end of range", f"the start is at {name} = {p:g}")
        for _ in range(opts.max_legs):
            if p == target:
                break
            record = []
            reason, msg = _leg(locus, y, p, target, opts, wlo, whi, record)
            points.extend(record[1:] if points else record)
            stop = (reason, msg)
            if not record:
                break
            y, p = record[-1][0], record[-1][1]
            if reason != "left the range":
                break
            target = lo if target == hi else hi     # turned back past its start: follow it
        halves.append((points, stop))
    (up, stop_up), (down, stop_down) = halves
    points = down[::-1][:-1] + up if down and up else up or down[::-1]
    stops = [stop_down, stop_up]
    ok = all(r in ("end of range", END_PLANE) for r, _ in stops) and len(points) > 1
    status = SUCCESS if ok else INCOMPLETE
    msg = "; ".join(f"{side}: {m}" if m.startswith(r) else f"{side}: {r} ({m})"
                    for side, (r, m) in zip(("lower", "upper"), stops))
    res = assemble(eq, kind, name, points, stops, found, opts, status, msg, t0, (lo, hi),
                   (wlo, whi), nx=locus.nx)
    if throw and not res.success:
        raise LocusError(f"{kind} curve in (omega, {name}): {res.message}", res)
    return res
