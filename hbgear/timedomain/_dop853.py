"""DOP853 with exact switching at the dead-zone boundaries: the compiled kernel.

Written in the subset of Python that numba compiles; :mod:`hbgear.timedomain.backend`
jits it.  The method is Dormand and Prince's 8(5,3) pair with its 7th-order
dense output (Hairer, Norsett and Wanner, *Solving ODEs I*, II.5; coefficients
from ``scipy.integrate._ivp.dop853_coefficients``, copied in
:mod:`hbgear.timedomain._dop853_coefficients`), with the step control of
``scipy.integrate.DOP853``.

Switching.  Every dead zone is integrated with its region *frozen*
(``r = +1``: ``u - b``; ``r = 0``: ``0``; ``r = -1``: ``u + b``), so the vector field
inside a step is smooth and the method keeps its order.  After each accepted
step a cubic Hermite interpolant of ``u = w . q`` (from ``u`` and ``u' = w . q'``
at both ends) flags a boundary crossing, the dense output locates the crossing
instant by bracketing root finding, the state there is taken from the dense
output, the region switches and the integration restarts.  The vector field is
continuous across ``u = +-b``, so no saltation is needed for the variational
columns.

State layout: ``y = [q, q', dq_1, dq'_1, ..., dq_ncol, dq'_ncol]``: the state
followed by ``ncol`` tangent vectors propagated by the Jacobian.  Optionally
one of them (``I[I_SENS] - 1``) is a parameter sensitivity: it also receives
``dF/dp`` (:func:`sensitivity_rhs`).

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

import numpy as np

from . import _dop853_coefficients as _coef

from ..model import elements as _elements

N_STAGES = _coef.N_STAGES                      # 12 stages of the 8th-order step
RK_A = np.ascontiguousarray(_coef.A[:N_STAGES, :N_STAGES])
RK_B = np.ascontiguousarray(_coef.B)
RK_C = np.ascontiguousarray(_coef.C[:N_STAGES])
RK_E3 = np.ascontiguousarray(_coef.E3)
RK_E5 = np.ascontiguousarray(_coef.E5)
RK_D = np.ascontiguousarray(_coef.D)
RK_A_EXTRA = np.ascontiguousarray(_coef.A[N_STAGES + 1:])
RK_C_EXTRA = np.ascontiguousarray(_coef.C[N_STAGES + 1:])
N_EXTENDED = _coef.N_STAGES_EXTENDED           # 16 with the dense-output stages
INTERP_POWER = _coef.INTERPOLATOR_POWER        # 7

SAFETY = 0.9          # step-size safety factor (as scipy's DOP853)
MIN_FACTOR = 0.2      # largest decrease of the step in one rejection
MAX_FACTOR = 10.0     # largest increase after an accepted step
ERROR_EXPONENT = -1.0 / 8.0   # 1 / (error estimator order + 1)
ROOT_ITER = 60        # bisection/secant iterations that locate a crossing
EDGE_TOL = 1e-12      # relative tolerance below which a boundary touch is no crossing

STATUS_OK = 0
STATUS_MAX_STEPS = 1
STATUS_STEP_TOO_SMALL = 2
STATUS_NONFINITE = 3
STATUS_CHATTER = 4
MAX_ZERO_EVENTS = 8    # consecutive switches without progress in time: Zeno chattering

# The element kinds: the codes of the element table (:mod:`hbgear.model.elements`),
# frozen by numba as compile-time constants.  A dead zone and a one-sided contact are
# both integrated on a switching surface (``I[I_ESW]``), with their frozen region.
KIND_DEADZONE = _elements.DEADZONE
KIND_CUBIC = _elements.CUBIC
KIND_LINEAR = _elements.LINEAR
KIND_UNILATERAL = _elements.UNILATERAL


# Layout of the packed system: one float array ``P`` and one int array ``I``
# (two arguments instead of fifteen: numba reference-counts every array it
# unpacks from a tuple, which cost more than the arithmetic of a call).
I_N, I_NE, I_NS, I_L, I_NF, I_LM = 0, 1, 2, 3, 4, 5
I_OA, I_OB, I_OW, I_OGAP, I_OMMEAN, I_OMC, I_OMS, I_OFMEAN, I_OFC, I_OFS, I_OWORK, I_OMEGA = range(6, 18)
I_KINDS, I_ESW, I_MORD, I_FORD, I_REG, I_UNIT = range(18, 24)
# Parameter sensitivity (optional, see :func:`sensitivity_rhs`): ``I[I_SENS]`` is
# one plus the tangent column that carries ``s = dx/dp`` (0: none), ``I[I_ODP]``
# the offset in ``P`` of the derivatives ``dP/dp`` of the data blocks (``A`` to
# ``fs``, laid out as in ``P``), ``I[I_DOMEGA]`` is 1 when ``p = Omega`` (the
# phases ``l Omega t`` then contribute ``l t`` times the quadrature terms).
I_SENS, I_ODP, I_DOMEGA = 24, 25, 26
# Friction: ``I[I_FRIC]`` is the offset in ``P`` of the friction block (0: none), laid out as
# [npieces, 0 (reserved), d (n), v_A (n), v_B (n), element mask (ne), pieces (4 per piece: phase, A,
# beta, d beta / d phase), piece scratch (FR_SCRATCH), per-element m g and m g' (2 ne)].
# Its data (up to the piece scratch) are part of what a parameter sensitivity differentiates:
# with friction, ``dP`` runs up to the end of the pieces (``I_OWORK`` and ``omega``: zeros).
I_FRIC = 27
# Region times: ``I[I_OACC]`` is the offset in ``P`` of ``3 ns`` accumulators, the time spent
# in regions -1, 0, +1 of every switching surface (``P[o + 3 s + r + 1]``), summed over the
# accepted steps (cut at the located switching instants): exact duty coefficients for the
# duty metrics NMDC and BMDC (:meth:`hbgear.timedomain.Flow.region_times`).
I_OACC = 28
# Zero blocks of a sensitivity's ``dP`` (bits of ``I[I_DSKIP]``, set by
# :func:`hbgear.timedomain.backend.with_sensitivity`): ``DSKIP_LINEAR``, ``dA`` and the
# mean force's derivative vanish; ``DSKIP_ELEMENTS``, the elements' data (``B``, ``W``,
# gaps, modulations) do.  ``F_p`` then skips their terms: for ``Omega`` only the forcing
# and the phases remain.
I_DSKIP = 29
DSKIP_LINEAR, DSKIP_ELEMENTS = 1, 2
I_HEADER = 30
FR_SCRATCH = 6        # current piece: A, beta at its start, d beta / dt, its start, its end, its index
BREAK_TOL = 8.0 * 2.2e-16  # an instant this close (relative) to a switching instant is on it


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


# ``g(u)`` and ``g'(u)`` of an element, a dead zone or a one-sided contact in the frozen
# region ``r`` of its switching surface, half-gap ``gap``: the element table's piece,
# ``element_slope(kind, u, r, gap)``, jitted inline by the backend
element_slope = _elements.piece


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
    scratch for :func:`sensitivity_rhs`); reads the trig scratch ``rhs`` has
    filled and the piece set by :func:`friction_piece`."""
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


