"""The shared continuation step of periodic orbits (hbgear.shooting.stepping): its
predictor on polynomial data, where each branch of it is exact, and its correction on
the gear, where the quasi-Newton corrector and the Newton fallback reach the same orbit."""
import numpy as np
import pytest

from hbgear.model import preset
from hbgear.shooting import periodic_orbit
from hbgear.shooting.corrector import inverse_jacobian
from hbgear.shooting.periodmap import ParameterFamily
from hbgear.shooting.stepping import correct_step, predict
from hbgear.timedomain import IntegratorOptions


def cubic(p):
    return np.array([1.0 + 2 * p - p ** 2 + 0.5 * p ** 3, -p ** 3])


def dcubic(p):
    return np.array([2 - 2 * p + 1.5 * p ** 2, -3 * p ** 2])


def test_hermite_branch_is_exact_for_a_cubic():
    ps = [0.1, 0.2]
    got = predict(ps, [cubic(p) for p in ps], [dcubic(p) for p in ps], 0.27)
    np.testing.assert_allclose(got, cubic(0.27), rtol=1e-12, atol=1e-13)


def test_one_known_tangent_gives_the_tangent_line():
    ps, xs = [0.1, 0.2], [cubic(0.1), cubic(0.2)]
    got = predict(ps, xs, [None, dcubic(0.2)], 0.25)
    np.testing.assert_allclose(got, cubic(0.2) + 0.05 * dcubic(0.2), rtol=1e-14)
    got = predict([0.2], [cubic(0.2)], [dcubic(0.2)], 0.25)      # a single point too
    np.testing.assert_allclose(got, cubic(0.2) + 0.05 * dcubic(0.2), rtol=1e-14)


def test_unknown_tangents_give_the_lagrange_polynomial():
    def quad(p):
        return np.array([3 - p + 4 * p ** 2])
    ps = [0.0, 0.1, 0.3]
    got = predict(ps, [quad(p) for p in ps], [None, None, None], 0.45)
    np.testing.assert_allclose(got, quad(0.45), rtol=1e-12)


@pytest.fixture(scope="module")
def gear_step():
    system = preset("miter7", alpha=0.2)
    fam = ParameterFamily(system, "omega", 1.5, 1, IntegratorOptions(rtol=1e-10, atol=1e-12),
                          IntegratorOptions(rtol=1e-8, atol=1e-10))
    o1 = periodic_orbit(system, 1.5, period=1)
    o2 = periodic_orbit(system, 1.505, period=1, guess=o1.x0)
    return fam, o1, o2


def test_corrector_and_fallback_reach_the_same_orbit(gear_step):
    fam, o1, o2 = gear_step
    pm = fam.at(1.505)
    H = inverse_jacobian(o1.monodromy)
    quasi = correct_step(pm, o1.x0, H, 1e-10, fallback_iter=5, line_search=False)
    plain = correct_step(pm, o1.x0, None, 1e-10, fallback_iter=8, line_search=True)
    assert quasi is not None and quasi.correction is not None
    assert plain is not None and plain.correction is None
    np.testing.assert_allclose(quasi.x, o2.x0, atol=1e-8)
    np.testing.assert_allclose(plain.x, o2.x0, atol=1e-8)


def test_a_hopeless_guess_is_refused(gear_step):
    fam, o1, _ = gear_step
    far = o1.x0 + 50.0
    assert correct_step(fam.at(1.505), far, None, 1e-10, fallback_iter=2, line_search=False) is None
