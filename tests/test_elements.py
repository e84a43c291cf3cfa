"""Every element kind through every engine, in every region (hbgear.model.elements).

The element table holds the one definition of each kind's characteristic ``g, g'``;
these tests check that the Element methods, the scalar (and compiled) forms, the
time integrator's right-hand sides (compiled kernel and scipy fallback), the AFT
residual (numpy form and compiled kernel) and the metrics all give the table's
values, at points inside every region of every kind and next to its boundaries.
"""
import ast
import os
import subprocess
import sys

import numpy as np
import pytest

from hbgear import metrics
from hbgear.hb import _aft_kernel
from hbgear.hb.aft import HBProblem
from hbgear.model import elements
from hbgear.model.system import Element, Harmonic, Modulation, System
from hbgear import _backend
from hbgear.timedomain import _dop853, _scipy_path, backend

GAP = 0.4                   # b of the kinds with a gap
EDGE = 1e-7                 # distance of the points next to a region boundary
OMEGA, TAU = 1.3, 0.7       # excitation frequency and instant of the right-hand sides
MASS, DAMPING, STIFFNESS = 1.7, 0.13, 0.6
MODULATION = Modulation(1.5, ((1, 0.2, 0.3),))
VELOCITY = 0.31

# (u, expected region) per kind: inside every region, next to and on its boundaries
POINTS = {
    "deadzone": [(-1.3, -1), (-GAP - EDGE, -1), (-GAP, 0), (-GAP + EDGE, 0), (0.0, 0),
                 (0.25, 0), (GAP - EDGE, 0), (GAP, 0), (GAP + EDGE, 1), (1.1, 1)],
    "unilateral": [(-1.3, 0), (-GAP - EDGE, 0), (-GAP, 0), (0.1, 0), (GAP - EDGE, 0),
                   (GAP, 0), (GAP + EDGE, 1), (1.1, 1)],
    "cubic": [(-1.3, 0), (-GAP, 0), (0.0, 0), (0.7, 0), (1.1, 0)],
    "linear": [(-1.3, 0), (-GAP, 0), (0.0, 0), (0.7, 0), (1.1, 0)],
}
CASES = [(name, u, r) for name, pts in POINTS.items() for u, r in pts]


def by_hand(name, u, b=GAP):
    """``g(u), g'(u)`` written from the physics, independently of the table."""
    if name == "deadzone":
        return (u - b, 1.0) if u > b else ((u + b, 1.0) if u < -b else (0.0, 0.0))
    if name == "unilateral":
        return (u - b, 1.0) if u > b else (0.0, 0.0)
    if name == "cubic":
        return u ** 3, 3.0 * u ** 2
    return u, 1.0


def close(actual, expected):
    """Equal up to rounding (``u**3`` and ``u*u*u`` may differ in the last bit)."""
    np.testing.assert_allclose(np.asarray(actual, dtype=float), expected, rtol=1e-15, atol=0)


def one_dof(name):
    """``MASS q'' + DAMPING q' + STIFFNESS q + m(tau) g(q) = F(tau)`` with one element."""
    one = np.ones(1)
    e = Element(name, one, one, gap=GAP if elements.KINDS[name].has_gap else 0.0,
                modulation=MODULATION)
    return System([[MASS]], [[DAMPING]], [[STIFFNESS]], (e,), [0.2],
                  (Harmonic(1, [0.1], [0.05]),), name=f"one-{name}")


def acceleration_by_hand(system, q, v, g):
    F = system.force(TAU, OMEGA)[0]
    m = system.elements[0].modulation(TAU, OMEGA)
    return (F - DAMPING * v - STIFFNESS * q - m * g) / MASS


def slope_by_hand(system, dg):
    """``d q'' / d q`` (the tangent column's acceleration for the tangent ``(1, 0)``)."""
    return (-STIFFNESS - system.elements[0].modulation(TAU, OMEGA) * dg) / MASS


@pytest.fixture(scope="module")
def compiled():
    """The compiled integrator kernel and scalar forms, or None without numba."""
    if _backend.get_backend() != "numba":
        return None
    import numba
    kern = backend.kernel()

    characteristic = numba.njit(inline="always")(elements.characteristic)
    piece = numba.njit(inline="always")(elements.piece)
    region = numba.njit(inline="always")(elements.region)

    @numba.njit
    def call_characteristic(c, u, b):      # inlined into a compiled caller, as in the kernels
        return characteristic(c, u, b)

    @numba.njit
    def call_piece(c, u, r, b):
        return piece(c, u, r, b)

    @numba.njit
    def call_region(c, u, b):
        return region(c, u, b)

    return dict(kernel=kern, characteristic=call_characteristic, piece=call_piece,
                region=call_region)


