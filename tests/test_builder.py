"""The sympy model builder: the built-in models rebuilt from their kinematics, the
rigid-mode elimination, the refused descriptions and the generated parameters."""
import numpy as np
import pytest
import sympy as sp

import hbgear
from hbgear.model import Clearance, Mesh, build
from hbgear.model.params import BEARINGS

TOL = 1e-12          # the rebuilt matrices equal the presets' to round-off
t, W = sp.symbols("t Omega")


def spur1dof_rebuilt(**defaults):
    x = sp.Function("x")(t)
    zeta, Fm, Fa, b = sp.symbols("zeta F_m F_a b")
    params = dict(zeta=0.05, F_m=0.1, F_a=0.05, b=1.0, **defaults)
    return build([x], kinetic=x.diff(t) ** 2 / 2,
                 meshes=[Mesh(x, half_backlash=b, damping=2 * zeta, name="x")],
                 forces={x: Fm + Fa * sp.cos(W * t)}, parameters=params, name="spur1dof")


def miter7_rebuilt(p):
    """The consistent 7-DOF miter gear from its kinematics: bearing masses 1/kh_j,
    the line of action s, two torsional arc coordinates of equal mass 2 (so that
    1/mu1 + 1/mu2 = 1) loaded by the torques (f_m + f_v cos(Omega t)) / a3."""
    x = [sp.Function(n)(t) for n in BEARINGS]
    u1, u2 = sp.Function("u1")(t), sp.Function("u2")(t)
    S = {n: sp.Symbol(n) for n in
         [f"xi_{b}" for b in BEARINGS] + [f"kap_{b}" for b in BEARINGS]
         + ["xi_h", "kh1", "kh2", "a1", "a2", "a3", "f_m", "f_v", "f_e", "alpha", "phi_k",
            "phi_e", "b"]}
    a1, a2, a3 = S["a1"], S["a2"], S["a3"]
    s = [a1, -a2, -a3, -a1, a2, a3]
    kh = [S["kh1"]] * 3 + [S["kh2"]] * 3
    mu = 2
    T = sum(xi.diff(t) ** 2 / (2 * k) for xi, k in zip(x, kh)) + mu * (u1.diff(t) ** 2 + u2.diff(t) ** 2) / 2
    V = sum(S[f"kap_{n}"] * xi ** 2 / (2 * k) for n, xi, k in zip(BEARINGS, x, kh))
    R = sum(S[f"xi_{n}"] * xi.diff(t) ** 2 / k for n, xi, k in zip(BEARINGS, x, kh))
    torque = (S["f_m"] + S["f_v"] * sp.cos(W * t)) / a3
    mesh = Mesh(sum(si * xi for si, xi in zip(s, x)) - a3 * (u1 - u2),
                stiffness=1 + S["alpha"] * sp.cos(W * t + S["phi_k"]), half_backlash=S["b"],
                damping=2 * S["xi_h"], error=S["f_e"] * sp.cos(W * t + S["phi_e"]), name="lam")
    geo = dict(zip(("a1", "a2", "a3", "a4", "a5"), p.geometry))
    values = {n: float(geo[n]) if n in geo else float(getattr(p, n)) for n in S}
    return build(x + [u1, u2], kinetic=T, potential=V, dissipation=R, meshes=[mesh],
                 forces={u1: -torque, u2: torque}, parameters=values, name="miter7 rebuilt")


def assert_same(a, b):
    for name in ("M", "C", "K", "mean_force"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=TOL, err_msg=name)
    assert len(a.elements) == len(b.elements)
    for ea, eb in zip(a.elements, b.elements):
        assert ea.kind == eb.kind and abs(ea.gap - eb.gap) <= TOL
        np.testing.assert_allclose(ea.direction, eb.direction, rtol=0, atol=TOL)
        np.testing.assert_allclose(ea.vector, eb.vector, rtol=0, atol=TOL)
        tau = np.linspace(0, 7, 29)
        np.testing.assert_allclose(ea.modulation(tau, 1.3), eb.modulation(tau, 1.3), rtol=0, atol=TOL)
    for omega in (0.7, 1.9):
        for xa, xb in zip(a.excitation(omega), b.excitation(omega)):
            np.testing.assert_allclose(xa, xb, rtol=0, atol=TOL)
    assert len(a.meshes) == len(b.meshes) == 1 and a.mesh.dof == b.mesh.dof
    for f in ("b", "f_m", "xi_h"):
        assert abs(getattr(a.mesh, f) - getattr(b.mesh, f)) <= TOL
    tau = np.linspace(0, 7, 29)
    np.testing.assert_allclose(a.mesh.stiffness(tau, 1.3), b.mesh.stiffness(tau, 1.3),
                               rtol=0, atol=TOL)