def sensitivity_rhs(t, y, out, P, I, base):
    """Add ``dF/dp (t, y)`` to the velocity rows of the tangent column at ``base``.

    With the first-order form ``x' = F(t, x; p)``, the column then obeys the
    sensitivity equation ``s' = F_x s + F_p`` (``s(0) = 0`` gives ``dx/dp``).
    ``F_p`` is assembled from the derivatives ``dP`` of the packed blocks
    (at ``P[I[I_ODP] + offset]``):

    .. math::

        F_p = dA\\,x + df_0 + \\sum_l (df_{c,l} c_l + df_{s,l} s_l)
              - \\sum_e [dB_e m_e g_e + B_e (dm_e g_e + m_e g'_e\\, dw_e \\cdot q
              + m_e \\partial_b g_e\\, db_e)]

    plus, when ``I[I_DOMEGA]``, the phase terms ``l t (-f_{c,l} s_l + f_{s,l} c_l)``
    in the forcing and in ``dm_e``.  The regions are the frozen ones of ``rhs``,
    so ``F_p`` is exact inside each region; ``F`` is continuous across the
    boundaries, so ``s`` needs no jump there.  With friction, the friction
    term's derivative follows (:func:`friction_sensitivity`); its switching
    instants do not move with ``p`` (only with ``Omega``: the jump of
    :func:`_friction_omega_jump`).  Reads the trig scratch that ``rhs`` has
    just filled.
    """
    n = I[I_N]
    ne = I[I_NE]
    L = I[I_L]
    nf = I[I_NF]
    lm = I[I_LM]
    n2 = 2 * n
    d = I[I_ODP]
    dom = I[I_DOMEGA] != 0
    skip = I[I_DSKIP]
    oA = I[I_OA]
    oB = I[I_OB]
    oW = I[I_OW]
    ow = I[I_OWORK]
    ofm = I[I_OFMEAN]
    if skip & DSKIP_LINEAR == 0:
        for i in range(n):
            acc = P[d + ofm + i]
            row = oA + i * n2
            for j in range(n2):
                acc += P[d + row + j] * y[j]
            out[base + n + i] += acc
    ofc = I[I_OFC]
    ofs = I[I_OFS]
    oford = I[I_FORD]
    for l in range(nf):
        o = I[oford + l]
        c = P[ow + o]
        sn = P[ow + L + 1 + o]
        for i in range(n):
            v = P[d + ofc + l * n + i] * c + P[d + ofs + l * n + i] * sn
            if dom:
                v += o * t * (P[ofs + l * n + i] * c - P[ofc + l * n + i] * sn)
            out[base + n + i] += v
    okind = I[I_KINDS]
    oesw = I[I_ESW]
    omord = I[I_MORD]
    oreg = I[I_REG]
    ogap = I[I_OGAP]
    omm = I[I_OMMEAN]
    omc = I[I_OMC]
    oms = I[I_OMS]
    ofr = I[I_FRIC]
    dfn = 0.0
    if skip & DSKIP_ELEMENTS != 0:     # only the phases of the modulations move
        if dom:
            dfn = _phase_sensitivity(t, y, out, P, I, base)
        if ofr > 0:
            friction_sensitivity(t, y, out, P, I, base, dfn)
        return
    for e in range(ne):
        u = 0.0
        duw = 0.0
        for j in range(n):
            u += P[oW + e * n + j] * y[j]
            duw += P[d + oW + e * n + j] * y[j]
        m = P[omm + e]
        dm = P[d + omm + e]
        for l in range(lm):
            o = I[omord + e * lm + l]
            if o > 0:
                c = P[ow + o]
                sn = P[ow + L + 1 + o]
                mc = P[omc + e * lm + l]
                ms = P[oms + e * lm + l]
                m += mc * c + ms * sn
                dm += P[d + omc + e * lm + l] * c + P[d + oms + e * lm + l] * sn
                if dom:
                    dm += o * t * (ms * c - mc * sn)
        kind = I[okind + e]
        dgap = 0.0
        r, gap = 0, 0.0
        if kind == KIND_DEADZONE or kind == KIND_UNILATERAL:
            sw = I[oesw + e]
            r, gap = I[oreg + sw], P[ogap + sw]
            dgap = -P[d + ogap + sw] if r == 1 else (P[d + ogap + sw] if r == -1 else 0.0)
        g, dg = element_slope(kind, u, r, gap)
        a = dm * g + m * (dg * duw + dgap)
        for i in range(n):
            out[base + n + i] -= P[d + oB + e * n + i] * m * g + P[oB + e * n + i] * a
        if ofr > 0 and P[ofr + 2 + 3 * n + e] != 0.0:
            dfn += a
    if ofr > 0:
        friction_sensitivity(t, y, out, P, I, base, dfn)