# ---------------------------------------------------------------- the table itself
def test_codes_are_unique_and_every_module_uses_them():
    codes = [k.code for k in elements.KINDS.values()]
    assert len(set(codes)) == len(codes) == 4
    assert elements.ELEMENT_KINDS == ("deadzone", "cubic", "linear", "unilateral")
    assert [elements.BY_CODE[c].name for c in sorted(codes)] == list(elements.ELEMENT_KINDS)
    from hbgear.model import ELEMENT_KINDS
    from hbgear.model.system import ELEMENT_KINDS as system_kinds
    assert ELEMENT_KINDS == system_kinds == elements.ELEMENT_KINDS
    assert _aft_kernel.KIND_CODES == {name: k.code for name, k in elements.KINDS.items()}
    assert (_dop853.KIND_DEADZONE, _dop853.KIND_CUBIC, _dop853.KIND_LINEAR,
            _dop853.KIND_UNILATERAL) == (elements.DEADZONE, elements.CUBIC, elements.LINEAR,
                                         elements.UNILATERAL)
    for name in elements.KINDS:           # the integrator packs the table's code
        P, I, _, sw_gap = backend.pack(one_dof(name), OMEGA)
        assert backend.unpack(P, I)["kinds"].tolist() == [elements.code(name)]
        assert sw_gap.size == (1 if elements.KINDS[name].has_gap else 0)
        if elements.KINDS[name].one_sided:
            assert sw_gap[0] == -GAP      # the one-sided switching surface's mark
    with pytest.raises(ValueError, match="element kind must be one of"):
        elements.kind("quadratic")


def test_regions_of_the_kinds():
    assert elements.KINDS["deadzone"].regions == (-1, 0, 1)
    assert elements.KINDS["unilateral"].regions == (0, 1)
    assert elements.KINDS["cubic"].regions == elements.KINDS["linear"].regions == (0,)
    assert [k.name for k in elements.KINDS.values() if k.has_gap] == ["deadzone", "unilateral"]
    assert [k.name for k in elements.KINDS.values() if k.one_sided] == ["unilateral"]
    assert [k.name for k in elements.KINDS.values() if not k.piecewise_linear] == ["cubic"]
    for name, pts in POINTS.items():   # every region is visited by the points
        assert {r for _, r in pts} == set(elements.KINDS[name].regions)


def test_the_table_imports_nothing_from_the_package():
    with open(elements.__file__) as fh:
        tree = ast.parse(fh.read())
    imported = {a.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import)
                for a in node.names}
    imported |= {node.module.split(".")[0] if node.level == 0 else "." for node in ast.walk(tree)
                 if isinstance(node, ast.ImportFrom)}
    assert imported <= {"__future__", "dataclasses", "numpy"}