def test_spur1dof_rebuilt_equals_the_preset():
    assert_same(spur1dof_rebuilt(), hbgear.preset("spur1dof"))


@pytest.fixture(scope="module")
def miter():
    p = hbgear.preset("miter7", formulation="consistent", phi_e=0.4, phi_k=0.3)
    return miter7_rebuilt(p.params), p


def test_miter7_consistent_rebuilt_equals_the_preset(miter):
    assert_same(*miter)


def test_rebuilt_replace_follows_the_preset(miter):
    rebuilt, preset = miter
    assert_same(rebuilt.replace(f_m=0.2, alpha=0.1), preset.replace(f_m=0.2, alpha=0.1))


def test_a_simulation_of_the_rebuilt_model_is_the_presets(miter):
    rebuilt, preset = miter
    a = hbgear.simulate(rebuilt, 1.5, periods=20)
    b = hbgear.simulate(preset, 1.5, periods=20)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9)


def test_the_frcs_of_the_rebuilt_spur_gear_are_the_presets():
    for method in ("df", "aft"):
        a = hbgear.frequency_response(spur1dof_rebuilt(), (0.7, 1.1), method=method, harmonics=9)
        b = hbgear.frequency_response(hbgear.preset("spur1dof"), (0.7, 1.1), method=method,
                                      harmonics=9)
        assert a.omega.size == b.omega.size
        for name in ("omega", "X", "lam_min", "lam_max", "impact_state", "stable"):
            np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-10,
                                       err_msg=f"{method} {name}")
        for ma, mb in zip(a.meshes, b.meshes):
            for key in ma:
                if key != "impact_state":
                    np.testing.assert_allclose(ma[key], mb[key], rtol=0, atol=1e-10)


def test_an_orbit_of_the_rebuilt_miter_gear_is_the_presets(miter):
    rebuilt, preset = miter
    a, b = (hbgear.periodic_orbit(s, 1.5) for s in (rebuilt, preset))
    np.testing.assert_allclose(a.x0, b.x0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.multipliers, b.multipliers, rtol=0, atol=1e-8)
    assert a.label == b.label
    (ma,), (mb,) = a.to_dict()["meshes"], b.to_dict()["meshes"]
    assert ma["impact_state"] == mb["impact_state"]
    for key in ("lam_min", "lam_max", "nmdc", "bmdc", "dlc"):
        assert ma[key] == pytest.approx(mb[key], abs=1e-9)


def test_the_idler_preset_is_the_builders():
    from hbgear.model.idler import idler_description
    d = idler_description()
    built = build(d.pop("coordinates"), **d)
    preset = hbgear.preset("idler")
    for name in ("M", "C", "K", "mean_force"):
        np.testing.assert_array_equal(getattr(built, name), getattr(preset, name))
    assert built.meshes == preset.meshes


def torsional_pair(**kw):
    th1, th2 = sp.Function("th1")(t), sp.Function("th2")(t)
    J1, J2, r1, r2, T0 = sp.symbols("J1 J2 r1 r2 T0")
    return build([th1, th2], kinetic=(J1 * th1.diff(t) ** 2 + J2 * th2.diff(t) ** 2) / 2,
                 meshes=[Mesh(r1 * th1 - r2 * th2, half_backlash=0.5, damping=0.1)],
                 forces={th1: T0, th2: -T0 * r2 / r1},
                 parameters=dict(J1=1.0, J2=3.0, r1=1.0, r2=2.0, T0=0.2), **kw)


def test_the_free_rotation_of_a_torsional_pair_is_removed():
    s = torsional_pair()
    assert s.ndof == 1 and s.dof_names == ("delta",) and s.mesh.dof == 0
    # delta'' + (r1^2/J1 + r2^2/J2) F = r1 T0 / J1 + r2^2 T0 / (r1 J2)
    np.testing.assert_allclose(s.elements[0].vector, [1 + 4 / 3])
    np.testing.assert_allclose(s.mean_force, [0.2 + 4 * 0.2 / 3])
    np.testing.assert_allclose(s.C, [[0.1 * (1 + 4 / 3)]])


def test_the_free_mode_is_named_when_it_is_kept():
    with pytest.raises(ValueError, match=r"free mode.*th1.*th2.*eliminate_rigid=True"):
        torsional_pair(eliminate_rigid=False)


