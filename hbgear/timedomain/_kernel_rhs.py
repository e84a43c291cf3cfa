"""The right-hand side the DOP853 kernel integrates: the field of the gear pair with
its regions frozen, and the tooth friction.

Written in the subset of Python that numba compiles; :mod:`hbgear.timedomain.backend`
jits it before the modules whose kernels call it (the sensitivity
:mod:`hbgear.timedomain._kernel_sensitivity`, the integrator
:mod:`hbgear.timedomain._dop853`).

State layout: ``y = [q, q', dq_1, dq'_1, ..., dq_ncol, dq'_ncol]``: the state
followed by ``ncol`` tangent vectors propagated by the Jacobian.  Optionally
one of them (``I[I_SENS] - 1``) is a parameter sensitivity: it also receives
``dF/dp`` (:func:`hbgear.timedomain._kernel_sensitivity.sensitivity_rhs`).

Regions.  Every dead zone is evaluated in its *frozen* region (``r = +1``: ``u - b``;
``r = 0``: ``0``; ``r = -1``: ``u + b``), the current one of its switching surface
in ``I``, so the field is smooth inside a step; the integrator switches the regions
(:mod:`hbgear.timedomain._dop853`).

Friction (optional, ``I[I_FRIC] > 0``).  The tooth friction of the dimensional bevel pair is a
force ``(A(t) v_A + beta(t) v_B) F_n`` whose coefficients ``A`` and ``beta``
are piecewise linear in time and jump at known instants (the pitch-point
passages and the entry and exit of tooth pairs).  Like the dead-zone regions,
the current piece is frozen inside a step (:func:`friction_piece`), and the
steps are clipped so that they end exactly on the switching instants; the
jump of the field at a fixed instant needs no correction of the tangent
columns, and the ``Omega`` sensitivity gets the jump ``(F+ - F-) t_s / Omega``
of an instant ``t_s`` that scales with ``1 / Omega``.
"""
import math

from ..model import elements as _elements
from ._kernel_layout import (FR_SCRATCH, I_ESW, I_FORD, I_FRIC, I_KINDS, I_L, I_LM, I_MORD,
                             I_N, I_NE, I_NF, I_OA, I_OB, I_OFC, I_OFMEAN, I_OFS, I_OGAP,
                             I_OMC, I_OMEGA, I_OMMEAN, I_OMS, I_OW, I_OWORK, I_REG, I_UNIT,
                             KIND_DEADZONE, KIND_UNILATERAL)

BREAK_TOL = 8.0 * 2.2e-16  # an instant this close (relative) to a switching instant is on it

# ``g(u)`` and ``g'(u)`` of an element, a dead zone or a one-sided contact in the frozen
# region ``r`` of its switching surface, half-gap ``gap``: the element table's piece,
# ``element_slope(kind, u, r, gap)``, jitted inline by the backend
element_slope = _elements.piece


def rhs(t, y, out, P, I, ncol):
    """``y' = F(t, y)`` for the first-order form, with the frozen regions in ``I``.

    ``out`` is overwritten (state part and tangent part).
    """
    n = I[I_N]
    ne = I[I_NE]
    L = I[I_L]
    nf = I[I_NF]
    lm = I[I_LM]
    n2 = 2 * n
    oA = I[I_OA]
    oB = I[I_OB]
    oW = I[I_OW]
    ow = I[I_OWORK]
    omega = P[I[I_OMEGA]]
    # cos(l w t), sin(l w t) for l = 0..L by the angle-addition recurrence
    c1 = math.cos(omega * t)
    s1 = math.sin(omega * t)
    P[ow] = 1.0
    P[ow + L + 1] = 0.0
    for l in range(1, L + 1):
        P[ow + l] = P[ow + l - 1] * c1 - P[ow + L + l] * s1
        P[ow + L + 1 + l] = P[ow + L + l] * c1 + P[ow + l - 1] * s1
    ofm = I[I_OFMEAN]
    for i in range(n):
        out[i] = y[n + i]
        acc = P[ofm + i]
        row = oA + i * n2
        for j in range(n2):
            acc += P[row + j] * y[j]
        out[n + i] = acc
    ofc = I[I_OFC]
    ofs = I[I_OFS]
    oford = I[I_FORD]
    for l in range(nf):
        o = I[oford + l]
        c = P[ow + o]
        sn = P[ow + L + 1 + o]
        for i in range(n):
            out[n + i] += P[ofc + l * n + i] * c + P[ofs + l * n + i] * sn
    for c in range(ncol):
        base = n2 * (c + 1)
        for i in range(n):
            out[base + i] = y[base + n + i]
            acc = 0.0
            row = oA + i * n2
            for j in range(n2):
                acc += P[row + j] * y[base + j]
            out[base + n + i] = acc
    okind = I[I_KINDS]
    oesw = I[I_ESW]
    omord = I[I_MORD]
    oreg = I[I_REG]
    ogap = I[I_OGAP]
    omm = I[I_OMMEAN]
    omc = I[I_OMC]
    oms = I[I_OMS]
    ounit = I[I_UNIT]
    for e in range(ne):
        k = I[ounit + e]
        if k >= 0:          # the element reads one coordinate: no dot product
            u = y[k]
        else:
            u = 0.0
            for j in range(n):
                u += P[oW + e * n + j] * y[j]
        m = P[omm + e]
        for l in range(lm):
            o = I[omord + e * lm + l]
            if o > 0:
                m += P[omc + e * lm + l] * P[ow + o] + P[oms + e * lm + l] * P[ow + L + 1 + o]
        kind = I[okind + e]
        r, gap = 0, 0.0
        if kind == KIND_DEADZONE or kind == KIND_UNILATERAL:
            sw = I[oesw + e]
            r, gap = I[oreg + sw], P[ogap + sw]
        g, dg = element_slope(kind, u, r, gap)
        mg = m * g
        for i in range(n):
            out[n + i] -= P[oB + e * n + i] * mg
        if ncol > 0 and dg != 0.0:
            mdg = m * dg
            for c in range(ncol):
                base = n2 * (c + 1)
                if k >= 0:
                    du = y[base + k]
                else:
                    du = 0.0
                    for j in range(n):
                        du += P[oW + e * n + j] * y[base + j]
                for i in range(n):
                    out[base + n + i] -= P[oB + e * n + i] * mdg * du


