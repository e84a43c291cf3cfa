"""The compiled condensed AFT residual equals the numpy form (hbgear.hb._aft_kernel)."""
import numpy as np
import pytest

from hbgear.hb.aft import HBProblem
from hbgear.model import preset
from hbgear.model.system import Element, Harmonic, Modulation, System
from hbgear import _backend as backend

pytestmark = pytest.mark.skipif(not backend.numba_available(), reason="needs numba (extra 'fast')")


def chain():
    """Four masses in a chain; the elements read DOFs 0 and 1 (so |S| = 2), one of each
    kind, two sharing an input (as the gear's mean and modulated mesh stiffness), and an
    excitation with Omega powers 0 and 2."""
    n = 4
    K = 2.0 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    C = 0.03 * np.eye(n) + 0.01 * K
    M = np.diag([1.0, 0.8, 1.3, 0.7])
    e0, e1 = np.eye(n)[0], np.eye(n)[1]
    d01 = e0 - e1
    mod = Modulation(0.0, ((1, 0.3, 0.4), (2, 0.1, -1.0)))
    elements = (Element("deadzone", e0, 0.5 * e0 - 0.2 * np.eye(n)[3], gap=0.3),
                Element("deadzone", e0, 0.5 * e0 - 0.2 * np.eye(n)[3], gap=0.3, modulation=mod),
                Element("cubic", d01, 0.2 * d01),
                Element("unilateral", e1, 0.7 * e1 + 0.1 * np.eye(n)[2], gap=0.2,
                        modulation=Modulation(1.0, ((1, 0.2, 0.0),))),
                Element("linear", e1, 0.3 * np.eye(n)[2]))
    harmonics = (Harmonic(1, 0.2 * e0 + 0.1 * np.eye(n)[3], 0.05 * e1),
                 Harmonic(2, 0.02 * np.eye(n)[2], 0.03 * e0, omega_power=2))
    return System(M, C, K, elements, 0.1 * e0, harmonics, name="chain")


def compare(problem, X, omega):
    assert problem._kernel is not None
    compiled = problem._condensed(X, omega)
    kernel, problem._kernel = problem._kernel, None
    reference = problem._condensed(X, omega)
    problem._kernel = kernel
    for name, a, b in zip(("X", "R", "J", "dR"), compiled, reference):
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-13 * max(1.0, np.abs(b).max()),
                                   err_msg=name)


@pytest.mark.parametrize("nu", [1, 2])
def test_kernel_equals_numpy_on_a_two_dof_support(nu):
    p = HBProblem(chain(), 5, nu=nu, N=48, condense=True)
    assert list(p.dofs) == [0, 1]
    rng = np.random.default_rng(3)
    for omega in (0.4, 1.3):
        X = p.linear_solution(omega) + 0.4 * rng.normal(size=p.size)
        compare(p, X, omega)


@pytest.mark.parametrize("name", ["hb", "cpnf"])
def test_kernel_equals_numpy_on_the_gear(name):
    p = HBProblem(preset(name, alpha=0.3), 9, condense=True)
    rng = np.random.default_rng(4)
    X = p.linear_solution(1.1) * (1 + 0.3 * rng.normal(size=p.size))
    compare(p, X, 1.1)
    # expand() after the compiled residual returns the cached full vector
    np.testing.assert_array_equal(p.restrict(p.expand(X, 1.1)), X)


def test_kernel_is_off_with_the_scipy_backend():
    old = backend.get_backend()
    try:
        backend.set_backend("scipy")
        assert HBProblem(preset("hb"), 5, condense=True)._kernel is None
    finally:
        backend.set_backend(old)