def _phase_sensitivity(t, y, out, P, I, base):
    """The elements' part of ``F_p`` for ``p = Omega`` when their data do not depend on it:
    ``- B_e g_e dm_e`` with ``dm_e = sum_l l t (ms c_l - mc s_l)``.  Returns the sum of
    ``g_e dm_e`` over the friction-loaded elements (for :func:`friction_sensitivity`)."""
    n = I[I_N]
    ne = I[I_NE]
    L = I[I_L]
    lm = I[I_LM]
    oB = I[I_OB]
    oW = I[I_OW]
    ow = I[I_OWORK]
    okind = I[I_KINDS]
    oesw = I[I_ESW]
    omord = I[I_MORD]
    oreg = I[I_REG]
    ogap = I[I_OGAP]
    omc = I[I_OMC]
    oms = I[I_OMS]
    ounit = I[I_UNIT]
    ofr = I[I_FRIC]
    dfn = 0.0
    for e in range(ne):
        dm = 0.0
        for l in range(lm):
            o = I[omord + e * lm + l]
            if o > 0:
                dm += o * t * (P[oms + e * lm + l] * P[ow + o] - P[omc + e * lm + l] * P[ow + L + 1 + o])
        if dm == 0.0:
            continue
        k = I[ounit + e]
        if k >= 0:
            u = y[k]
        else:
            u = 0.0
            for j in range(n):
                u += P[oW + e * n + j] * y[j]
        kind = I[okind + e]
        r, gap = 0, 0.0
        if kind == KIND_DEADZONE or kind == KIND_UNILATERAL:
            sw = I[oesw + e]
            r, gap = I[oreg + sw], P[ogap + sw]
        g, _ = element_slope(kind, u, r, gap)
        a = dm * g
        for i in range(n):
            out[base + n + i] -= P[oB + e * n + i] * a
        if ofr > 0 and P[ofr + 2 + 3 * n + e] != 0.0:
            dfn += a
    return dfn