def friction_layout(P, I):
    """Offsets in ``P`` of the friction block's parts (layout at ``I_FRIC``): ``d``,
    ``v_A``, ``v_B``, the element mask, the pieces, the piece scratch and the elements'
    ``m g``, ``m g'``."""
    n = I[I_N]
    o = I[I_FRIC]
    od = o + 2
    ova = od + n
    ovb = ova + n
    omask = ovb + n
    opc = omask + I[I_NE]
    osc = opc + 4 * int(P[o])
    return od, ova, ovb, omask, opc, osc, osc + FR_SCRATCH


def friction_rhs(t, y, out, P, I, ncol):
    """Subtract ``(A v_A + beta v_B) F_n`` (``v`` premultiplied by ``mu M^-1``) from the
    velocity rows, and its linearisation from the tangent columns.  ``F_n`` is
    formed from the masked elements (their ``m g`` and ``m g'`` are left in the
    scratch for :func:`hbgear.timedomain._kernel_sensitivity.sensitivity_rhs`); reads the
    trig scratch ``rhs`` has filled and the piece set by :func:`friction_piece`."""
    n = I[I_N]
    ne = I[I_NE]
    n2 = 2 * n
    L = I[I_L]
    lm = I[I_LM]
    od, ova, ovb, omask, _, osc, oel = friction_layout(P, I)
    oW = I[I_OW]
    ow = I[I_OWORK]
    omord = I[I_MORD]
    oreg = I[I_REG]
    ogap = I[I_OGAP]
    A = P[osc]
    beta = P[osc + 1] + P[osc + 2] * (t - P[osc + 3])
    fn = 0.0
    for j in range(n):
        fn += P[od + j] * y[n + j]
    for e in range(ne):
        P[oel + 2 * e] = 0.0
        P[oel + 2 * e + 1] = 0.0
        if P[omask + e] == 0.0:
            continue
        u = 0.0
        for j in range(n):
            u += P[oW + e * n + j] * y[j]
        m = P[I[I_OMMEAN] + e]
        for l in range(lm):
            k = I[omord + e * lm + l]
            if k > 0:
                m += (P[I[I_OMC] + e * lm + l] * P[ow + k]
                      + P[I[I_OMS] + e * lm + l] * P[ow + L + 1 + k])
        kind = I[I[I_KINDS] + e]
        r, gap = 0, 0.0
        if kind == KIND_DEADZONE or kind == KIND_UNILATERAL:
            sw = I[I[I_ESW] + e]
            r, gap = I[oreg + sw], P[ogap + sw]
        g, dg = element_slope(kind, u, r, gap)
        P[oel + 2 * e] = m * g
        P[oel + 2 * e + 1] = m * dg
        fn += m * g
    for i in range(n):
        out[n + i] -= (A * P[ova + i] + beta * P[ovb + i]) * fn
    for c in range(ncol):
        base = n2 * (c + 1)
        dfn = 0.0
        for j in range(n):
            dfn += P[od + j] * y[base + n + j]
        for e in range(ne):
            mdg = P[oel + 2 * e + 1]
            if P[omask + e] != 0.0 and mdg != 0.0:
                du = 0.0
                for j in range(n):
                    du += P[oW + e * n + j] * y[base + j]
                dfn += mdg * du
        for i in range(n):
            out[base + n + i] -= (A * P[ova + i] + beta * P[ovb + i]) * dfn


def friction_piece(t, P, I):
    """Freeze the friction piece that starts at or contains ``t`` (an instant within
    ``BREAK_TOL`` of a switching instant counts as on it) and return where it ends."""
    npc = int(P[I[I_FRIC]])
    _, _, _, _, opc, osc, _ = friction_layout(P, I)
    omega = P[I[I_OMEGA]]
    T = 2.0 * math.pi / omega
    x = t / T
    c = math.floor(x)
    tol = BREAK_TOL * max(abs(x), 1.0)
    k = npc - 1
    for j in range(npc):
        nxt = P[opc + 4 * (j + 1)] if j + 1 < npc else 1.0
        if x < c + nxt - tol:
            k = j
            break
    if k == npc - 1 and x >= c + 1.0 - tol:   # on the start of the next cycle
        c += 1
        k = 0
    phase0 = P[opc + 4 * k]
    t_start = (c + phase0) * T
    t_end = (c + (P[opc + 4 * (k + 1)] if k + 1 < npc else 1.0)) * T
    slope = P[opc + 4 * k + 3]
    P[osc] = P[opc + 4 * k + 1]
    # beta at t_start, from the piece's value at its start phase
    P[osc + 1] = P[opc + 4 * k + 2]
    P[osc + 2] = slope / T
    P[osc + 3] = t_start
    P[osc + 4] = t_end
    P[osc + 5] = k
    return t_end


def friction_omega_term(t, P, I):
    """``d beta / d Omega`` at fixed ``t`` on the current piece, divided into the
    ``v_B`` direction by the caller: ``beta = beta_k + s (Omega t / 2 pi - c - phi_k)``."""
    osc = friction_layout(P, I)[5]
    return P[osc + 2] * t / P[I[I_OMEGA]]
