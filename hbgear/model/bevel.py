"""The dimensional straight bevel (miter) pair with tooth friction and bearing clearance
as a :class:`~hbgear.model.system.System` (the ``bevel_dimensional`` preset).

Start from the foundation's 7-DOF model (``consistent`` formulation) with the
dimensionless parameters of :meth:`GearPairDesign.gear_params`, then

- with a bearing clearance ``b_j > 0``, replace each bearing spring
  ``kap_i x_i`` by the dead zone ``kap_i f_b(x_i)`` of half-gap ``b_j / b_c``
  (the bearing clearance of the friction-and-clearance miter gear paper; the
  integrator switches on ``x_i = +-b_j``);
- with ``mu > 0``, add the tooth friction of :mod:`hbgear.model.friction`.

With ``mu = 0`` and ``bearing_clearance = 0`` the result is exactly
``gear_system(design.gear_params())``.
"""
from __future__ import annotations

import numpy as np

from .design import GearPairDesign
from .friction import mesh_friction
from .gear import LAM, gear_system
from .system import Element, System

N_BEARINGS = 6


def bevel_system(design: GearPairDesign | None = None) -> System:
    """Build the dimensionless model of ``design`` (default: the ``bevel_dimensional`` preset)."""
    design = GearPairDesign() if design is None else design
    if not isinstance(design, GearPairDesign):
        raise ValueError(f"design must be a GearPairDesign, got {type(design).__name__}")
    params = design.gear_params()
    base = gear_system(params)
    K = base.K.copy()
    elements = list(base.elements)
    mesh_elements = tuple(range(len(elements)))
    if design.bearing_clearance > 0:
        gap = design.bearing_gap
        for i in range(N_BEARINGS):
            unit = np.zeros(base.ndof)
            unit[i] = 1.0
            elements.append(Element("deadzone", unit, K[:, i].copy(), gap=gap))
            K[:, i] = 0.0
    friction = None
    if design.mu > 0:
        friction = mesh_friction(design, params, mesh_elements, LAM)
    return System(base.M, base.C, K, tuple(elements), base.mean_force, base.harmonics,
                  dof_names=base.dof_names, name="bevel pair (dimensional)",
                  mesh=base.mesh, params=design, builder=bevel_system, friction=friction)


seed003_system = bevel_system   # the old name, kept as an alias
