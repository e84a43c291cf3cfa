"""The fallback integration path: ``scipy.integrate.solve_ivp`` (DOP853) with
terminal events at the dead-zone boundaries.

It reads the same packed arrays as the compiled kernel
(:func:`hbgear.timedomain.backend.pack`) and freezes the regions the same way,
so the two paths agree to the integration tolerance.  It is an independent
implementation of the stepping and of the event location, which is what the
tests compare the kernel against.
"""
from __future__ import annotations

import numpy as np

from ..model import elements as _elements
from . import _kernel_events, _kernel_rhs
from ._dop853 import STATUS_MAX_STEPS, STATUS_NONFINITE, STATUS_OK
from ._kernel_events import EDGE_TOL

MAX_RESTARTS = 10 ** 6   # bound on event restarts in one call, against a chattering loop


def _switching(kinds):
    """Mask of the elements integrated on a switching surface: the kinds with a gap."""
    return np.isin(kinds, [k.code for k in _elements.KINDS.values() if k.has_gap])


def _make_rhs(d, ncol, piece=None):
    A, Bm, W, kinds, esw, gaps = d["A"], d["Bm"], d["W"], d["kinds"], d["esw"], d["gaps"]
    mmean, mc, ms, mord = d["mmean"], d["mc"], d["ms"], d["mord"]
    fmean, ford, fc, fs, omega, reg = d["fmean"], d["ford"], d["fc"], d["fs"], d["omega"], d["reg"]
    n = A.shape[0]
    n2 = 2 * n
    dz = _switching(kinds)
    r = reg[esw[dz]].copy()   # regions are frozen for the life of this function
    # per kind of the element table: the elements, and for the switching ones their frozen
    # regions and gaps
    rfull, gfull = np.zeros(kinds.size, dtype=np.int64), np.zeros(kinds.size)
    rfull[dz], gfull[dz] = r, gaps[esw[dz]]
    groups = [(_elements.BY_CODE[c], idx, rfull[idx], gfull[idx])
              for c in np.unique(kinds) for idx in [np.flatnonzero(kinds == c)]]
    slope_dz = np.abs(r).astype(float)
    fr = d.get("friction")
    if fr is not None:
        fA, fbeta, fslope, ft0, fk = piece
        fmask = fr["mask"]

    def fun(t, y):
        out = np.empty_like(y)
        q = y[:n2]
        out[:n] = q[n:]
        acc = A @ q + fmean
        if ford.size:
            ph = ford * omega * t
            acc += np.cos(ph) @ fc + np.sin(ph) @ fs
        ph = mord * omega * t
        m = mmean + np.sum(np.where(mord > 0, mc * np.cos(ph) + ms * np.sin(ph), 0.0), axis=1)
        u = W @ q[:n]
        g, dg = np.empty_like(u), np.empty_like(u)
        for kind, idx, r_k, gap_k in groups:    # the table's piece of the frozen region
            g[idx], dg[idx] = kind.piece(u[idx], r_k, gap_k)
        acc -= (m * g) @ Bm
        if fr is not None:
            fvec = fA * fr["va"] + (fbeta + fslope * (t - ft0)) * fr["vb"]
            fn = fr["d"] @ q[n:] + np.sum((m * g)[fmask])
            acc -= fvec * fn
        out[n:n2] = acc
        if ncol:
            T = y[n2:].reshape(ncol, n2).T
            dT = np.empty_like(T)
            dT[:n] = T[n:]
            dT[n:] = A @ T - Bm.T @ ((m * dg)[:, None] * (W @ T[:n]))
            if fr is not None:
                dfn = fr["d"] @ T[n:] + (m * dg)[fmask] @ (W[fmask] @ T[:n])
                dT[n:] -= np.outer(fvec, dfn)
            if 0 <= sens_col < ncol:
                if fr is not None:
                    # d/dp of (A v_A + beta v_B) F_n at fixed t and state (the kernel's
                    # friction_sensitivity); the phases do not move with p
                    ds, dfn_p = sens(t, q, m, g, dg)
                    dfr = sens.friction
                    dfn_p += dfr["d"] @ q[n:]
                    dbeta = dfr["arms"][fk] + dfr["slopes"][fk] * (t - ft0) * omega / (2 * np.pi)
                    if d["domega"]:
                        dbeta += fslope * t / omega
                    dfvec = (dfr["signs"][fk] * fr["va"] + fA * dfr["va"] + dbeta * fr["vb"]
                             + (fbeta + fslope * (t - ft0)) * dfr["vb"])
                    dT[n:, sens_col] += ds - fvec * dfn_p - dfvec * fn
                else:
                    dT[n:, sens_col] += sens(t, q, m, g, dg)
            out[n2:] = dT.T.ravel()
        return out

    sens_col = d.get("sens_col", -1)
    sens = _make_sensitivity(d, r, slope_dz) if 0 <= sens_col < ncol else None
    return fun


