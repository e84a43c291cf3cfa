"""A sympy model builder: a user's own gear system as a :class:`~hbgear.model.system.System`.

:func:`build` takes the coordinates, the energies (or the equations of motion), the
meshes, the other clearance elements, the external forces and the named numeric
parameters of a model, derives ``M, C, K``, the element directions and force
vectors and the excitation with sympy, lambdifies them once, and returns the
:class:`~hbgear.model.system.System` at the default parameters.  ``system.replace``
re-evaluates the compiled expressions for new parameter values (no sympy).

A model may have several meshes (a pinion-idler-gear train, a two-stage reducer):
each becomes a coordinate of the built system and a
:class:`~hbgear.model.system.MeshInfo` of ``system.meshes``, in the order given.  The
free rotation of a chain of meshed wheels is removed by taking the chain's relative
mesh coordinates in place of its rotations.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .params import replace_fields
from .system import Element, Harmonic, MeshInfo, Modulation, System

# |w_i| (of a normalised rigid-body mode) above which coordinate i takes part in the
# mode; the modes come from an SVD in double precision, so round-off is ~1e-16.
MODE_TOLERANCE = 1e-9
# A singular value of M or K below this fraction of the largest one makes it singular:
# far above the round-off of the SVD (~1e-16) and far below any physical ratio.
SINGULAR_TOLERANCE = 1e-12
ELEMENT_KINDS = ("deadzone", "unilateral", "cubic", "linear")


@dataclass(frozen=True)
class Mesh:
    """One gear mesh.

    Parameters
    ----------
    displacement : sympy.Expr
        The relative displacement along the line of action, linear in the
        coordinates, *without* the transmission error.
    stiffness : sympy.Expr
        ``k(t) = k0 + sum_l a_l cos(l Omega t + phi_l)`` (sines allowed), in the
        parameters; ``k0 > 0`` and ``k`` must stay > 0.
    half_backlash : sympy.Expr or float
        ``b > 0``.
    damping : sympy.Expr or float
        ``c``: the mesh force is ``k(t) f(delta) + c delta'``.
    error : sympy.Expr or float
        The transmission error ``e(t)`` (harmonics of ``Omega t``); the mesh
        coordinate is ``delta = displacement - e``.
    name : str
        Name of the mesh coordinate in the built system.
    mean_load : sympy.Expr or float, optional
        The mean mesh force ``f_m``, the scale of the dynamic load coefficient
        (:mod:`hbgear.metrics`); by default the mean force on the mesh coordinate's
        own equation (the dimensionless load of a single pair).  A train whose meshes
        all carry the load ``f_m`` states it here.
    """

    displacement: object
    stiffness: object = 1
    half_backlash: object = 1
    damping: object = 0
    error: object = 0
    name: str = "delta"
    mean_load: object = None


@dataclass(frozen=True)
class Clearance:
    """Another nonlinear element (a bearing clearance, a stop, a hardening spring).

    Parameters
    ----------
    displacement : sympy.Expr
        ``u``, linear in the coordinates.
    stiffness : sympy.Expr or float
        ``k > 0``: the force is ``k g(u)`` along ``du/dq``.
    gap : sympy.Expr or float
        The half-gap (``deadzone``) or the gap (``unilateral``).
    kind : {"deadzone", "unilateral", "cubic", "linear"}
    """

    displacement: object
    stiffness: object = 1
    gap: object = 0
    kind: str = "deadzone"


class BuiltParams:
    """Validation and ``replace`` of the parameter dataclass :func:`build` generates."""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"parameter {f.name} must be a finite real number, got {value!r}")

    def replace(self, **overrides):
        """A validated copy with ``overrides``; unknown names raise ValueError."""
        return replace_fields(self, overrides)

    def to_dict(self):
        return dataclasses.asdict(self)


def _sp():
    import sympy
    return sympy


def _harmonics(expr, t, omega, what):
    """``expr`` (in t) as ``(mean, [(order, power, coefficient, phase, is_sin)])``: each
    term ``coefficient Omega^power cos(order Omega t + phase)`` (``sin`` if ``is_sin``)."""
    sp = _sp()
    mean, terms = sp.Integer(0), []
    for term in sp.Add.make_args(sp.expand(expr)):
        if not term.has(t):
            mean += term
            continue
        trig = [f for f in sp.Mul.make_args(term) if isinstance(f, (sp.cos, sp.sin)) and f.has(t)]
        rest = sp.Mul(*[f for f in sp.Mul.make_args(term) if f not in trig])
        if len(trig) != 1 or rest.has(t):
            raise ValueError(f"{what}: term {term} is not a harmonic c cos(l Omega t + phi)")
        arg = sp.expand(trig[0].args[0])
        slope = sp.simplify(arg.coeff(t) / omega)
        phase = sp.expand(arg - arg.coeff(t) * t)
        if not (slope.is_Integer and slope > 0) or phase.has(t):
            raise ValueError(f"{what}: term {term} is not a harmonic of Omega t "
                             f"(an integer order >= 1 times Omega t plus a phase)")
        poly = sp.Poly(rest, omega) if rest.has(omega) else None
        pieces = poly.terms() if poly is not None else [((0,), rest)]
        for (power,), coef in pieces:
            if coef.has(omega):
                raise ValueError(f"{what}: term {term} is not polynomial in Omega")
            terms.append((int(slope), int(power), coef, phase, isinstance(trig[0], sp.sin)))
    return mean, terms


def build(coordinates, *, kinetic=None, potential=0, dissipation=0, equations=None,
          meshes=(), clearances=(), forces=None, parameters=None, time=None, omega=None,
          eliminate_rigid=True, name="model"):
    """Build a :class:`~hbgear.model.system.System` from a sympy description.

    Parameters
    ----------
    coordinates : sequence of sympy functions of time or sympy.Symbol
        The generalised coordinates, e.g. ``sympy.Function("x")(t)``.  A plain
        Symbol ``x`` stands for ``x(t)``; its velocity is then written as the
        Symbol ``x_dot``.
    kinetic, potential, dissipation : sympy.Expr
        Kinetic energy, potential energy (of the linear springs) and Rayleigh's
        dissipation function; the equations follow from Lagrange's equations.
    equations : sequence of sympy.Expr, optional
        Instead of the energies: one equation ``lhs - rhs`` per coordinate, without
        the mesh and clearance forces (which enter along ``d displacement / dq``).
    meshes : sequence of Mesh
        The gear meshes, in the order of ``system.meshes``.  Each mesh coordinate
        ``delta_j = displacement_j - e_j(t)`` is a coordinate of the built system:
        either one of the given coordinates already (coefficient 1, no transmission
        error) or a relative coordinate of the eliminated free mode.
    clearances : sequence of Clearance
    forces : dict, optional
        ``{coordinate: generalised force}``, a constant plus harmonics of
        ``Omega t``, with any power of ``Omega`` in the amplitudes.
    parameters : dict
        ``{name: default}`` of every symbol besides the coordinates, time and
        ``Omega``; they become the fields of a generated frozen dataclass
        (``system.params``, with a validating ``replace``).
    time, omega : sympy.Symbol, optional
        The time and the excitation frequency symbols (default: the symbols named
        ``t`` and ``Omega``); matched by name.
    eliminate_rigid : bool
        Remove a free rigid-body mode (the free rotation of a torsional pair, of a
        pinion-idler-gear chain) by taking the relative mesh coordinates as
        coordinates in place of the ``m`` rotations the free mode moves: the
        ``m - 1`` meshes that join them replace the first ``m - 1`` of them, the last
        one is dropped.  With ``False`` a free mode raises ValueError naming it.
    name : str

    Returns
    -------
    System
        Each equation divided by its own inertia (unit diagonal of ``M``); each mesh
        coordinate ``delta = displacement - e(t)`` takes the place of a coordinate it
        eliminates, and ``system.meshes`` describes the meshes (``system.mesh`` the
        first).  A mesh's mean load ``f_m`` (the DLC's scale) is its ``mean_load``.

    Raises
    ------
    ValueError
        For unknown symbols, nonlinear terms outside the declared elements, a singular
        mass matrix, a free mode that cannot be removed (named in the message), a
        stiffness that can go negative.

    Examples
    --------
    A one-DOF spur pair with backlash (the ``spur1dof`` preset):

    >>> import sympy as sp
    >>> from hbgear.model import Mesh, build
    >>> t, W = sp.symbols("t Omega")
    >>> x = sp.Function("x")(t)
    >>> zeta, Fm, Fa, b = sp.symbols("zeta F_m F_a b")
    >>> system = build([x], kinetic=x.diff(t) ** 2 / 2,
    ...                meshes=[Mesh(x, half_backlash=b, damping=2 * zeta)],
    ...                forces={x: Fm + Fa * sp.cos(W * t)},
    ...                parameters=dict(zeta=0.05, F_m=0.1, F_a=0.05, b=1.0))
    >>> system.ndof, system.mesh.dof
    (1, 0)
    """
    sp = _sp()
    parameters = dict(parameters or {})
    t = sp.Symbol("t") if time is None else time
    W = sp.Symbol("Omega") if omega is None else omega
    # ---- coordinates as functions of time; canonical symbols by name
    funcs, plain = [], {}
    for c in coordinates:
        if isinstance(c, sp.Symbol):
            fn = sp.Function(c.name)(t)
            plain[c] = fn
            plain[sp.Symbol(c.name + "_dot")] = fn.diff(t)
            funcs.append(fn)
        elif isinstance(c, sp.Expr) and isinstance(getattr(c, "func", None), sp.FunctionClass) \
                and c.args == (t,):
            funcs.append(c)
        else:
            raise ValueError(f"coordinate {c!r} must be a Symbol or a function of {t}")
    names = [str(f.func) for f in funcs]
    psym = {n: sp.Symbol(n) for n in parameters}

    def canon(expr, what):
        expr = sp.sympify(expr).subs(plain)
        ren = {}
        for s in expr.free_symbols:
            if s.name == t.name:
                ren[s] = t
            elif s.name == W.name:
                ren[s] = W
            elif s.name in psym:
                ren[s] = psym[s.name]
            else:
                raise ValueError(f"unknown symbol {s.name!r} in {what}: declare it in "
                                 f"parameters (known: {sorted(parameters)})")
        expr = expr.xreplace(ren)
        for fn in expr.atoms(sp.Function):
            if isinstance(fn, sp.core.function.AppliedUndef) and fn not in funcs:
                raise ValueError(f"unknown function {fn} in {what}: not a coordinate")
        return expr

    # ---- elements: the mesh forces F_j and clearance forces G_e enter as symbols
    elems = []
    for i, cl in enumerate(clearances):
        if cl.kind not in ELEMENT_KINDS:
            raise ValueError(f"clearance kind must be one of {ELEMENT_KINDS}, got {cl.kind!r}")
        elems.append((sp.Symbol(f"_element{i}"), canon(cl.displacement, f"clearance {i} displacement"),
                      canon(cl.stiffness, f"clearance {i} stiffness"),
                      canon(cl.gap, f"clearance {i} gap"), cl.kind))
    mlist = []
    for j, m in enumerate(meshes):
        if not isinstance(m, Mesh):
            raise ValueError(f"meshes[{j}] must be a Mesh, got {m!r}")
        what = f"mesh {j} ({m.name})"
        mlist.append(dict(disp=canon(m.displacement, f"{what} displacement"),
                          k=canon(m.stiffness, f"{what} stiffness"),
                          b=canon(m.half_backlash, f"{what} half-backlash"),
                          c=canon(m.damping, f"{what} damping"),
                          e=canon(m.error, f"{what} transmission error"), name=m.name,
                          load=None if m.mean_load is None else canon(m.mean_load, f"{what} mean load"),
                          F=sp.Symbol(f"_mesh_force{j}")))
    if len({m["name"] for m in mlist}) != len(mlist):
        raise ValueError(f"mesh names must differ, got {[m['name'] for m in mlist]}")
    Fsyms = [m["F"] for m in mlist]
    forces = {(plain.get(k, k)): canon(v, f"force on {k}") for k, v in (forces or {}).items()}
    for k in forces:
        if k not in funcs:
            raise ValueError(f"force on {k}, which is not a coordinate")

    def grad(expr):
        return [sp.diff(expr, f) for f in funcs]

    # ---- the rows, with -Q(t) and the element forces
    if equations is not None:
        if len(equations) != len(funcs):
            raise ValueError(f"{len(equations)} equations for {len(funcs)} coordinates")
        rows = [canon(e, f"equation {i}") for i, e in enumerate(equations)]
    else:
        if kinetic is None:
            raise ValueError("give kinetic (with potential, dissipation) or equations")
        T, V, R = (canon(kinetic, "kinetic energy"), canon(potential, "potential energy"),
                   canon(dissipation, "dissipation function"))
        L = T - V
        rows = [sp.diff(sp.diff(L, f.diff(t)), t) - sp.diff(L, f) + sp.diff(R, f.diff(t))
                for f in funcs]
    rows = [rows[i] - forces.get(f, 0) for i, f in enumerate(funcs)]
    for m in mlist:
        rows = [r + w * m["F"] for r, w in zip(rows, grad(m["disp"]))]
    for G, u, k, _, _ in elems:
        rows = [r + k * w * G for r, w in zip(rows, grad(u))]

    # ---- plain symbols for the state
    def to_symbols(exprs, fs):
        q = [sp.Dummy(str(f.func)) for f in fs]
        qd = [sp.Dummy(f"{f.func}_dot") for f in fs]
        qdd = [sp.Dummy(f"{f.func}_ddot") for f in fs]
        subs = [(f.diff(t, 2), c) for f, c in zip(fs, qdd)] + [(f.diff(t), b) for f, b in zip(fs, qd)]
        subs += [(f, a) for f, a in zip(fs, q)]
        return [sp.expand(e.subs(subs)) for e in exprs], q, qd, qdd

    srows, q, qd, qdd = to_symbols(rows, funcs)
    state = q + qd + qdd + Fsyms + [e[0] for e in elems]
    lin = _linear_parts(srows, state, names, sp)
    Mm = sp.Matrix([[lin[i].get(v, 0) for v in qdd] for i in range(len(funcs))])
    Km = sp.Matrix([[lin[i].get(v, 0) for v in q] for i in range(len(funcs))])
    Cm = sp.Matrix([[lin[i].get(v, 0) for v in qd] for i in range(len(funcs))])
    defaults = {psym[n]: float(v) for n, v in parameters.items()}

    def num(mat):
        return np.array(mat.subs(defaults).subs(W, 1), dtype=float)

    Mn = num(Mm)
    sv = np.linalg.svd(Mn, compute_uv=False)
    if sv[-1] <= SINGULAR_TOLERANCE * sv[0]:
        zero = [names[i] for i in range(len(names)) if not np.any(Mn[i]) or not np.any(Mn[:, i])]
        raise ValueError("the mass matrix is singular at the default parameters"
                         + (f": no inertia for {zero}" if zero else ""))
    Kn = num(Km)
    for i, n in enumerate(names):
        if Kn[i, i] < 0:
            raise ValueError(f"the stiffness of coordinate {n!r} is negative ({Kn[i, i]:g}) "
                             f"at the default parameters")

    # ---- free modes: no spring, no damper, no element sees them
    Cn = num(Cm)
    dirs = [num(sp.Matrix([grad(m["disp"])])).ravel() for m in mlist]
    dirs += [num(sp.Matrix([grad(u)])).ravel() for _, u, _, _, _ in elems]
    stack = np.vstack([Kn, Kn.T, Cn, Cn.T] + [d[None] for d in dirs])
    _, s, vt = np.linalg.svd(stack)
    rank = int(np.sum(s > SINGULAR_TOLERANCE * max(s[0], 1.0)))
    free = vt[rank:]
    dof_names = list(names)
    new_funcs = list(funcs)
    if len(free) and not (eliminate_rigid and mlist and len(free) == 1):
        hint = "" if eliminate_rigid else " (pass eliminate_rigid=True to remove it)"
        why = "" if mlist or not eliminate_rigid else " (no mesh to eliminate it with)"
        if eliminate_rigid and len(free) > 1:
            why = " (the builder removes one free mode)"
        raise ValueError(f"free mode(s) {[_mode(v, names) for v in free]}: M or K is singular "
                         f"and no spring or element restrains it{hint}{why}")
    chain = []
    if len(free):
        chain, rows, new_funcs, dof_names = _eliminate(free[0], Mn, rows, funcs, names,
                                                       mlist, dirs[:len(mlist)], t, sp)
    mesh_dofs = []
    for j, m in enumerate(mlist):
        if j in chain:
            mesh_dofs.append(dof_names.index(m["name"]))
            continue
        wn = dirs[j]
        nz = np.flatnonzero(wn)
        if len(nz) != 1 or wn[nz[0]] != 1.0 or m["e"] != 0:
            raise ValueError(f"mesh {j} ({m['name']}): without a free mode to eliminate, its "
                             f"displacement must be one coordinate (coefficient 1) with no "
                             f"transmission error")
        mesh_dofs.append(int(nz[0]))
    if len(set(mesh_dofs)) != len(mesh_dofs):
        raise ValueError(f"two meshes read the same coordinate: {[dof_names[d] for d in mesh_dofs]}")
    # normalise each row by its own inertia
    diag = [sp.diff(r, f.diff(t, 2)) for r, f in zip(rows, new_funcs)]
    for d, nm in zip(diag, dof_names):
        if d == 0:
            raise ValueError(f"the equation of {nm!r} has no inertia of its own (zero diagonal of M)")
    rows = [sp.expand(r / d) for r, d in zip(rows, diag)]
    srows, q, qd, qdd = to_symbols(rows, new_funcs)
    lin = _linear_parts(srows, q + qd + qdd + Fsyms + [e[0] for e in elems], dof_names, sp)
    n = len(new_funcs)
    M = [[lin[i].get(v, 0) for v in qdd] for i in range(n)]
    K = [[lin[i].get(v, 0) for v in q] for i in range(n)]
    C = [[lin[i].get(v, 0) for v in qd] for i in range(n)]
    nvecs = [[lin[i].get(F, 0) for i in range(n)] for F in Fsyms]
    vecs = [[lin[i].get(e[0], 0) for i in range(n)] for e in elems]
    # the remainder: -F(t)
    F = [-lin[i].get(None, 0) for i in range(n)]
    exprs = {"M": M, "K": K, "C": C}
    fmean, fterms = [], {}
    for i, fi in enumerate(F):
        mean, terms = _harmonics(fi, t, W, f"the excitation of {dof_names[i]}")
        fmean.append(mean)
        for order, power, coef, phase, is_sin in terms:
            cos_p, sin_p = (sp.sin(phase), sp.cos(phase)) if is_sin else (sp.cos(phase), -sp.sin(phase))
            key = (power, order)
            fterms.setdefault(key, [[0] * n, [0] * n])
            fterms[key][0][i] += coef * cos_p
            fterms[key][1][i] += coef * sin_p
    exprs["Fmean"] = fmean
    keys = sorted(fterms)
    exprs["Fharm"] = [fterms[k] for k in keys]
    exprs["mesh"], korders = [], []
    for j, (m, dof) in enumerate(zip(mlist, mesh_dofs)):
        what = f"the stiffness of mesh {j} ({m['name']})"
        k0, kterms = _harmonics(m["k"], t, W, what)
        if any(p for _, p, _, _, _ in kterms):
            raise ValueError(f"{what} must not depend on Omega")
        exprs["mesh"].append([k0, m["b"], m["c"],
                              [[c, ph - (sp.pi / 2 if s else 0)] for _, _, c, ph, s in kterms]])
        korders.append([o for o, _, _, _, _ in kterms])
        # the mesh damping sits in C on the mesh coordinate (delta' is a velocity)
        for i in range(n):
            C[i][dof] = C[i][dof] + nvecs[j][i] * m["c"]
    exprs["nmesh"] = nvecs
    # element directions, in the new coordinates
    exprs["elems"] = []
    for j, (G, u, k, gap, kind) in enumerate(elems):
        uu = sp.expand(u)
        d = [sp.diff(uu, f) for f in new_funcs]
        if any(uu.has(f) for f in funcs if f not in new_funcs):
            raise ValueError(f"clearance {j} reads a coordinate the free mode elimination removed")
        exprs["elems"].append([d, vecs[j], gap])
    args = [psym[nm] for nm in parameters]
    exprs["loads"] = [fmean[dof] if m["load"] is None else m["load"]
                      for m, dof in zip(mlist, mesh_dofs)]
    order = ["M", "C", "K", "Fmean", "Fharm", "mesh", "nmesh", "elems", "loads"]
    flat = [exprs.get(k, []) for k in order]
    lambdified = sp.lambdify(args, flat, modules="numpy")

    def fn(*values):
        return dict(zip(order, lambdified(*values)))

    fields = [(nm, float, dataclasses.field(default=float(v))) for nm, v in parameters.items()]
    Params = dataclasses.make_dataclass(f"{_identifier(name)}Params", fields, bases=(BuiltParams,),
                                        frozen=True)
    kinds = [e[4] for e in elems]

    def make(params):
        if not isinstance(params, Params):
            raise ValueError(f"params must be a {Params.__name__}, got {type(params).__name__}")
        v = fn(*[getattr(params, nm) for nm in parameters])
        arr = lambda x: np.array(x, dtype=float).reshape(np.shape(x))  # noqa: E731
        M_, C_, K_ = arr(v["M"]), arr(v["C"]), arr(v["K"])
        harmonics = tuple(Harmonic(order, arr(c), arr(s), omega_power=power)
                          for (power, order), (c, s) in zip(keys, v["Fharm"])
                          if np.any(arr(c)) or np.any(arr(s)))
        elements, infos = [], []
        for j, (m, dof) in enumerate(zip(mlist, mesh_dofs)):
            k0, b, c, kt = v["mesh"][j]
            terms = tuple((o, float(a), float(ph)) for o, (a, ph) in zip(korders[j], kt) if a != 0)
            stiff = Modulation(float(k0), terms)
            if not k0 > 0 or stiff.minimum() <= 0:
                raise ValueError(f"the mesh stiffness goes down to {stiff.minimum():.6g} (mean "
                                 f"{float(k0):g}) for mesh {j} ({m['name']}): it must stay > 0")
            if not float(b) > 0:
                raise ValueError(f"the half-backlash of mesh {j} ({m['name']}) must be > 0, "
                                 f"got {float(b):g}")
            e = np.zeros(n)
            e[dof] = 1.0
            nvec = arr(v["nmesh"][j])
            elements.append(Element("deadzone", e, float(k0) * nvec, gap=float(b)))
            if terms:
                elements.append(Element("deadzone", e, nvec, gap=float(b),
                                        modulation=Modulation(0.0, terms)))
            infos.append(MeshInfo(dof=dof, b=float(b), f_m=float(v["loads"][j]), xi_h=float(c) / 2,
                                  stiffness=stiff, name=m["name"]))
        for kind, (d, vec, gap) in zip(kinds, v["elems"]):
            elements.append(Element(kind, arr(d), arr(vec), gap=float(gap)))
        return System(M_, C_, K_, tuple(elements), arr(v["Fmean"]), harmonics,
                      dof_names=tuple(dof_names), name=name, meshes=tuple(infos),
                      params=params, builder=make)

    for j, (_, _, k, _, _) in enumerate(elems):
        kv = float(sp.sympify(k).subs(defaults))
        if not kv > 0:
            raise ValueError(f"the stiffness of clearance {j} is {kv:g}: it must be > 0")
    return make(Params())


def _identifier(name):
    return "".join(part.capitalize() for part in "".join(
        ch if ch.isalnum() else " " for ch in name).split()) or "Model"


def _mode(v, names):
    """A mode vector as readable text, ``0.707*u1 + 0.707*u2``."""
    v = v / v[np.argmax(np.abs(v))]
    return " + ".join(f"{c:.3g}*{n}" for c, n in zip(v, names) if abs(c) > MODE_TOLERANCE)


def _eliminate(mode, Mn, rows, funcs, names, meshes, dirs, t, sp):
    """Replace the ``m`` coordinates the free ``mode`` moves by the ``m - 1`` mesh
    coordinates ``delta_j = w_j . q - e_j`` of the meshes that join them (a chain of
    wheels): the equation of each is ``delta_j'' = w_j . q'' - e_j''`` with the ``m``
    accelerations taken from their own equations; the free mode drops out.

    Returns the indices of the chain's meshes, the new rows, coordinates and names
    (``delta_k`` in place of the ``k``-th moved coordinate, the last one dropped).
    """
    U = [int(i) for i in np.flatnonzero(np.abs(mode) > MODE_TOLERANCE)]
    X = [i for i in range(len(names)) if i not in U]
    text = _mode(mode, names)
    chain = [j for j, d in enumerate(dirs) if np.any(np.abs(d[U]) > MODE_TOLERANCE)]
    need = len(U) - 1
    if len(chain) != need or (need and np.linalg.matrix_rank(
            np.array([dirs[j][U] for j in chain]), tol=MODE_TOLERANCE) != need):
        found = [meshes[j]["name"] for j in chain]
        raise ValueError(f"cannot remove the free mode {text}: its {len(U)} coordinates need "
                         f"{need} independent meshes joining them, found {len(chain)} {found}")
    if np.any(Mn[np.ix_(X, U)] != 0):
        raise ValueError(f"cannot remove the free mode {text}: the other equations carry "
                         f"its accelerations (mass coupling)")
    clash = [meshes[j]["name"] for j in chain if meshes[j]["name"] in [names[i] for i in X]]
    if clash:
        raise ValueError(f"mesh coordinate name(s) {clash} already name coordinates: "
                         f"give the meshes other names")
    lams = [sp.Function(meshes[j]["name"])(t) for j in chain]
    acc = [funcs[j].diff(t, 2) for j in U]
    MUU = sp.Matrix([[sp.expand(rows[i]).coeff(a) for a in acc] for i in U])
    rest = sp.Matrix([sp.expand(rows[i] - sum(MUU[k, m] * acc[m] for m in range(len(U))))
                      for k, i in enumerate(U)])
    uddot = -MUU.LUsolve(rest)
    new_of = {}
    for k, (j, lam) in enumerate(zip(chain, lams)):
        w = [sp.diff(sp.expand(meshes[j]["disp"]), f) for f in funcs]
        row = (lam.diff(t, 2) - sum(w[i] * funcs[i].diff(t, 2) for i in X)
               - sum(w[U[m]] * uddot[m] for m in range(len(U))) + sp.diff(meshes[j]["e"], t, 2))
        new_of[U[k]] = (sp.expand(row), lam, meshes[j]["name"])
    keep = [i for i in range(len(names)) if i != U[-1]]
    new_rows = [new_of[i][0] if i in new_of else rows[i] for i in keep]
    for r in new_rows:
        if any(r.has(funcs[j]) for j in U):
            raise ValueError(f"cannot remove the free mode {text}: the coordinates "
                             f"{[names[j] for j in U]} enter elsewhere than through the meshes")
    new_funcs = [new_of[i][1] if i in new_of else funcs[i] for i in keep]
    dof_names = [new_of[i][2] if i in new_of else names[i] for i in keep]
    return chain, new_rows, new_funcs, dof_names


def _linear_parts(rows, variables, names, sp):
    """Each row as ``{variable: coefficient, None: remainder}``; ValueError naming a
    term that is not linear in ``variables`` (a nonlinearity outside the elements)."""
    out = []
    vs = set(variables)
    for i, row in enumerate(rows):
        parts = {}
        for term in sp.Add.make_args(sp.expand(row)):
            hit = [f for f in sp.Mul.make_args(term) if f.free_symbols & vs]
            if not hit:
                parts[None] = parts.get(None, 0) + term
                continue
            if len(hit) != 1 or hit[0] not in vs:
                shown = term.xreplace({d: sp.Symbol(d.name) for d in term.atoms(sp.Dummy)})
                raise ValueError(f"nonlinear term {shown} in the equation of {names[i]!r}: "
                                 f"declare it as a mesh or clearance element")
            coef = sp.Mul(*[f for f in sp.Mul.make_args(term) if f is not hit[0]])
            parts[hit[0]] = parts.get(hit[0], 0) + coef
        out.append(parts)
    return out