def friction_sensitivity(t, y, out, P, I, base, dfn):
    """Add the friction's ``F_p`` to the velocity rows of the sensitivity column at ``base``.

    With ``f = A v_A + beta v_B`` (``v`` premultiplied by ``mu M^-1``) and
    ``F_n = sum_e m_e g_e + d . q'``,

    .. math::

        \\partial_p (f F_n) = (dA\\, v_A + A\\, dv_A + d\\beta\\, v_B + \\beta\\, dv_B) F_n
              + f\\, (dd \\cdot q' + \\sum_{e \\in E} a_e)

    where ``a_e = d(m_e g_e)/dp`` at fixed state (``dfn``, summed by
    :func:`sensitivity_rhs` over the friction's elements), ``dA``, ``dbeta`` come
    from the derivatives of the current piece's ``A``, ``beta_k`` and slope (the
    phases are fixed: :func:`hbgear.timedomain.backend.parameter_derivative`
    refuses a parameter that moves them), and, when ``I[I_DOMEGA]``, ``dbeta``
    gains ``beta``'s phase term (:func:`friction_omega_term`).  Reads the
    ``m g`` that :func:`friction_rhs` has left in the scratch.
    """
    n = I[I_N]
    ne = I[I_NE]
    d = I[I_ODP]
    od, ova, ovb, omask, opc, osc, oel = friction_layout(P, I)
    A = P[osc]
    dt = t - P[osc + 3]
    beta = P[osc + 1] + P[osc + 2] * dt
    k = int(P[osc + 5])
    omega = P[I[I_OMEGA]]
    dA = P[d + opc + 4 * k + 1]
    dbeta = P[d + opc + 4 * k + 2] + P[d + opc + 4 * k + 3] * dt * omega / (2.0 * math.pi)
    if I[I_DOMEGA] != 0:
        dbeta += friction_omega_term(t, P, I)
    fn = 0.0
    for j in range(n):
        fn += P[od + j] * y[n + j]
        dfn += P[d + od + j] * y[n + j]
    for e in range(ne):
        if P[omask + e] != 0.0:
            fn += P[oel + 2 * e]
    for i in range(n):
        f = A * P[ova + i] + beta * P[ovb + i]
        df = dA * P[ova + i] + A * P[d + ova + i] + dbeta * P[ovb + i] + beta * P[d + ovb + i]
        out[base + n + i] -= f * dfn + df * fn


def full_rhs(t, y, out, P, I, ncol, sens=False, fric=False):
    """``rhs``, plus the friction when ``fric`` (:func:`friction_rhs`), plus the
    sensitivity column when ``sens``.  ``sens`` is a trailing
    argument with a default so that numba compiles the callers that omit it
    with a literal ``False``: the plain path carries no trace of the sensitivity."""
    rhs(t, y, out, P, I, ncol)
    if fric:
        friction_rhs(t, y, out, P, I, ncol)
    if sens:
        sc = I[I_SENS] - 1
        if sc >= 0 and sc < ncol:
            sensitivity_rhs(t, y, out, P, I, 2 * I[I_N] * (sc + 1))


