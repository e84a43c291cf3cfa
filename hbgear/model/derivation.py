"""Symbolic derivation of the 7-DOF miter gear equations (docs: Theory, the model).

The equations are those of section 1 of *Parametric Solution Domain Structures for
Bifurcation and Non-Meshing Dynamic Characteristics of Miter Gear Systems*, derived again
from the kinematics of ``lam``.

Start from the kinematic definition of the dynamic transmission error

.. math::

    \\lambda = s \\cdot x - a_3 (u_1 - u_2) - e(\\tau),
    \\qquad s = (a_1, -a_2, -a_3, -a_1, a_2, a_3),

with ``u_j = r_j theta_j`` the torsional arc displacements and
``e = f_e cos(Omega tau)`` the transmission error, and from the mesh force
``F_n = k(tau) f(lam) + 2 xi_h lam'`` with ``k = 1 + kv(tau)``.

- Bearing rows: ``x_i'' + 2 xi_i x_i' + kap_i x_i + p_i B_j = 0`` where the
  mesh load felt by bearing ``i`` of gear ``j`` is

  - ``seed``: ``p = (a4, -a5, -a3, -a4, a5, a3)`` and
    ``B_j = kh_j f(lam) + 2 xi_hj lam'`` (constant stiffness, separate damping);
  - ``consistent``: ``p = s`` (action and reaction along the line of action) and
    ``B_j = kh_j F_n``.

- Torsion (mass-normalised by ``m_e``, ``1/mu_1 + 1/mu_2 = 1``):
  ``mu_1 u_1'' = a_3 c_t F_n - t_1``, ``mu_2 u_2'' = -a_3 c_t F_n + t_2``,
  with ``c_t = 1`` (consistent) or ``1/a_3`` (the miter gear papers' scaling, which
  leaves ``a_3`` rather than ``a_3^2`` on the mesh row).
- Differentiate ``lam`` twice, eliminate ``u_1'', u_2''`` with the torsion
  equations; the mean torques collapse into ``f_m`` and ``-e''`` into
  ``f_e Omega^2 cos(Omega tau)``.

The coefficients are then read off as Jacobians: ``M = d eq / d q''``,
``C = d eq / d q'``, ``K = d eq / d q``, the nonlinear directions
``n0 = d eq / d f`` (at ``kv = 0``) and ``n1 = d^2 eq / (d f d kv)``.
sympy runs once per formulation.  :func:`numeric_matrices` evaluates the
lambdified matrices; their source is generated once into
:mod:`hbgear.model._matrices` (:func:`write_generated`), so building a gear model
needs no sympy.  That module records the digest of this file; when the derivation
changes the stale module is ignored, sympy derives and lambdifies again, and
``tests/test_model.py`` asks for :func:`write_generated` to be run.
"""
from __future__ import annotations

import functools
import inspect
import os
import zlib
from dataclasses import dataclass

TYPE_CHECKING = False   # typing.TYPE_CHECKING, without importing typing (a cold start)

import numpy as np

from .params import BEARINGS, GearParams

if TYPE_CHECKING:     # annotations only: sympy is imported by the functions that derive
    import sympy

PARAMETER_SYMBOLS = (
    [f"xi_{b}" for b in BEARINGS] + [f"kap_{b}" for b in BEARINGS]
    + ["xi_h1", "xi_h2", "xi_h", "kh1", "kh2", "a1", "a2", "a3", "a4", "a5",
       "f_m", "f_v", "f_e", "Omega"]
)
COORDINATES = BEARINGS + ("lam",)


@dataclass(frozen=True)
class Derivation:
    """The symbolic result for one formulation.

    Attributes
    ----------
    equations : list of sympy.Expr
        The seven rows ``lhs - rhs`` in ``q'', q', q, f, kv``.
    M, C, K : sympy.Matrix, shape (7, 7)
    n0, n1 : sympy.Matrix, shape (7, 1)
        Directions of ``f(lam)`` and of ``kv(tau) f(lam)``.
    F_mean, F_cos : sympy.Matrix, shape (7, 1)
        Excitation ``F = F_mean + F_cos cos(Omega tau)``.
    symbols : dict
    """

    formulation: str
    equations: list
    M: "sympy.Matrix"
    C: "sympy.Matrix"
    K: "sympy.Matrix"
    n0: "sympy.Matrix"
    n1: "sympy.Matrix"
    F_mean: "sympy.Matrix"
    F_cos: "sympy.Matrix"
    symbols: dict


