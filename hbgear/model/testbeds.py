"""Test-bed models that the generic engines must solve too: Duffing, the one-DOF spur
gear (Kahraman & Singh 1990), Mathieu.

The generic engines (time integration, harmonic balance, shooting) must solve
these as they solve the gear; each has a known answer to test against.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .system import Element, Harmonic, MeshInfo, Modulation, System
from .params import replace_fields


class _Params:
    """Validation and ``replace`` shared by the small parameter sets."""

    _positive = ()
    _nonnegative = ()

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{f.name} must be a finite real number, got {value!r}")
        for name in self._positive:
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in self._nonnegative:
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")

    def replace(self, **overrides):
        """A validated copy with ``overrides`` applied; unknown names raise ValueError."""
        return replace_fields(self, overrides)

    def to_dict(self):
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class DuffingParams(_Params):
    """``q'' + 2 zeta q' + q + gamma q^3 = F cos(Omega t)``; defaults: NLvib example 01."""

    zeta: float = 0.025
    gamma: float = 0.1
    F: float = 0.18
    _nonnegative = ("zeta",)


@dataclass(frozen=True)
class Spur1DofParams(_Params):
    """``x'' + 2 zeta x' + f(x) = F_m + F_a cos(Omega t)`` with the dead zone of
    half-gap ``b`` (Kahraman & Singh 1990)."""

    zeta: float = 0.05
    F_m: float = 0.1
    F_a: float = 0.05
    b: float = 1.0
    _positive = ("b", "F_m")
    _nonnegative = ("zeta",)


@dataclass(frozen=True)
class MathieuParams(_Params):
    """``x'' + 2 zeta x' + (delta + eps cos(Omega t)) x = 0``; the classical
    equation has ``zeta = 0`` and ``Omega = 1``.

    The stiffness ``delta + eps cos(Omega t)`` may be zero or negative, for some
    or all of the period: the Mathieu equation is the canonical model of
    parametric resonance, and its stability chart (the Ince-Strutt diagram) covers
    ``delta < 0`` and ``|eps| > delta`` (the inverted pendulum stabilised by a
    vibrating support).  So ``delta`` and ``eps`` take any finite value here; the
    modulation is the zero-mean term ``eps cos(Omega t)`` next to ``delta`` in
    ``K``, which the generic :class:`~hbgear.model.system.Modulation` allows.
    """

    delta: float = 0.25
    eps: float = 0.1
    zeta: float = 0.0
    _nonnegative = ("zeta",)


def duffing(params: DuffingParams | None = None) -> System:
    p = DuffingParams() if params is None else params
    one = np.ones(1)
    elements = (Element("cubic", one, p.gamma * one),) if p.gamma else ()
    return System(np.eye(1), [[2 * p.zeta]], [[1.0]], elements, [0.0],
                  (Harmonic(1, [p.F], [0.0]),), dof_names=("q",), name="duffing",
                  params=p, builder=duffing)


def spur1dof(params: Spur1DofParams | None = None) -> System:
    p = Spur1DofParams() if params is None else params
    one = np.ones(1)
    mesh = MeshInfo(dof=0, b=p.b, f_m=p.F_m, xi_h=p.zeta)
    return System(np.eye(1), [[2 * p.zeta]], [[0.0]], (Element("deadzone", one, one, gap=p.b),),
                  [p.F_m], (Harmonic(1, [p.F_a], [0.0]),), dof_names=("x",),
                  name="spur1dof", mesh=mesh, params=p, builder=spur1dof)


def mathieu(params: MathieuParams | None = None) -> System:
    p = MathieuParams() if params is None else params
    one = np.ones(1)
    elements = (Element("linear", one, one, modulation=Modulation(0.0, ((1, p.eps, 0.0),))),) if p.eps else ()
    return System(np.eye(1), [[2 * p.zeta]], [[p.delta]], elements, [0.0], (),
                  dof_names=("x",), name="mathieu", params=p, builder=mathieu)