def test_the_package_works_without_numba():
    code = ("import sys; sys.modules['numba'] = None\n"
            "import numpy as np\n"
            "from hbgear.model import elements, preset\n"
            "from hbgear import _backend\nfrom hbgear.timedomain import simulate\n"
            "assert not _backend.numba_available() and _backend.get_backend() == 'scipy'\n"
            "assert elements.characteristic(elements.DEADZONE, 1.0, 0.4) == (0.6, 1.0)\n"
            "r = simulate(preset('spur1dof'), 1.0, periods=2)\n"
            "assert r.success and np.all(np.isfinite(r.x))\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    subprocess.run([sys.executable, "-c", code], check=True, env=env)


# ---------------------------------------------------------------- g, g' everywhere
@pytest.mark.parametrize("name, u, r", CASES)
def test_numpy_and_scalar_forms_and_element_methods(name, u, r, compiled):
    kind = elements.KINDS[name]
    g, dg = by_hand(name, u)
    b = GAP if kind.has_gap else 0.0
    assert kind.region(u, b) == r and elements.region(kind.code, u, b) == r
    close((kind.g(u, b), kind.dg(u, b)), (g, dg))
    e = one_dof(name).elements[0]
    close((e.g(u), e.dg(u)), (g, dg))
    assert e.region(u) == r
    close(elements.characteristic(kind.code, u, b), (g, dg))
    close(elements.piece(kind.code, u, r, b), (g, dg))
    close(kind.piece(u, r, b), (g, dg))
    # vectorised: all the kind's points at once
    us = np.array([p for p, _ in POINTS[name]])
    close(kind.g(us, b), [by_hand(name, p)[0] for p in us])
    close(kind.dg(us, b), [by_hand(name, p)[1] for p in us])
    np.testing.assert_array_equal(kind.region(us, b), [q for _, q in POINTS[name]])
    if compiled is not None:
        close(compiled["characteristic"](kind.code, u, b), (g, dg))
        close(compiled["piece"](kind.code, u, r, b), (g, dg))
        assert compiled["region"](kind.code, u, b) == r
    if name == "deadzone":             # the metrics' mesh force and contact regime
        close(metrics.dead_zone(u, GAP), g)
        assert metrics.load._DEAD_ZONE.region(u, GAP) == r


def _integrator_rhs(system, q, v, region, compiled, scipy=False):
    """``(q'', d q''/d q)`` of the integrator's right-hand side with the switching
    surface (if any) frozen in ``region`` (None: the integrator's own initial region)."""
    P, I, sw_w, sw_gap = backend.pack(system, OMEGA)
    y = np.array([q, v, 1.0, 0.0])
    reg = backend.unpack(P, I)["reg"]       # a view of I
    if sw_gap.size:
        if region is None:
            init = compiled["kernel"].initial_regions if compiled else _dop853.initial_regions
            init(y, sw_w, sw_gap, reg)
        else:
            reg[0] = region
    if scipy:
        out = _scipy_path._make_rhs(backend.unpack(P, I), 1)(TAU, y)
    else:
        rhs = compiled["kernel"].rhs if compiled else _dop853.rhs
        out = np.empty(4)
        rhs(TAU, y, out, P, I, 1)
    assert out[0] == v and out[2] == 0.0
    return out[1], out[3], (int(reg[0]) if sw_gap.size else 0)


@pytest.mark.parametrize("scipy", [False, True], ids=["dop853", "scipy"])
@pytest.mark.parametrize("name, u, r", CASES)
def test_time_integrator_right_hand_sides(name, u, r, scipy, compiled):
    system = one_dof(name)
    g, dg = by_hand(name, u)
    # off the boundaries any velocity; on them the velocity 0 keeps the open region
    v = 0.0 if elements.KINDS[name].has_gap and abs(abs(u) - GAP) < EDGE / 2 else VELOCITY
    acc, slope, region = _integrator_rhs(system, u, v, None, compiled, scipy)
    assert region == r
    np.testing.assert_allclose(acc, acceleration_by_hand(system, u, v, g), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(slope, slope_by_hand(system, dg), rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("scipy", [False, True], ids=["dop853", "scipy"])
@pytest.mark.parametrize("name", ["deadzone", "unilateral"])
def test_frozen_regions_continue_their_piece(name, scipy, compiled):
    # the integrator keeps a region through a step: its piece, continued past the boundary
    kind = elements.KINDS[name]
    system = one_dof(name)
    for r in kind.regions:
        for u in (-1.1, -GAP, 0.1, GAP, 1.3):
            g, dg = elements.piece(kind.code, u, r, GAP)
            expected = {1: (u - GAP, 1.0), -1: (u + GAP, 1.0), 0: (0.0, 0.0)}[r]
            assert (g, dg) == expected
            close(kind.piece(u, r, GAP), expected)
            acc, slope, region = _integrator_rhs(system, u, VELOCITY, r, compiled, scipy)
            assert region == r
            np.testing.assert_allclose(acc, acceleration_by_hand(system, u, VELOCITY, g),
                                       rtol=1e-14, atol=1e-15)
            np.testing.assert_allclose(slope, slope_by_hand(system, dg), rtol=1e-14, atol=1e-15)


def _constant_state(problem, u):
    X = np.zeros(problem.size)
    X[0] = u                              # the mean of DOF 0 (harmonic-major layout)
    return X


@pytest.mark.parametrize("name, u, r", CASES)
def test_aft_residual_numpy_form(name, u, r):
    # on a constant state every sample reads u: R_0 = K u + m0 g(u) - F0, J_00 = K + m0 g'(u)
    system = one_dof(name)
    p = HBProblem(system, 3, N=16)
    g, dg = by_hand(name, u)
    R, J, _ = p.residual(_constant_state(p, u), OMEGA)
    m0 = MODULATION.mean
    np.testing.assert_allclose(R[0], STIFFNESS * u + m0 * g - 0.2, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(J[0, 0], STIFFNESS + m0 * dg, rtol=1e-13, atol=1e-14)
    Rnl, Jnl = p.nonlinear(_constant_state(p, u))
    np.testing.assert_allclose(Rnl[0], m0 * g, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(Jnl[0, 0], m0 * dg, rtol=1e-13, atol=1e-14)


@pytest.mark.parametrize("name, u, r", CASES)
def test_aft_residual_compiled_kernel(name, u, r, compiled):
    if compiled is None:
        pytest.skip("needs numba (extra 'fast')")
    # the element reads DOF 0; DOF 1 is linear and uncoupled, so the condensed residual
    # of a constant state is the one-DOF one
    e0 = np.eye(2)[0]
    e = Element(name, e0, e0, gap=GAP if elements.KINDS[name].has_gap else 0.0,
                modulation=MODULATION)
    system = System(np.diag([MASS, 1.0]), np.diag([DAMPING, 0.1]), np.diag([STIFFNESS, 1.0]),
                    (e,), [0.2, 0.0], (Harmonic(1, [0.1, 0.0], [0.05, 0.0]),))
    p = HBProblem(system, 3, N=16, condense=True)
    assert list(p.dofs) == [0] and p._kernel is not None
    g, dg = by_hand(name, u)
    X = _constant_state(p, u)
    R, J, _ = p.residual(X, OMEGA)
    m0 = MODULATION.mean
    np.testing.assert_allclose(R[0], STIFFNESS * u + m0 * g - 0.2, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(J[0, 0], STIFFNESS + m0 * dg, rtol=1e-13, atol=1e-14)
    kernel, p._kernel = p._kernel, None     # the numpy form of the same condensed residual
    try:
        R2, J2, _ = p.residual(X, OMEGA)
    finally:
        p._kernel = kernel
    np.testing.assert_allclose(R, R2, rtol=0, atol=1e-14)
    np.testing.assert_allclose(J, J2, rtol=0, atol=1e-14)
