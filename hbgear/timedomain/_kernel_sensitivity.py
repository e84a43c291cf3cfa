"""The parameter sensitivity of the DOP853 kernel's right-hand side: ``dF/dp``, added to
the tangent column that carries ``s = dx/dp``.

Written in the subset of Python that numba compiles; :mod:`hbgear.timedomain.backend`
jits it after :mod:`hbgear.timedomain._kernel_rhs` (whose friction layout it reads)
and before the integrator :mod:`hbgear.timedomain._dop853`, whose ``full_rhs`` adds
it.  The derivatives ``dP/dp`` of the packed data come from
:func:`hbgear.timedomain.backend.parameter_derivative` and
:func:`~hbgear.timedomain.backend.omega_derivative`; the layout is
:mod:`hbgear.timedomain._kernel_layout`'s.
"""
import math

from ..model import elements as _elements
from . import _kernel_rhs as _rhs
from ._kernel_layout import (DSKIP_ELEMENTS, DSKIP_LINEAR, I_DOMEGA, I_DSKIP, I_ESW, I_FORD,
                             I_FRIC, I_KINDS, I_L, I_LM, I_MORD, I_N, I_NE, I_NF, I_OA, I_OB,
                             I_ODP, I_OFC, I_OFMEAN, I_OFS, I_OGAP, I_OMC, I_OMEGA, I_OMMEAN,
                             I_OMS, I_OW, I_OWORK, I_REG, I_UNIT, KIND_DEADZONE,
                             KIND_UNILATERAL)

# ``g(u)`` and ``g'(u)`` of an element in the frozen region ``r`` of its switching surface
# (as :data:`hbgear.timedomain._kernel_rhs.element_slope`): the element table's piece,
# jitted inline by the backend
element_slope = _elements.piece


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
    :func:`hbgear.timedomain._dop853._friction_omega_jump`).  Reads the trig scratch that
    ``rhs`` has just filled.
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
    gains ``beta``'s phase term (:func:`hbgear.timedomain._kernel_rhs.friction_omega_term`).
    Reads the ``m g`` that :func:`hbgear.timedomain._kernel_rhs.friction_rhs` has left in
    the scratch.
    """
    n = I[I_N]
    ne = I[I_NE]
    d = I[I_ODP]
    od, ova, ovb, omask, opc, osc, oel = _rhs.friction_layout(P, I)
    A = P[osc]
    dt = t - P[osc + 3]
    beta = P[osc + 1] + P[osc + 2] * dt
    k = int(P[osc + 5])
    omega = P[I[I_OMEGA]]
    dA = P[d + opc + 4 * k + 1]
    dbeta = P[d + opc + 4 * k + 2] + P[d + opc + 4 * k + 3] * dt * omega / (2.0 * math.pi)
    if I[I_DOMEGA] != 0:
        dbeta += _rhs.friction_omega_term(t, P, I)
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