def rk_step(t, y, f, h, K, ynew, P, I, ncol, tmp, sens=False, fric=False):
    """One DOP853 step from ``(t, y)`` with ``f = F(t, y)``; fills ``K`` (its row
    ``N_STAGES`` is ``F(t + h, ynew)``) and ``ynew``.  Loops run over the stage
    outside and the component inside (contiguous), skipping zero coefficients."""
    m = y.shape[0]
    for i in range(m):
        K[0, i] = f[i]
    for s in range(1, N_STAGES):
        for i in range(m):
            tmp[i] = y[i]
        for j in range(s):
            a = RK_A[s, j] * h
            if a != 0.0:
                for i in range(m):
                    tmp[i] += a * K[j, i]
        full_rhs(t + RK_C[s] * h, tmp, K[s], P, I, ncol, sens, fric)
    for i in range(m):
        ynew[i] = y[i]
    for j in range(N_STAGES):
        bj = RK_B[j] * h
        if bj != 0.0:
            for i in range(m):
                ynew[i] += bj * K[j, i]
    full_rhs(t + h, ynew, K[N_STAGES], P, I, ncol, sens, fric)


def error_norm(y, ynew, K, h, rtol, atol, work, m):
    """scipy's DOP853 error norm of the last step over the first ``m`` components (the
    state: tangent columns follow the state's steps, see :func:`integrate`); ``work``
    is scratch, shape (2, >= m)."""
    for i in range(m):
        work[0, i] = 0.0
        work[1, i] = 0.0
    for j in range(N_STAGES + 1):
        c5 = RK_E5[j]
        c3 = RK_E3[j]
        for i in range(m):
            work[0, i] += c5 * K[j, i]
            work[1, i] += c3 * K[j, i]
    e5 = 0.0
    e3 = 0.0
    for i in range(m):
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        e5 += (work[0, i] / sc) ** 2
        e3 += (work[1, i] / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * m)


def dense_coefficients(t, y, ynew, h, K, Fd, P, I, ncol, tmp, sens=False, fric=False):
    """The 7 polynomial coefficients of the dense output of the last step."""
    m = y.shape[0]
    for s in range(N_STAGES + 1, N_EXTENDED):
        for i in range(m):
            acc = 0.0
            for j in range(s):
                acc += RK_A_EXTRA[s - N_STAGES - 1, j] * K[j, i]
            tmp[i] = y[i] + h * acc
        full_rhs(t + RK_C_EXTRA[s - N_STAGES - 1] * h, tmp, K[s], P, I, ncol, sens, fric)
    for i in range(m):
        dy = ynew[i] - y[i]
        Fd[0, i] = dy
        Fd[1, i] = h * K[0, i] - dy
        Fd[2, i] = 2.0 * dy - h * (K[N_STAGES, i] + K[0, i])
        for r in range(INTERP_POWER - 3):
            acc = 0.0
            for j in range(N_EXTENDED):
                acc += RK_D[r, j] * K[j, i]
            Fd[3 + r, i] = h * acc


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


def _region_bounds(r, gap):
    """The interval of ``u`` that region ``r`` is valid on.

    ``gap > 0``: a dead zone, regions -1, 0, +1 split at ``-gap`` and ``gap``.
    ``gap < 0``: a one-sided surface (a unilateral contact) at ``u = -gap``:
    region 0 below it, +1 above, no region -1.
    """
    if gap < 0.0:
        if r == 1:
            return -gap, np.inf
        return -np.inf, -gap
    if r == 1:
        return gap, np.inf
    if r == -1:
        return -np.inf, -gap
    return -gap, gap


def initial_regions(y, sw_w, sw_gap, reg):
    """Regions from the position (ties at the boundary go by the velocity)."""
    n = sw_w.shape[1]
    for s in range(sw_w.shape[0]):
        u = 0.0
        du = 0.0
        for j in range(n):
            u += sw_w[s, j] * y[j]
            du += sw_w[s, j] * y[n + j]
        b = sw_gap[s]
        if b < 0.0:                      # one-sided surface at u = -b
            reg[s] = 1 if (u > -b or (u == -b and du > 0)) else 0
        elif u > b or (u == b and du > 0):
            reg[s] = 1
        elif u < -b or (u == -b and du < 0):
            reg[s] = -1
        else:
            reg[s] = 0


