"""A sympy model builder: a user's own gear system as a :class:`~hbgear.model.system.System`.

:func:`build` takes the coordinates, the energies (or the equations of motion), the
meshes, the other clearance elements, the external forces and the named numeric
parameters of a model, derives ``M, C, K``, the element directions and force
vectors and the excitation with sympy, lambdifies them once, and returns the
:class:`~hbgear.model.system.System` at the default parameters.  ``system.replace``
re-evaluates the compiled expressions for new parameter values (no sympy).

Only one mesh per model: :class:`~hbgear.model.system.MeshInfo` (what the metrics
read) describes a single mesh, and the engines follow it.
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
    """

    displacement: object
    stiffness: object = 1
    half_backlash: object = 1
    damping: object = 0
    error: object = 0
    name: str = "delta"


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
        At most one (the engines and :class:`~hbgear.model.system.MeshInfo` follow
        a single mesh; several raise ValueError).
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
        Remove a free rigid-body mode (the free rotation of a torsional pair) by
        taking the mesh displacement as a coordinate in place of the two rotations
        it joins.  With ``False`` a free mode raises ValueError naming it.
    name : str

    Returns
    -------
    System
        Each equation divided by its own inertia (unit diagonal of ``M``); the mesh
        coordinate ``delta = displacement - e(t)`` takes the place of the first
        coordinate it eliminates, and ``system.mesh`` describes it.

    Raises
    ------
    ValueError
        For several meshes, unknown symbols, nonlinear terms outside the declared
        elements, a singular mass matrix, a free mode that cannot be removed, a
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
    if len(meshes) > 1:
        raise ValueError(f"{len(meshes)} meshes given: the builder supports one mesh, "
                         f"multi-mesh engines are not there yet")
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

    # ---- elements: the mesh force F and clearance forces G_e enter as symbols
    Fsym = sp.Symbol("_mesh_force")
    elems = []
    for i, cl in enumerate(clearances):
        if cl.kind not in ELEMENT_KINDS:
            raise ValueError(f"clearance kind must be one of {ELEMENT_KINDS}, got {cl.kind!r}")
        elems.append((sp.Symbol(f"_element{i}"), canon(cl.displacement, f"clearance {i} displacement"),
                      canon(cl.stiffness, f"clearance {i} stiffness"),
                      canon(cl.gap, f"clearance {i} gap"), cl.kind))
    mesh = None
    if meshes:
        m = meshes[0]
        mesh = dict(disp=canon(m.displacement, "mesh displacement"),
                    k=canon(m.stiffness, "mesh stiffness"), b=canon(m.half_backlash, "mesh half-backlash"),
                    c=canon(m.damping, "mesh damping"), e=canon(m.error, "transmission error"),
                    name=m.name)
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
    if mesh is not None:
        rows = [r + w * Fsym for r, w in zip(rows, grad(mesh["disp"]))]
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
    state = q + qd + qdd + [Fsym] + [e[0] for e in elems]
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
    dirs = []
    if mesh is not None:
        dirs.append(num(sp.Matrix([grad(mesh["disp"])])).ravel())
    dirs += [num(sp.Matrix([grad(u)])).ravel() for _, u, _, _, _ in elems]
    stack = np.vstack([Kn, Kn.T, Cn, Cn.T] + [d[None] for d in dirs])
    _, s, vt = np.linalg.svd(stack)
    rank = int(np.sum(s > SINGULAR_TOLERANCE * max(s[0], 1.0)))
    free = vt[rank:]
    dof_names = list(names)
    new_funcs = list(funcs)
    if len(free) and not (eliminate_rigid and mesh is not None and len(free) == 1):
        hint = "" if eliminate_rigid else " (pass eliminate_rigid=True to remove it)"
        raise ValueError(f"free mode(s) {[_mode(v, names) for v in free]}: M or K is singular "
                         f"and no spring or element restrains it{hint}")
    if mesh is not None:
        w = grad(mesh["disp"])
        e_expr = mesh["e"]
        if len(free):
            mesh_dof, rows, new_funcs, dof_names = _eliminate(
                free[0], Mn, rows, funcs, names, w, e_expr, mesh["name"], t, sp)
        else:
            wn = dirs[0]
            nz = np.flatnonzero(wn)
            if len(nz) != 1 or wn[nz[0]] != 1.0 or e_expr != 0:
                raise ValueError("without a free mode to eliminate, the mesh displacement must "
                                 "be one coordinate (coefficient 1) with no transmission error")
            mesh_dof = int(nz[0])
    # normalise each row by its own inertia
    diag = [sp.diff(r, f.diff(t, 2)) for r, f in zip(rows, new_funcs)]
    for d, nm in zip(diag, dof_names):
        if d == 0:
            raise ValueError(f"the equation of {nm!r} has no inertia of its own (zero diagonal of M)")
    rows = [sp.expand(r / d) for r, d in zip(rows, diag)]
    srows, q, qd, qdd = to_symbols(rows, new_funcs)
    lin = _linear_parts(srows, q + qd + qdd + [Fsym] + [e[0] for e in elems], dof_names, sp)
    n = len(new_funcs)
    M = [[lin[i].get(v, 0) for v in qdd] for i in range(n)]
    K = [[lin[i].get(v, 0) for v in q] for i in range(n)]
    C = [[lin[i].get(v, 0) for v in qd] for i in range(n)]
    vecs = [[lin[i].get(Fsym, 0) for i in range(n)]] + [[lin[i].get(e[0], 0) for i in range(n)]
                                                        for e in elems]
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
    if mesh is not None:
        k0, kterms = _harmonics(mesh["k"], t, W, "the mesh stiffness")
        if any(p for _, p, _, _, _ in kterms):
            raise ValueError("the mesh stiffness must not depend on Omega")
        exprs["mesh"] = [k0, mesh["b"], mesh["c"],
                         [[c, ph - (sp.pi / 2 if s else 0)] for _, _, c, ph, s in kterms]]
        korders = [o for o, _, _, _, _ in kterms]
        # the mesh damping sits in C on the mesh coordinate (delta' is a velocity)
        for i in range(n):
            C[i][mesh_dof] = C[i][mesh_dof] + vecs[0][i] * mesh["c"]
        exprs["nmesh"] = vecs[0]
    # element directions, in the new coordinates
    exprs["elems"] = []
    for j, (G, u, k, gap, kind) in enumerate(elems):
        uu = sp.expand(u)
        d = [sp.diff(uu, f) for f in new_funcs]
        if any(uu.has(f) for f in funcs if f not in new_funcs):
            raise ValueError(f"clearance {j} reads a coordinate the free mode elimination removed")
        exprs["elems"].append([d, vecs[1 + j], gap])
    args = [psym[nm] for nm in parameters]
    order = ["M", "C", "K", "Fmean", "Fharm", "mesh", "nmesh", "elems"]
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
        elements, info = [], None
        if mesh is not None:
            k0, b, c, kt = v["mesh"]
            terms = tuple((o, float(a), float(ph)) for o, (a, ph) in zip(korders, kt) if a != 0)
            stiff = Modulation(float(k0), terms)
            if not k0 > 0 or stiff.minimum() <= 0:
                raise ValueError(f"the mesh stiffness goes down to {stiff.minimum():.6g} (mean "
                                 f"{float(k0):g}): it must stay > 0")
            e = np.zeros(n)
            e[mesh_dof] = 1.0
            nvec = arr(v["nmesh"])
            elements.append(Element("deadzone", e, float(k0) * nvec, gap=float(b)))
            if terms:
                elements.append(Element("deadzone", e, nvec, gap=float(b),
                                        modulation=Modulation(0.0, terms)))
            info = MeshInfo(dof=mesh_dof, b=float(b), f_m=float(v["Fmean"][mesh_dof]),
                            xi_h=float(c) / 2, stiffness=stiff)
        for kind, (d, vec, gap) in zip(kinds, v["elems"]):
            elements.append(Element(kind, arr(d), arr(vec), gap=float(gap)))
        return System(M_, C_, K_, tuple(elements), arr(v["Fmean"]), harmonics,
                      dof_names=tuple(dof_names), name=name, mesh=info, params=params,
                      builder=make)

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


