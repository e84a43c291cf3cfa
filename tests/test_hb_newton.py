"""The compiled corrector of the condensed HB continuation (``hbgear.hb._newton_kernel``)
against the corrector's Python loop: the same iterations, to rounding."""
import numpy as np
import pytest

from hbgear import preset
from hbgear._backend import numba_available
from hbgear.continuation.corrector import _Arc, _checked, _null_vector, _oriented
from hbgear.continuation.options import ContinuationOptions
from hbgear.frc import frequency_response
from hbgear.hb import HBProblem
from hbgear.hb import aft

pytestmark = pytest.mark.skipif(not numba_available(), reason="needs numba")


def python_corrector(monkeypatch):
    monkeypatch.setattr(aft.HBProblem, "bordered_newton", lambda self, *a: NotImplemented)


@pytest.mark.parametrize("name, kw", [("hb", dict(aft="exact")), ("hb", dict(aft="sampled")),
                                      ("idler", dict(aft="exact"))])
def test_the_frc_is_the_python_correctors(name, kw, monkeypatch):
    model = preset(name)
    fast = frequency_response(model, (0.3, 2.5), method="aft", harmonics=9, **kw)
    with monkeypatch.context() as m:
        python_corrector(m)
        slow = frequency_response(model, (0.3, 2.5), method="aft", harmonics=9, **kw)
    assert fast.success and slow.success
    assert fast.omega.size == slow.omega.size
    np.testing.assert_allclose(fast.omega, slow.omega, rtol=0, atol=1e-10)
    np.testing.assert_allclose(fast.X, slow.X, rtol=0, atol=1e-9 * np.abs(slow.X).max())
    assert [sp.kind for sp in fast.special_points] == [sp.kind for sp in slow.special_points]
    np.testing.assert_allclose([sp.p for sp in fast.special_points],
                               [sp.p for sp in slow.special_points], rtol=0, atol=1e-9)


def _arc(problem, x0, p0):
    def residual(x, p):
        return problem.residual(x, p)
    residual.bordered_newton = problem.bordered_newton
    res = _checked(residual, x0.size)
    scale = np.full(x0.size, float(np.abs(x0).max()))
    return _Arc(res, scale, ContinuationOptions()), scale


@pytest.mark.parametrize("aft_kind", ["exact", "sampled"])
def test_one_corrector_call_gives_the_same_point_and_iterations(aft_kind):
    problem = HBProblem(preset("hb"), 9, condense=True, aft=aft_kind)
    omega = 1.3
    x0 = problem.linear_solution(omega)
    rng = np.random.default_rng(3)
    for k in range(6):
        arc, scale = _arc(problem, x0, omega)
        y_pred = np.concatenate([x0 / scale, [omega]])
        y_pred[:-1] += 0.05 * k * rng.standard_normal(x0.size)
        t = np.zeros(x0.size + 1)
        t[-1] = 1.0                          # the step at fixed Omega: a bordered Newton
        fast = arc._newton(y_pred, t)
        arc.res.bordered_newton = None       # the Python loop
        slow = arc._newton(y_pred, t)
        assert (fast is None) == (slow is None)
        if fast is not None:
            assert fast[2] == slow[2]
            np.testing.assert_allclose(fast[0], slow[0], rtol=0, atol=1e-12)
            np.testing.assert_allclose(fast[1], slow[1], rtol=1e-12, atol=1e-12)
            # the kernel's tangent solve is the Python corrector's null vector there
            assert fast[3] is not None
            np.testing.assert_allclose(_oriented(fast[3], t), _null_vector(slow[1][:-1], t),
                                       rtol=0, atol=1e-10)
            # the full harmonics left for expand() are the point's
            x = scale * fast[0][:-1]
            np.testing.assert_allclose(problem.expand(x, fast[0][-1]),
                                       problem._condensed(x, fast[0][-1])[0], atol=1e-12)


def test_without_the_compiled_residual_the_python_loop_serves():
    problem = HBProblem(preset("hb"), 5, condense=True, aft="exact")
    problem._kernel = None                    # the numpy form
    x0 = problem.linear_solution(1.0)
    assert problem.bordered_newton(np.concatenate([x0, [1.0]]), np.eye(x0.size + 1)[-1],
                                   np.ones(x0.size), 1e-10, 1e-12, 10) is NotImplemented