def _first_exit(p0, p1, d0, d1, lo, hi, tol, work):
    """Earliest theta in (0, 1] where the Hermite cubic leaves [lo - tol, hi + tol]
    (checked at the interior extrema and the end); -1 if it stays inside."""
    cand = 2.0
    cnt = hermite_extremum_thetas(p0, p1, d0, d1, work)
    for k in range(cnt):
        v = hermite(work[k], p0, p1, d0, d1)
        if (v < lo - tol or v > hi + tol) and work[k] < cand:
            cand = work[k]
    if cand > 1.0 and (p1 < lo - tol or p1 > hi + tol):
        cand = 1.0
    return cand if cand <= 1.0 else -1.0


LOCATE_SAMPLES = 16   # dense samples that find where a trajectory starting on a boundary goes
LOCATE_GEOMETRIC = 26  # ... preceded by samples at theta = 2^-30 .. 2^-5 (see _locate)


def _locate(y, Fd, w, n, level, theta_out, sign_in, tol):
    """First root in (0, 1] of ``g = sign_in (w . q(theta) - level)`` where ``g``
    goes from inside (``> 0``) to outside, found by the Illinois method on the
    dense output.  ``theta_out`` is where the Hermite test saw the exit.

    A trajectory that starts on the boundary (``|g| <= tol``, just after a
    switch) is first followed inward; if it leaves at once the switch happens
    at ``theta = 0``.  Returns -1 when the dense output does not leave the region.
    """
    a = 0.0
    fa = (dense_dot(0.0, y, Fd, w, 0) - level) * sign_in
    if fa < -tol:
        return 0.0
    if fa <= tol:
        found = False
        for j in range(1 - LOCATE_GEOMETRIC, LOCATE_SAMPLES + 1):
            # geometric samples 2^-30 .. 2^-5 first, then uniform ones: a brief dip
            # inside (an orbit close to grazing) is seen however short it is
            th = j / LOCATE_SAMPLES if j > 0 else 2.0 ** (j - 5)
            g = (dense_dot(th, y, Fd, w, 0) - level) * sign_in
            if g > tol:
                a, fa = th, g
                found = True
                break
            if g < -tol:
                return 0.0
        if not found:
            return -1.0
    b = max(theta_out, a)
    fb = (dense_dot(b, y, Fd, w, 0) - level) * sign_in
    if fb > 0.0:
        b = 1.0
        fb = (dense_dot(1.0, y, Fd, w, 0) - level) * sign_in
        if fb > 0.0:
            return -1.0
    side = 0
    for _ in range(ROOT_ITER):
        c = (a * fb - b * fa) / (fb - fa)
        fc_ = (dense_dot(c, y, Fd, w, 0) - level) * sign_in
        if fc_ > 0.0:
            a, fa = c, fc_
            if side == -1:
                fb *= 0.5
            side = -1
        else:
            b, fb = c, fc_
            if side == 1:
                fa *= 0.5
            side = 1
        if b - a < 1e-15 or fc_ == 0.0:
            break
    return b


def _extremum(y, Fd, obs, n, out_theta):
    """Root of the dense ``q'[obs]`` in (0, 1) (it changes sign over the step)."""
    a = 0.0
    b = 1.0
    va = _dense_comp(0.0, y, Fd, n + obs)
    for _ in range(ROOT_ITER):
        c = 0.5 * (a + b)
        vc = _dense_comp(c, y, Fd, n + obs)
        if (vc > 0) == (va > 0):
            a, va = c, vc
        else:
            b = c
        if b - a < 1e-13:
            break
    out_theta[0] = 0.5 * (a + b)
    return _dense_comp(out_theta[0], y, Fd, obs)


def _dense_comp(theta, y, Fd, i):
    acc = 0.0
    for k in range(INTERP_POWER - 1, -1, -1):
        acc += Fd[k, i]
        if (INTERP_POWER - 1 - k) % 2 == 0:
            acc *= theta
        else:
            acc *= 1.0 - theta
    return acc + y[i]