def wheels(count, meshes=None, **kw):
    """``count`` wheels of masses 1, 2, ... in a chain of meshes ``u_j - u_{j+1}`` (or the
    given pairs), loaded at the ends."""
    u = [sp.Function(f"u{j + 1}")(t) for j in range(count)]
    pairs = [(j, j + 1) for j in range(count - 1)] if meshes is None else meshes
    ms = [Mesh(u[a] - u[b], damping=0.1, name=f"lam{k + 1}",
               stiffness=1 + 0.2 * sp.cos(W * t - k), error=0.05 * sp.cos(W * t + k))
          for k, (a, b) in enumerate(pairs)]
    T = sum((j + 1) * v.diff(t) ** 2 for j, v in enumerate(u)) / 2
    return build(u, kinetic=T, meshes=ms, forces={u[0]: 0.1, u[-1]: -0.1}, **kw)


def test_a_chain_of_meshes_becomes_its_relative_coordinates():
    s = wheels(4)
    assert s.ndof == 3 and s.dof_names == ("lam1", "lam2", "lam3")
    assert [m.dof for m in s.meshes] == [0, 1, 2] and [m.name for m in s.meshes] == list(s.dof_names)
    # lam_k'' = u_k'' - u_{k+1}'', u_j'' = (F_{j-1} - F_j + load_j) / j: the force of mesh
    # j enters lam_k along 1/k + 1/(k+1) (k = j), -1/(k+1) (k = j - 1), -1/k (k = j + 1)
    N = np.zeros((3, 3))
    for j in range(3):
        N[j, j] = 1 / (j + 1) + 1 / (j + 2)
        if j + 1 < 3:
            N[j + 1, j] = -1 / (j + 2)
        if j > 0:
            N[j - 1, j] = -1 / (j + 1)
    vectors = [e.vector for e in s.elements if e.modulation.mean != 0]
    np.testing.assert_allclose(np.column_stack(vectors), N, atol=1e-14)
    np.testing.assert_allclose(s.C, 0.1 * N, atol=1e-14)
    np.testing.assert_allclose(s.mean_force, [0.1, 0, 0.1 / 4], atol=1e-14)
    for k, m in enumerate(s.meshes):
        assert m.stiffness.harmonics == ((1, 0.2, -float(k)),)


def test_meshes_that_are_coordinates_already():
    x, y = sp.Function("x")(t), sp.Function("y")(t)
    s = build([x, y], kinetic=(x.diff(t) ** 2 + y.diff(t) ** 2) / 2, potential=(x - y) ** 2 / 2,
              meshes=[Mesh(y, name="b", half_backlash=0.5), Mesh(x, name="a")],
              forces={x: 0.1, y: 0.2})
    assert [(m.dof, m.name, m.b) for m in s.meshes] == [(1, "b", 0.5), (0, "a", 1.0)]
    assert [m.f_m for m in s.meshes] == [0.2, 0.1]


def test_a_mesh_that_is_not_a_coordinate_is_named():
    x, y = sp.Function("x")(t), sp.Function("y")(t)
    with pytest.raises(ValueError, match=r"mesh 1 \(d\): without a free mode"):
        build([x, y], kinetic=(x.diff(t) ** 2 + y.diff(t) ** 2) / 2, potential=(x ** 2 + y ** 2) / 2,
              meshes=[Mesh(x, name="c"), Mesh(x + y, name="d")])


def test_the_free_rotation_of_a_train_is_named_when_kept():
    with pytest.raises(ValueError, match=r"free mode.*1\*u1 \+ 1\*u2 \+ 1\*u3.*eliminate_rigid=True"):
        wheels(3, eliminate_rigid=False)


def test_a_closed_loop_of_meshes_cannot_remove_its_free_mode():
    with pytest.raises(ValueError, match=r"cannot remove the free mode 1\*u1 \+ 1\*u2 \+ 1\*u3: "
                                         r"its 3 coordinates need 2 independent meshes joining "
                                         r"them, found 3"):
        wheels(3, meshes=[(0, 1), (1, 2), (2, 0)])


def test_two_free_modes_are_named():
    with pytest.raises(ValueError, match=r"free mode\(s\) .*u3.*removes one free mode"):
        wheels(3, meshes=[(0, 1)])


def test_mesh_names_must_differ():
    x = sp.Function("x")(t)
    with pytest.raises(ValueError, match=r"mesh names must differ, got \['delta', 'delta'\]"):
        build([x], kinetic=x.diff(t) ** 2 / 2, meshes=[Mesh(x), Mesh(x)])


