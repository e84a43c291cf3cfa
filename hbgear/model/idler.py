"""The pinion-idler-gear train: two meshes in series, built through :func:`build`.

In the arc coordinates ``u1, u2, u3`` of the three wheels (dimensionless, on the
half-backlash scale):

.. math::

    m_1 u_1'' + F_1 = f_m, \\qquad m_2 u_2'' - F_1 + F_2 = 0, \\qquad
    m_3 u_3'' - F_2 = -f_m,

    F_j = k_j(\\tau) f(\\lambda_j) + c \\lambda_j', \\qquad
    \\lambda_1 = u_1 - u_2 - e_1(\\tau), \\quad \\lambda_2 = u_2 - u_3 - e_2(\\tau),

    k_1 = 1 + \\alpha \\cos\\Omega\\tau, \\quad k_2 = 1 + \\alpha \\cos(\\Omega\\tau - \\phi),
    \\quad e_1 = \\varepsilon \\cos\\Omega\\tau, \\quad e_2 = \\varepsilon \\cos(\\Omega\\tau - \\phi),

with ``f`` the dead zone of half-gap ``b``.  The train turns freely as a whole
(the mode ``u1 = u2 = u3``); the builder removes it by taking the relative mesh
coordinates ``lam1, lam2`` as the two DOFs.  Both meshes carry the mean load
``f_m``, the scale of their dynamic load coefficients.  Docs: the model builder
page derives it step by step (``derivations/04_idler_train.ipynb``).
"""
from __future__ import annotations

from dataclasses import dataclass

from .builder import Mesh, build
from .testbeds import _Params


@dataclass(frozen=True)
class IdlerParams(_Params):
    """Parameters of the pinion-idler-gear train (module docstring); ``phi`` in radians."""

    m1: float = 1.0
    m2: float = 0.4
    m3: float = 1.5
    c: float = 0.1
    alpha: float = 0.2
    phi: float = 1.5707963267948966     # pi / 2
    eps: float = 0.1
    f_m: float = 0.1
    b: float = 1.0
    _positive = ("m1", "m2", "m3", "b", "f_m")
    _nonnegative = ("c",)


def idler_description():
    """The sympy description of the train: the keyword arguments of :func:`build`
    (coordinates, kinetic energy, the two meshes, the forces, the parameters)."""
    import sympy as sp
    t, W = sp.symbols("t Omega")
    u1, u2, u3 = (sp.Function(n)(t) for n in ("u1", "u2", "u3"))
    m1, m2, m3, c, alpha, phi, eps, f_m, b = sp.symbols("m1 m2 m3 c alpha phi eps f_m b")
    meshes = [Mesh(u1 - u2, stiffness=1 + alpha * sp.cos(W * t), half_backlash=b, damping=c,
                   error=eps * sp.cos(W * t), name="lam1", mean_load=f_m),
              Mesh(u2 - u3, stiffness=1 + alpha * sp.cos(W * t - phi), half_backlash=b,
                   damping=c, error=eps * sp.cos(W * t - phi), name="lam2", mean_load=f_m)]
    return dict(coordinates=[u1, u2, u3],
                kinetic=(m1 * u1.diff(t) ** 2 + m2 * u2.diff(t) ** 2 + m3 * u3.diff(t) ** 2) / 2,
                meshes=meshes, forces={u1: f_m, u3: -f_m},
                parameters=IdlerParams().to_dict(), name="idler")


_BUILT = []     # the train built once (sympy and lambdify run on the first call)


def idler(params: IdlerParams | None = None):
    """The pinion-idler-gear train as a 2-DOF :class:`~hbgear.model.system.System`
    (DOFs ``lam1, lam2``; ``meshes`` in that order)."""
    import dataclasses
    p = IdlerParams() if params is None else params
    if not isinstance(p, IdlerParams):
        raise ValueError(f"params must be an IdlerParams, got {type(p).__name__}")
    if not _BUILT:
        d = idler_description()
        _BUILT.append(build(d.pop("coordinates"), **d))
    base = _BUILT[0]
    system = base.replace(**p.to_dict())
    return dataclasses.replace(system, params=p, builder=idler)