def _make_sensitivity(d, r, slope_dz):
    """``dF/dp`` for the velocity rows (same formula as the kernel's ``sensitivity_rhs``)."""
    from .backend import unpack_derivative

    dd = unpack_derivative(d)
    kinds, esw = d["kinds"], d["esw"]
    mc, ms, mord, fc, fs, ford, omega = d["mc"], d["ms"], d["mord"], d["fc"], d["fs"], d["ford"], d["omega"]
    dz = _switching(kinds)
    n = d["A"].shape[0]
    dgap_dz = np.where(r == 1, -dd["gaps"][esw[dz]], np.where(r == -1, dd["gaps"][esw[dz]], 0.0))
    del slope_dz

    fr = d.get("friction")

    def sens(t, q, m, g, dg):
        acc = dd["A"] @ q + dd["fmean"]
        if ford.size:
            ph = ford * omega * t
            c, s = np.cos(ph), np.sin(ph)
            acc += c @ dd["fc"] + s @ dd["fs"]
            if d["domega"]:
                acc += (ford * t * c) @ fs - (ford * t * s) @ fc
        ph = mord * omega * t
        c, s = np.cos(ph), np.sin(ph)
        on = mord > 0
        dm = dd["mmean"] + np.sum(np.where(on, dd["mc"] * c + dd["ms"] * s, 0.0), axis=1)
        if d["domega"]:
            dm += np.sum(np.where(on, mord * t * (ms * c - mc * s), 0.0), axis=1)
        dgap = np.zeros_like(g)
        dgap[dz] = dgap_dz
        a = dm * g + m * (dg * (dd["W"] @ q[:n]) + dgap)
        out = acc - (m * g) @ dd["Bm"] - a @ d["Bm"]
        if fr is not None:
            # d F_n / dp through the elements; the caller adds the friction's own terms
            out = out, float(np.sum(a[fr["mask"]]))
        return out

    sens.friction = dd["friction"]
    return sens


def integrate(P, I, y, t0, t1, ncol, rtol, atol, h, hmax, t_out, y_out,
              obs, ext, sw_w, sw_gap, max_steps, counters, sens=False, fric=False):
    """Same contract as :func:`hbgear.timedomain._dop853.integrate` (``y`` is
    overwritten with the final state; the friction is read from the packed
    arrays whatever ``fric`` says)."""
    from .backend import unpack

    d = unpack(P, I)
    d["packed"] = (P, I)
    if not sens:
        d["sens_col"] = -1
    status, h, y_end = _integrate(d, y.copy(), t0, t1, ncol, rtol, atol, h, hmax, t_out,
                                  y_out, obs, ext, sw_w, sw_gap, max_steps, counters)
    y[:] = y_end
    return status, h