def test_the_stiffness_of_the_second_mesh_is_checked():
    x, y = sp.Function("x")(t), sp.Function("y")(t)
    with pytest.raises(ValueError, match=r"goes down to -0.1 .* mesh 1 \(b\)"):
        build([x, y], kinetic=(x.diff(t) ** 2 + y.diff(t) ** 2) / 2,
              meshes=[Mesh(x, name="a"), Mesh(y, name="b", stiffness=1 + 1.1 * sp.cos(W * t))],
              forces={x: 0.1, y: 0.1})


def one_dof(**kw):
    x = sp.Function("x")(t)
    args = dict(kinetic=x.diff(t) ** 2 / 2, potential=x ** 2 / 2, parameters=dict(k=1.0))
    args.update(kw)
    return x, build([x], **args)


def test_a_nonlinear_term_outside_the_elements_is_named():
    x = sp.Function("x")(t)
    with pytest.raises(ValueError, match=r"nonlinear term 4\*x\*\*3 in the equation of .x.: declare it"):
        build([x], kinetic=x.diff(t) ** 2 / 2, potential=x ** 2 / 2 + x ** 4)


def test_an_unknown_symbol_is_named():
    x = sp.Function("x")(t)
    with pytest.raises(ValueError, match="unknown symbol 'kk' in potential energy"):
        build([x], kinetic=x.diff(t) ** 2 / 2, potential=sp.Symbol("kk") * x ** 2 / 2)


def test_a_singular_mass_matrix_is_named():
    x, y = sp.Function("x")(t), sp.Function("y")(t)
    with pytest.raises(ValueError, match=r"mass matrix is singular.*\['y'\]"):
        build([x, y], kinetic=x.diff(t) ** 2 / 2, potential=x ** 2 / 2 + y ** 2 / 2)


def test_a_mesh_stiffness_that_goes_negative_is_refused():
    x = sp.Function("x")(t)
    with pytest.raises(ValueError, match="mesh stiffness goes down to -0.2"):
        build([x], kinetic=x.diff(t) ** 2 / 2, meshes=[Mesh(x, stiffness=1 + 1.2 * sp.cos(W * t))],
              forces={x: 0.1})


def test_a_negative_spring_is_refused():
    x = sp.Function("x")(t)
    with pytest.raises(ValueError, match="stiffness of coordinate 'x' is negative"):
        build([x], kinetic=x.diff(t) ** 2 / 2, potential=-x ** 2 / 2)
    with pytest.raises(ValueError, match="stiffness of clearance 0"):
        build([x], kinetic=x.diff(t) ** 2 / 2, potential=x ** 2 / 2,
              clearances=[Clearance(x, stiffness=-1.0, gap=0.1)])


def test_a_bearing_clearance_is_an_element():
    x = sp.Function("x")(t)
    s = build([x], kinetic=x.diff(t) ** 2, potential=x ** 2 / 2,
              clearances=[Clearance(x, stiffness=3.0, gap=0.1, kind="unilateral")])
    e = s.elements[0]
    assert e.kind == "unilateral" and e.gap == 0.1
    np.testing.assert_allclose(e.vector, [1.5])
    np.testing.assert_allclose(s.K, [[0.5]])


def test_inertial_excitation_keeps_its_power_of_omega():
    x = sp.Function("x")(t)
    s = build([x], kinetic=x.diff(t) ** 2 / 2, potential=x ** 2 / 2,
              forces={x: 0.3 * W ** 2 * sp.sin(2 * W * t)})
    (h,) = s.harmonics
    assert (h.order, h.omega_power) == (2, 2)
    np.testing.assert_allclose([h.cos[0], h.sin[0]], [0, 0.3], atol=1e-15)


def test_parameters_replace_is_validated():
    s = spur1dof_rebuilt()
    assert s.replace(F_m=0.2).mean_force[0] == 0.2
    with pytest.raises(ValueError, match="unknown parameter"):
        s.replace(nope=1.0)
    with pytest.raises(ValueError, match="finite"):
        s.params.replace(b=float("nan"))
    with pytest.raises(dataclasses_frozen_error()):
        s.params.b = 2.0


def dataclasses_frozen_error():
    import dataclasses
    return dataclasses.FrozenInstanceError


def test_a_mesh_named_like_a_kept_coordinate_is_refused():
    x, th1, th2 = (sp.Function(n)(t) for n in ("x", "th1", "th2"))
    with pytest.raises(ValueError, match=r"mesh coordinate name\(s\) \['x'\] already name"):
        build([x, th1, th2], kinetic=(x.diff(t) ** 2 + th1.diff(t) ** 2 + th2.diff(t) ** 2) / 2,
              potential=x ** 2 / 2, meshes=[Mesh(th1 - th2 + x, name="x")])