def _eliminate(mode, Mn, rows, funcs, names, w, e_expr, mesh_name, t, sp):
    """Replace the two coordinates of the free ``mode`` by the mesh coordinate
    ``delta = w . q - e``: its equation is ``delta'' = w . q''`` with the two
    accelerations taken from their own equations; the free mode drops out."""
    U = [int(i) for i in np.flatnonzero(np.abs(mode) > MODE_TOLERANCE)]
    X = [i for i in range(len(names)) if i not in U]
    text = _mode(mode, names)
    if len(U) != 2:
        raise ValueError(f"cannot remove the free mode {text}: the mesh must join exactly "
                         f"two otherwise unrestrained coordinates")
    if np.any(Mn[np.ix_(X, U)] != 0):
        raise ValueError(f"cannot remove the free mode {text}: the other equations carry "
                         f"its accelerations (mass coupling)")
    lam = sp.Function(mesh_name)(t)
    acc = [funcs[j].diff(t, 2) for j in U]
    MUU = sp.Matrix([[sp.expand(rows[i]).coeff(a) for a in acc] for i in U])
    rest = sp.Matrix([sp.expand(rows[i] - sum(MUU[k, m] * acc[m] for m in range(2)))
                      for k, i in enumerate(U)])
    uddot = -MUU.inv() * rest
    lam_row = (lam.diff(t, 2) - sum(w[i] * funcs[i].diff(t, 2) for i in X)
               - sum(w[U[k]] * uddot[k] for k in range(2)) + sp.diff(e_expr, t, 2))
    keep = [i for i in range(len(names)) if i != U[1]]
    new_rows = [sp.expand(lam_row) if i == U[0] else rows[i] for i in keep]
    for r in new_rows:
        if any(r.has(funcs[j]) for j in U):
            raise ValueError(f"cannot remove the free mode {text}: the coordinates "
                             f"{[names[j] for j in U]} enter elsewhere than through the mesh")
    new_funcs = [lam if i == U[0] else funcs[i] for i in keep]
    dof_names = [mesh_name if i == U[0] else names[i] for i in keep]
    return keep.index(U[0]), new_rows, new_funcs, dof_names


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