def _integrate(d, y, t0, t1, ncol, rtol, atol, h, hmax, t_out, y_out,
               obs, ext, sw_w, sw_gap, max_steps, counters):
    from scipy.integrate import solve_ivp   # here: scipy.integrate takes a second to import

    n = d["n"]
    reg = d["reg"]
    t = t0
    k = 0
    while k < t_out.size and t_out[k] <= t0:
        y_out[k] = y
        k += 1
    if obs >= 0:
        ext[0] = min(ext[0], y[obs])
        ext[1] = max(ext[1], y[obs])
    t_brk, piece = _friction_piece(d, t)
    for _ in range(MAX_RESTARTS):
        if t >= t1:
            return STATUS_OK, h, y
        _repair_regions(reg, y, sw_w, sw_gap, n)
        events, targets = [], []
        for s in range(sw_w.shape[0]):
            w, b = sw_w[s], sw_gap[s]
            if b < 0:      # one-sided surface at u = -b (a unilateral contact)
                bounds = {1: [(-b, -1, 0)], 0: [(-b, 1, 1)]}[int(reg[s])]
            else:
                bounds = {1: [(b, -1, 0)], -1: [(-b, 1, 0)], 0: [(b, 1, 1), (-b, -1, -1)]}[int(reg[s])]
            for level, direction, new_r in bounds:
                ev = (lambda tt, yy, w=w, level=level: w @ yy[:n] - level)
                ev.terminal = True
                ev.direction = direction
                events.append(ev)
                targets.append((s, new_r))
        if obs >= 0:
            ext_ev = (lambda tt, yy: yy[n + obs])
            ext_ev.terminal = False
            events.append(ext_ev)
        t_stop = min(t1, t_brk)
        sel = t_out[(t_out > t) & (t_out <= t_stop)]
        fun = _make_rhs(d, ncol, piece)
        sol = solve_ivp(fun, (t, t_stop), y, method="DOP853", rtol=rtol,
                        atol=atol, max_step=hmax, first_step=min(h, t_stop - t), events=events,
                        dense_output=True)
        counters[0] += sol.t.size - 1
        if sol.status == -1:
            return STATUS_NONFINITE, h, y
        t_end = sol.t[-1]
        for tt in sel[sel <= t_end]:
            y_out[k] = sol.sol(tt) if tt != t_end else sol.y[:, -1]
            k += 1
        if obs >= 0:
            lam = [sol.y[obs, -1]] + [float(v[obs]) for v in sol.y_events[-1]]
            ext[0] = min(ext[0], min(lam))
            ext[1] = max(ext[1], max(lam))
        y = sol.y[:, -1].copy()
        for s_ in range(sw_w.shape[0]):          # the region times (see _dop853.I_OACC)
            d["acc"][s_, int(reg[s_]) + 1] += t_end - t
        if sol.status == 1:
            hit = [i for i in range(len(targets)) if sol.t_events[i].size]
            s, new_r = targets[hit[0]]
            reg[s] = new_r
            counters[2] += 1
            y = sol.y_events[hit[0]][0].copy()
        if len(sol.t) > 1:
            h = max(sol.t[-1] - sol.t[-2], 1e-8)
        if sol.status == 0 and t_stop == t_brk:
            t_end = t_brk
            f_minus = fun(t_end, y)
            t_brk, piece = _friction_piece(d, t_end)
            if 0 <= d["sens_col"] < ncol and d["domega"]:
                f_plus = _make_rhs(d, ncol, piece)(t_end, y)
                base = 2 * n * (d["sens_col"] + 1)
                y[base + n:base + 2 * n] += (f_plus[n:2 * n] - f_minus[n:2 * n]) * t_end / d["omega"]
        t = t_end
        if counters[0] > max_steps:
            return STATUS_MAX_STEPS, h, y
    return STATUS_MAX_STEPS, h, y


def _friction_piece(d, t):
    """``(end of the piece, (A, beta at its start, d beta/dt, its start, its index))`` at ``t``
    (the kernel's :func:`~hbgear.timedomain._kernel_rhs.friction_piece`), or ``(inf, None)``."""
    if d.get("friction") is None:
        return np.inf, None
    P, I = d["packed"]
    t_end = _kernel_rhs.friction_piece(float(t), P, I)
    osc = int(_kernel_rhs.friction_layout(P, I)[5])
    return t_end, (float(P[osc]), float(P[osc + 1]), float(P[osc + 2]), float(P[osc + 3]),
                   int(P[osc + 5]))


def _repair_regions(reg, y, sw_w, sw_gap, n):
    """Put a switching variable that is already outside its region (a crossing at
    the very end of the last segment, which ``solve_ivp`` reports at no event)
    into the region it is in: its directed event would never fire."""
    for s in range(sw_w.shape[0]):
        u = sw_w[s] @ y[:n]
        b = sw_gap[s]
        tol = EDGE_TOL * (1.0 + abs(b))
        r = int(reg[s])
        lo, hi = _kernel_events._region_bounds(r, b)     # b < 0: a one-sided surface at -b
        if u > hi + tol or u < lo - tol:
            if b < 0:
                reg[s] = 1 if u > -b else 0
            else:
                reg[s] = 1 if u > b else (-1 if u < -b else 0)