@functools.lru_cache(maxsize=None)
def derive(formulation="seed"):
    """Derive the 7-DOF equations symbolically. Cached per formulation."""
    import sympy as sp

    if formulation not in ("seed", "consistent"):
        raise ValueError(f"formulation must be 'seed' or 'consistent', got {formulation!r}")
    S = {name: sp.Symbol(name, real=True) for name in PARAMETER_SYMBOLS}
    tau = sp.Symbol("tau", real=True)
    f, kv = sp.symbols("f kv", real=True)          # f(lam) and k(tau) - 1
    t1, t2, mu1, mu2 = sp.symbols("t1 t2 mu1 mu2", positive=True)
    a1, a2, a3, a4, a5 = (S[f"a{i}"] for i in range(1, 6))

    x = [sp.Function(name)(tau) for name in BEARINGS]
    u1, u2 = sp.Function("u1")(tau), sp.Function("u2")(tau)
    e = S["f_e"] * sp.cos(S["Omega"] * tau)
    s = [a1, -a2, -a3, -a1, a2, a3]
    lam_kin = sum(si * xi for si, xi in zip(s, x)) - a3 * (u1 - u2) - e

    lam = sp.Function("lam")(tau)
    dlam = sp.diff(lam, tau)
    F_n = (1 + kv) * f + 2 * S["xi_h"] * dlam

    if formulation == "seed":
        proj = [a4, -a5, -a3, -a4, a5, a3]
        loads = [S["kh1"] * f + 2 * S["xi_h1"] * dlam] * 3 + [S["kh2"] * f + 2 * S["xi_h2"] * dlam] * 3
        c_t = 1 / a3
    else:
        proj = s
        loads = [S["kh1"] * F_n] * 3 + [S["kh2"] * F_n] * 3
        c_t = sp.Integer(1)

    rows = []
    for i, name in enumerate(BEARINGS):
        xi = x[i]
        rows.append(sp.diff(xi, tau, 2) + 2 * S[f"xi_{name}"] * sp.diff(xi, tau)
                    + S[f"kap_{name}"] * xi + proj[i] * loads[i])

    # Torsion, mass-normalised by the equivalent mass m_e: 1/mu1 + 1/mu2 = 1.
    u1dd = (a3 * c_t * F_n - t1) / mu1
    u2dd = (-a3 * c_t * F_n + t2) / mu2
    # lam'' from the kinematics, torsional accelerations eliminated.
    lam_dd = sp.diff(lam_kin, tau, 2).subs({sp.diff(u1, tau, 2): u1dd, sp.diff(u2, tau, 2): u2dd})
    mesh = sp.diff(lam, tau, 2) - lam_dd
    # Equivalent-mass normalisation, and the mean torques as the mean load f_m.
    mesh = sp.expand(sp.together(sp.expand(mesh).subs(mu2, mu1 / (mu1 - 1))))
    f_load = a3 * (t1 / mu1 + t2 * (mu1 - 1) / mu1)
    mesh = sp.expand(mesh + f_load - S["f_m"])
    mesh = mesh - S["f_v"] * sp.cos(S["Omega"] * tau)
    rows.append(sp.expand(mesh))

    # Replace the functions of tau by plain symbols q, qd, qdd.
    funcs = x + [lam]
    q = sp.symbols("q0:7", real=True)
    qd = sp.symbols("qd0:7", real=True)
    qdd = sp.symbols("qdd0:7", real=True)
    subs = {}
    for fn, a, b_, c in zip(funcs, q, qd, qdd):
        subs[sp.diff(fn, tau, 2)] = c
    for fn, a, b_, c in zip(funcs, q, qd, qdd):
        subs[sp.diff(fn, tau)] = b_
    for fn, a, b_, c in zip(funcs, q, qd, qdd):
        subs[fn] = a
    eqs = [sp.expand(r.subs(subs)) for r in rows]

    Mm = sp.Matrix([[sp.diff(eq, v) for v in qdd] for eq in eqs])
    Cm = sp.Matrix([[sp.diff(eq, v) for v in qd] for eq in eqs])
    Km = sp.Matrix([[sp.diff(eq, v) for v in q] for eq in eqs])
    n0 = sp.Matrix([sp.diff(eq, f).subs(kv, 0) for eq in eqs])
    n1 = sp.Matrix([sp.diff(eq, f, kv) for eq in eqs])
    zero = {v: 0 for v in q + qd + qdd}
    zero.update({f: 0, kv: 0})
    rest = [sp.expand(-eq.subs(zero)) for eq in eqs]
    cos_t = sp.cos(S["Omega"] * tau)
    F_cos = sp.Matrix([sp.expand(r).coeff(cos_t) for r in rest])
    F_mean = sp.Matrix([sp.expand(r - c * cos_t) for r, c in zip(rest, F_cos)])
    if any(entry.has(tau) for entry in F_mean):
        raise RuntimeError("derivation left a time-dependent term outside cos(Omega tau)")
    symbols = dict(S, tau=tau, f=f, kv=kv, q=q, qd=qd, qdd=qdd)
    return Derivation(formulation, eqs, Mm, Cm, Km, n0, n1, F_mean, F_cos, symbols)