def _friction_omega_jump(t, y, K, f, P, I, ncol):
    """Add ``(F+ - F-) t / Omega`` to the ``Omega``-sensitivity column at a friction
    switching instant ``t = (c + phi) 2 pi / Omega`` (``dt/dOmega = -t / Omega``).
    ``K[N_STAGES]`` holds ``F-`` (the field at the end of the step, old piece)."""
    n = I[I_N]
    sc = I[I_SENS] - 1
    if sc < 0 or sc >= ncol:
        return
    full_rhs(t, y, f, P, I, ncol, False, True)
    base = 2 * n * (sc + 1)
    omega = P[I[I_OMEGA]]
    for i in range(n, 2 * n):
        y[base + i] += (f[i] - K[N_STAGES, i]) * t / omega


def integrate(P, I, y, t0, t1, ncol, rtol, atol, h, hmax, t_out, y_out,
              obs, ext, sw_w, sw_gap, max_steps, counters, sens=False, fric=False):
    """Integrate ``y`` (in place) from ``t0`` to ``t1``, switching regions exactly.

    Parameters
    ----------
    y : ndarray, shape (m,)
        State (and tangent columns), overwritten with the state at ``t1``.
    P, I : ndarray
        The packed system (:func:`hbgear.timedomain.backend.pack`); the current
        region of each switching surface lives in ``I`` and is updated in place.
    h : float
        Proposed first step.
    t_out : ndarray, shape (k,)
        Increasing output instants in ``[t0, t1]``; ``y_out[k]`` receives the state.
    obs : int
        Index of the observed coordinate (``lam``); its extremes go to ``ext``.
        ``obs < 0`` disables the tracking.
    ext : ndarray, shape (2,)
        Running ``[min, max]`` of ``q[obs]``, updated in place.
    counters : ndarray of int64, shape (3,)
        ``[steps, rejected, events]``, incremented.
    sens : bool
        Integrate the sensitivity column of ``I[I_SENS]`` (see :func:`full_rhs`).
    fric : bool
        The model has friction (``I[I_FRIC] > 0``): add it, and stop at its
        switching instants. Like ``sens``, a trailing default: the callers that
        omit it compile without any of the friction code.

    Returns
    -------
    status : int
    h : float
        The step proposed for the next call.
    """
    m = y.shape[0]
    n = I[I_N]
    ns = sw_w.shape[0]
    oreg = I[I_REG]
    K = np.empty((N_EXTENDED, m))
    Fd = np.empty((INTERP_POWER, m))
    ynew = np.empty(m)
    tmp = np.empty(m)
    f = np.empty(m)
    work = np.empty(4)
    ework = np.empty((2, 2 * n))
    th = np.empty(1)
    t = t0
    iout = 0
    while iout < t_out.shape[0] and t_out[iout] <= t0:
        for i in range(m):
            y_out[iout, i] = y[i]
        iout += 1
    if obs >= 0:
        ext[0] = min(ext[0], y[obs])
        ext[1] = max(ext[1], y[obs])
    t_brk = np.inf
    if fric:
        t_brk = friction_piece(t, P, I)
    full_rhs(t, y, f, P, I, ncol, sens, fric)
    steps = 0
    zero_events = 0
    # last accepted step in each region of each switch: after a switch the
    # step restarts from what worked there before (free flight takes steps
    # about 1.6 times longer than contact, and reusing them is a rejection).
    h_region = np.zeros(3 * max(ns, 1))
    while t < t1:
        if steps >= max_steps:
            return STATUS_MAX_STEPS, h
        hmin = 10.0 * (np.nextafter(t, np.inf) - t)
        h = min(h, hmax)
        h_prop = h
        rejected = False
        while True:
            if h < hmin:
                return STATUS_STEP_TOO_SMALL, h
            t_stop = min(t1, t_brk)
            last = t + h >= t_stop
            if last:
                h = t_stop - t
            rk_step(t, y, f, h, K, ynew, P, I, ncol, tmp, sens, fric)
            err = error_norm(y, ynew, K, h, rtol, atol, ework, 2 * n)
            if not math.isfinite(err):
                return STATUS_NONFINITE, h
            if err < 1.0:
                factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_next = h * factor
                break
            h *= max(MIN_FACTOR, SAFETY * err ** ERROR_EXPONENT)
            rejected = True
            counters[1] += 1
        steps += 1
        counters[0] += 1
        for s in range(ns):
            h_region[3 * s + I[oreg + s] + 1] = h
        # Earliest exit of a switching variable from its frozen region.
        theta_e = 2.0
        s_e = -1
        new_r = 0
        dense_ready = False
        for s in range(ns):
            u0 = 0.0
            u1 = 0.0
            du0 = 0.0
            du1 = 0.0
            for j in range(n):
                u0 += sw_w[s, j] * y[j]
                u1 += sw_w[s, j] * ynew[j]
                du0 += sw_w[s, j] * y[n + j]
                du1 += sw_w[s, j] * ynew[n + j]
            lo, hi = _region_bounds(I[oreg + s], sw_gap[s])
            tol = EDGE_TOL * (1.0 + abs(sw_gap[s]))
            cand = _first_exit(u0, u1, h * du0, h * du1, lo, hi, tol, work)
            if cand < 0.0:
                continue
            if not dense_ready:
                dense_coefficients(t, y, ynew, h, K, Fd, P, I, ncol, tmp, sens, fric)
                dense_ready = True
            # which boundary: the one the cubic violates at cand
            v = hermite(cand, u0, u1, h * du0, h * du1)
            if v > hi:
                level, sign_in = hi, -1.0
            else:
                level, sign_in = lo, 1.0
            root = _locate(y, Fd, sw_w[s], n, level, cand, sign_in, tol)
            if root >= 0.0 and root < theta_e:
                theta_e = root
                s_e = s
                if I[oreg + s] != 0:
                    new_r = 0
                else:
                    new_r = 1 if sign_in < 0 else -1
        theta_end = theta_e if s_e >= 0 else 1.0
        t_end = t + theta_end * h if (s_e >= 0 or not last) else t_stop
        oacc = I[I_OACC]
        for s in range(ns):
            P[oacc + 3 * s + I[oreg + s] + 1] += t_end - t
        # outputs inside the (possibly shortened) step
        while iout < t_out.shape[0] and t_out[iout] <= t_end:
            if t_out[iout] == t_end and s_e < 0:
                for i in range(m):
                    y_out[iout, i] = ynew[i]
            else:
                if not dense_ready:
                    dense_coefficients(t, y, ynew, h, K, Fd, P, I, ncol, tmp, sens, fric)
                    dense_ready = True
                dense_eval((t_out[iout] - t) / h, y, Fd, tmp)
                for i in range(m):
                    y_out[iout, i] = tmp[i]
            iout += 1
        if obs >= 0:
            v0 = y[n + obs]
            if s_e >= 0:
                if not dense_ready:
                    dense_coefficients(t, y, ynew, h, K, Fd, P, I, ncol, tmp, sens, fric)
                    dense_ready = True
                v1 = _dense_comp(theta_end, y, Fd, n + obs)
            else:
                v1 = ynew[n + obs]
            if (v0 > 0.0) != (v1 > 0.0) and v0 != 0.0:
                if not dense_ready:
                    dense_coefficients(t, y, ynew, h, K, Fd, P, I, ncol, tmp, sens, fric)
                    dense_ready = True
                lam_x = _extremum(y, Fd, obs, n, th)
                if th[0] <= theta_end:
                    ext[0] = min(ext[0], lam_x)
                    ext[1] = max(ext[1], lam_x)
        if s_e >= 0:
            dense_eval(theta_e, y, Fd, tmp)
            for i in range(m):
                y[i] = tmp[i]
            I[oreg + s_e] = new_r
            if theta_e == 0.0:
                zero_events += 1
                if zero_events > MAX_ZERO_EVENTS:
                    return STATUS_CHATTER, h
            else:
                zero_events = 0
            counters[2] += 1
            t = t_end
            h = max(h_next, hmin * 2)
            h_known = h_region[3 * s_e + new_r + 1]
            if h_known > 0.0:
                h = max(min(h, h_known), hmin * 2)
        else:
            for i in range(m):
                y[i] = ynew[i]
            t = t_end
            h = h_next
            if fric and last and t_stop == t_brk:
                # on a friction switching instant: next piece (and the Omega jump)
                t_brk = friction_piece(t, P, I)
                if sens and I[I_DOMEGA] != 0:
                    _friction_omega_jump(t, y, K, f, P, I, ncol)
        if obs >= 0:
            ext[0] = min(ext[0], y[obs])
            ext[1] = max(ext[1], y[obs])
        full_rhs(t, y, f, P, I, ncol, sens, fric)
    return STATUS_OK, max(h, h_prop) if steps > 0 else h
