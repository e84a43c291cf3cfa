"""The 7-DOF miter gear pair as a :class:`~hbgear.model.system.System` (docs: Theory, the model).

.. math::

    M q'' + C q' + K q + n_0 f(\\lambda) + n_1 (k(\\tau) - 1) f(\\lambda)
        = F_m + f_v \\cos(\\Omega \\tau) + f_e \\Omega^2 \\cos(\\Omega \\tau + \\phi_e)

with ``q = [x1, y1, z1, x2, y2, z2, lam]``. The matrices come from the sympy
derivation in :mod:`hbgear.model.derivation`; in the ``seed`` formulation
``n_1 = a_3 e_7``, in the ``consistent`` one the modulated mesh force also
reaches the bearings.  The phases ``phi_k`` (of the first stiffness harmonic) and
``phi_e`` (of the transmission error) belong to the excitation, not to the symbolic
matrices: they enter the element's :class:`~hbgear.model.system.Modulation` and the
forcing's :class:`~hbgear.model.system.Harmonic` (its cosine and sine parts).
"""
from __future__ import annotations

import math

import numpy as np

from .derivation import COORDINATES, numeric_matrices
from .params import GearParams
from .system import Element, Harmonic, MeshInfo, Modulation, System

LAM = 6  # index of the dynamic transmission error in q


def gear_system(params: GearParams | None = None) -> System:
    """Build the 7-DOF gear model for ``params`` (default: the ``miter7`` preset)."""
    params = GearParams() if params is None else params
    if not isinstance(params, GearParams):
        raise ValueError(f"params must be a GearParams, got {type(params).__name__}")
    M, C, K, n0, n1, F_mean, _ = numeric_matrices(params, omega=0.0)
    _, _, _, _, _, _, F_cos1 = numeric_matrices(params, omega=1.0)
    e7 = np.zeros(7)
    e7[LAM] = 1.0
    stiffness = params.stiffness_terms()
    elements = [Element("deadzone", e7, n0, gap=params.b)]
    if stiffness:
        elements.append(Element("deadzone", e7, n1, gap=params.b,
                                modulation=Modulation(0.0, stiffness)))
    zero = np.zeros(7)
    harmonics = []
    # F_cos(omega) = f_v + f_e omega^2: split into its two powers of omega.
    fv = np.where(np.arange(7) == LAM, params.f_v, 0.0)
    fe = F_cos1 - fv
    if params.f_v:
        harmonics.append(Harmonic(1, fv, zero))
    if params.f_e:
        harmonics.append(_phased_harmonic(fe, params.phi_e, omega_power=2))
    mesh = MeshInfo(dof=LAM, b=params.b, f_m=params.f_m, xi_h=params.xi_h,
                    stiffness=Modulation(1.0, stiffness))
    return System(M, C, K, tuple(elements), F_mean, tuple(harmonics),
                  dof_names=COORDINATES, name=f"miter7 ({params.formulation})",
                  mesh=mesh, params=params, builder=gear_system)


def _phased_harmonic(amplitude, phase, omega_power=0):
    """The first harmonic ``amplitude cos(Omega tau + phase)`` as a :class:`Harmonic`:
    ``amplitude (cos(phase) cos(Omega tau) - sin(phase) sin(Omega tau))``.

    Phase 0 gives the cosine part ``amplitude`` and a zero sine part exactly (the same
    arrays as without phases, so default results are unchanged to the bit).
    """
    if phase == 0:
        return Harmonic(1, amplitude, np.zeros_like(amplitude), omega_power=omega_power)
    return Harmonic(1, math.cos(phase) * amplitude, -math.sin(phase) * amplitude,
                    omega_power=omega_power)


def static_transmission_error(params: GearParams) -> float:
    """``lam_s`` in full contact with no excitation: ``b + f_m / c``, where
    ``c`` is the mesh row's stiffness coefficient (``a3`` or ``a3^2``)."""
    _, _, _, n0, _, _, _ = numeric_matrices(params)
    return params.b + params.f_m / n0[LAM]