FORMULATIONS = ("seed", "consistent")
MATRIX_NAMES = ("M", "C", "K", "n0", "n1", "F_mean", "F_cos")
GENERATED = os.path.join(os.path.dirname(os.path.abspath(__file__)), "_matrices.py")


def derivation_digest():
    """The key of the generated :mod:`hbgear.model._matrices`: the CRC-32 and the length of
    this module's source and its symbol lists (any edit of the derivation makes it stale).
    A staleness check, not a signature: a CRC is enough, and it spares every process that
    builds a gear model the import of :mod:`hashlib` (OpenSSL's, some 5 ms of a cold start)."""
    with open(os.path.abspath(__file__), "rb") as fh:
        data = fh.read() + repr((PARAMETER_SYMBOLS, COORDINATES)).encode()
    return f"crc32-{zlib.crc32(data):08x}-{len(data)}"


@functools.lru_cache(maxsize=None)
def _sympy_lambdified(formulation):
    """The lambdified ``M, C, K, n0, n1, F_mean, F_cos`` of ``formulation``, from sympy."""
    import sympy as sp

    d = derive(formulation)
    args = [d.symbols[name] for name in PARAMETER_SYMBOLS]
    exprs = [getattr(d, name) for name in MATRIX_NAMES]
    return [sp.lambdify(args, expr, modules="numpy") for expr in exprs]


@functools.lru_cache(maxsize=None)
def _generated():
    """The functions of :mod:`hbgear.model._matrices`, ``{formulation: [fn, ...]}``, or
    None when that module is missing or was generated from another derivation."""
    try:
        from . import _matrices
    except ImportError:
        return None
    if getattr(_matrices, "DERIVATION_DIGEST", None) != derivation_digest():
        return None
    return _matrices.FUNCTIONS


def _lambdified(formulation):
    """The numeric ``M, C, K, n0, n1, F_mean, F_cos`` functions of ``formulation``
    (arguments :data:`PARAMETER_SYMBOLS`): the generated ones when current, else sympy's."""
    generated = _generated()
    if generated is not None and formulation in generated:
        return generated[formulation]
    return _sympy_lambdified(formulation)


def generated_source():
    """The source of :mod:`hbgear.model._matrices`: sympy's lambdified code of every
    formulation's matrices, keyed by :func:`derivation_digest`."""
    lines = ['"""The numeric matrices of the 7-DOF gear, generated by',
             '``hbgear.model.derivation.write_generated()`` from the sympy derivation:',
             'do not edit; regenerate after changing the derivation."""',
             "from numpy import array  # noqa: F401  (the lambdified code's namespace)",
             "", f'DERIVATION_DIGEST = "{derivation_digest()}"', ""]
    table = []
    for formulation in FORMULATIONS:
        names = []
        for name, fn in zip(MATRIX_NAMES, _sympy_lambdified(formulation)):
            code = inspect.getsource(fn)
            fname = f"{formulation}_{name}"
            code = code.replace("def _lambdifygenerated(", f"def {fname}(", 1)
            lines += ["", code.rstrip(), ""]
            names.append(fname)
        table.append(f'    "{formulation}": ({", ".join(names)}),')
    lines += ["", "FUNCTIONS = {", *table, "}", ""]
    return "\n".join(lines)


def write_generated(path=GENERATED):
    """Write :func:`generated_source` to ``path`` (by default the package's
    ``_matrices.py``); run it after changing the derivation."""
    source = generated_source()
    compile(source, path, "exec")
    with open(path, "w") as fh:
        fh.write(source)
    _generated.cache_clear()
    return path


def parameter_values(params: GearParams, omega=1.0):
    """Numeric values for :data:`PARAMETER_SYMBOLS`, in that order."""
    a1, a2, a3, a4, a5 = params.geometry
    values = {name: getattr(params, name) for name in PARAMETER_SYMBOLS
              if hasattr(params, name)}
    values.update(a1=a1, a2=a2, a3=a3, a4=a4, a5=a5, Omega=omega)
    return [float(values[name]) for name in PARAMETER_SYMBOLS]


def numeric_matrices(params: GearParams, omega=1.0):
    """``M, C, K, n0, n1, F_mean, F_cos`` as float arrays for ``params``.

    ``F_cos`` is the amplitude of ``cos(Omega tau)`` at ``omega``
    (it contains ``f_e omega^2``).
    """
    values = parameter_values(params, omega)
    out = []
    for fn, shape in zip(_lambdified(params.formulation),
                         [(7, 7)] * 3 + [(7,)] * 4):
        out.append(np.array(fn(*values), dtype=float).reshape(shape))
    return tuple(out)
