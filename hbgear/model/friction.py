"""Tooth friction of the equivalent spur gear pair 
(the friction model of the miter gear paper with tooth friction, backlash and bearing
clearance, its sections 1.1 and 1.2).

The friction force on each tooth pair in contact is ``mu s_p F_p`` along the
tooth profile (perpendicular to the line of action, in the transverse plane of
the equivalent Tredgold spur gear), with ``s_p = sign(Delta_p)`` the sliding
direction, which reverses where the contact position ``Delta_p`` along the
line of action passes the pitch point.  The contact positions follow the
nominal rotation: they advance by one base pitch per mesh cycle
(He, Gunda and Singh 2007, *J. Sound Vib.* 301, 927-949, their friction arms
``X_p(t)``; the load is shared equally by the pairs in contact, as in Vaishya
and Singh 2001, *J. Sound Vib.* 248, 671-694).

With the mesh phase ``phi = frac(Omega tau / 2 pi)``, ``phi = 0`` the middle of
the double-contact zone (where ``k(tau) = 1 + alpha cos(Omega tau)`` peaks),
a pair enters at ``phi_in = -(eps - 1) / 2`` and is at

.. math::

    \\Delta_p(\\phi) / p_b = -l_a + (\\phi - \\phi_{in} + p), \\qquad
    -l_a \\le \\Delta_p / p_b \\le l_r,

with the approach and recess lengths ``l_a, l_r`` in base pitches.  The net
friction of the mesh is ``mu F_n sum_p w_p s_p`` and its moment arms on the
two gears are ``S_1 = r_b1 tan alpha + Delta`` and ``S_2 = r_b2 tan alpha - Delta``
(virtual base radii).  Two piecewise-linear functions of the phase carry them:

.. math::

    A(\\phi) = \\sum_p w_p s_p \\in \\{-1, 0, 1\\}, \\qquad
    \\beta(\\phi) = \\sum_p w_p s_p \\Delta_p / p_b,

which switch at the entry and exit of pairs and at the pitch point.  For a
miter pair (``z1 = z2``) the pitch point is passed at ``phi = 1/2``, in the
middle of the single-contact zone.
"""
from __future__ import annotations

import math

import numpy as np

from .system import Friction

PHASE_MERGE = 1e-12   # switching phases closer than this are one


def contact_positions(phase, approach, recess, contact_ratio):
    """Contact positions ``Delta_p / p_b`` of the pairs in contact at ``phase``.

    Parameters
    ----------
    phase : float
        Mesh phase (any real; taken modulo 1).
    approach, recess : float
        ``l_a, l_r`` in base pitches.
    contact_ratio : float

    Returns
    -------
    ndarray
        The positions in ``[-l_a, l_r]``, increasing.
    """
    phi_in = -(contact_ratio - 1) / 2
    x = (phase - phi_in) % 1.0 - approach
    out = [x + p for p in range(-2, 3)]
    return np.array([v for v in out if -approach <= v <= recess])


def schedule(approach, recess):
    """The pieces of ``A`` and ``beta`` over one mesh cycle.

    Parameters
    ----------
    approach, recess : float
        Lengths of approach and recess in base pitches; their sum, the
        contact ratio, must be in (1, 2).

    Returns
    -------
    phases, signs, arms, slopes : tuple of float
        Piece starts in ``[0, 1)``, ``A``, ``beta`` at each start and ``d beta/d phi``.
    """
    eps = approach + recess
    if not 1 < eps < 2:
        raise ValueError(f"contact ratio must be in (1, 2), got {eps!r}")
    phi_in = -(eps - 1) / 2
    cuts = {0.0, phi_in % 1.0, (phi_in + eps) % 1.0, (phi_in + approach) % 1.0}
    cuts = sorted(c for c in cuts if c < 1.0 - PHASE_MERGE)
    merged = [cuts[0]]
    for c in cuts[1:]:
        if c - merged[-1] > PHASE_MERGE:
            merged.append(c)
    ends = merged[1:] + [1.0]
    signs, arms, slopes = [], [], []
    for start, end in zip(merged, ends):
        mid = 0.5 * (start + end)
        pos = contact_positions(mid, approach, recess, eps)
        s = np.sign(pos)
        A = float(np.mean(s))
        # beta is linear on the piece: positions advance with slope 1 in the phase
        beta_mid = float(np.mean(s * pos))
        signs.append(A)
        slopes.append(A)
        arms.append(beta_mid - A * (mid - start))
    return tuple(merged), tuple(signs), tuple(arms), tuple(slopes)


def pitch_point_phases(approach, recess):
    """Phases in ``[0, 1)`` at which a pair passes the pitch point (``Delta = 0``)."""
    eps = approach + recess
    return ((-(eps - 1) / 2 + approach) % 1.0,)


def friction_vectors(design, params):
    """``v_A`` and ``v_B`` of the 7-DOF model, consistent formulation (LHS form).

    The friction force on gear 1 is ``+mu s F_n d``, on gear 2 ``-mu s F_n d``,
    with the profile direction ``d = (cos a cos d1, -cos a sin d1, sin a)`` in
    the coordinates of ``lam`` (``s = (a1, -a2, -a3, -a1, a2, a3)``); its
    generalised forces on the torsions ``u_j = R_mj theta_j`` are
    ``+mu s F_n S_1 / r_v1`` and ``-mu s F_n S_2 / r_v2``.  Mass-normalised and
    with the torsions eliminated as in :mod:`hbgear.model.derivation`:

    .. math::

        v_A = (-k_{h1} d, k_{h2} d, a_3 \\sin\\alpha_n), \\qquad
        v_B = (0, \\ldots, 0, a_3 p_b (1/(\\mu_1 r_{v1}) - 1/(\\mu_2 r_{v2})))

    ``v_B`` vanishes for a miter pair: the friction arms ``S_1 + S_2`` sum to a
    constant, and only the rigid-body rotation (not modelled) feels their variation.

    Returns
    -------
    v_A, v_B : ndarray, shape (7,)
    """
    g = design.geometry
    an = math.radians(design.pressure_angle)
    d1 = g.delta1
    d = np.array([math.cos(an) * math.cos(d1), -math.cos(an) * math.sin(d1), math.sin(an)])
    a3 = math.cos(an)
    mu1, mu2 = g.torsional_mass1 / g.equivalent_mass, g.torsional_mass2 / g.equivalent_mass
    v_a = np.concatenate([-params.kh1 * d, params.kh2 * d, [a3 * math.sin(an)]])
    v_b = np.zeros(7)
    v_b[6] = a3 * g.base_pitch * (1 / (mu1 * g.virtual_radius1) - 1 / (mu2 * g.virtual_radius2))
    return v_a, v_b


def mesh_friction(design, params, mesh_elements, lam_index=6):
    """The :class:`~hbgear.model.system.Friction` of ``design`` (``params`` its
    :meth:`~hbgear.model.design.GearPairDesign.gear_params`)."""
    g = design.geometry
    phases, signs, arms, slopes = schedule(g.approach / g.base_pitch, g.recess / g.base_pitch)
    v_a, v_b = friction_vectors(design, params)
    damping = np.zeros(7)
    damping[lam_index] = 2 * params.xi_h
    return Friction(design.mu, tuple(mesh_elements), damping, v_a, v_b, phases, signs, arms,
                    slopes)
