"""Tests of hbgear.continuation on closed-form branches: folds, Duffing, stop reasons."""
import numpy as np
import pytest
from numpy.polynomial import polynomial as P

from hbgear.continuation import (STOP_END_OF_RANGE, STOP_LEFT_RANGE, STOP_MAX_STEPS,
                                 STOP_STEP_TOO_SMALL, Branch, ContinuationOptions,
                                 SpecialPoint, continuation, fixed_parameter_solve)

SQRT3 = np.sqrt(3.0)
PLASTIC = 1.3247179572447460  # real root of x^3 - x - 1 = 0


def cubic(x, p):
    """R = x^3 - x - p: folds at x = -+1/sqrt 3, p = +-2/(3 sqrt 3)."""
    return x ** 3 - x - p, np.diag(3.0 * x ** 2 - 1.0), -np.ones(1)


def parabola(x, p):
    """R = x^2 + p - 1: one fold at (x, p) = (0, 1)."""
    return x ** 2 + p - 1.0, np.diag(2.0 * x), np.ones(1)


def line(x, p):
    return x - p, np.eye(1), -np.ones(1)


# Duffing q'' + 2 z q' + q + g q^3 = F cos(W t), one harmonic q = a_c cos + a_s sin:
# q'' = -W^2 q, 2 z q' = 2 z W (a_s cos - a_c sin) and q^3 -> (3/4) A^2 q,
# A^2 = a_c^2 + a_s^2; balancing cos and sin gives the residual below.
Z, G, F = 0.025, 0.1, 0.18
C3 = 0.75 * G


def duffing(x, w):
    ac, as_ = x
    k = 1.0 - w * w + C3 * (ac * ac + as_ * as_)
    r = np.array([k * ac + 2 * Z * w * as_ - F, k * as_ - 2 * Z * w * ac])
    j = np.array([[k + 2 * C3 * ac * ac, 2 * Z * w + 2 * C3 * ac * as_],
                  [-2 * Z * w + 2 * C3 * ac * as_, k + 2 * C3 * as_ * as_]])
    rp = np.array([-2 * w * ac + 2 * Z * as_, -2 * w * as_ - 2 * Z * ac])
    return r, j, rp


def duffing_linear_guess(w):
    d = (1 - w * w) ** 2 + (2 * Z * w) ** 2
    return np.array([F * (1 - w * w) / d, F * 2 * Z * w / d])


def duffing_amplitude_cubic(w2):
    """Coefficients (low to high) in u = A^2 of
    u ((1 - w2 + c u)^2 + 4 z^2 w2) - F^2, as polynomials in w2 = W^2."""
    one_m = np.array([1.0, -1.0])
    return [np.array([-F * F]),
            P.polyadd(P.polymul(one_m, one_m), [0.0, 4 * Z * Z]),
            2 * C3 * one_m,
            np.array([C3 * C3])]


def duffing_folds():
    """Fold frequencies (ascending) and amplitudes: zeros of the discriminant
    of the amplitude cubic, and the double root u there."""
    d, c, b, a = duffing_amplitude_cubic(None)
    m = P.polymul
    disc = P.polysub(P.polyadd(P.polysub(18 * m(m(a, b), m(c, d)), 4 * m(m(b, m(b, b)), d)),
                               m(m(b, b), m(c, c))),
                     P.polyadd(4 * m(a, m(c, m(c, c))), 27 * m(m(a, a), m(d, d))))
    w2 = np.array([r.real for r in P.polyroots(disc) if abs(r.imag) < 1e-12 and r.real > 0])
    out = []
    for v in np.sort(w2):
        coef = [P.polyval(v, q) for q in (d, c, b, a)]
        # the double root is a root of the derivative 3 a u^2 + 2 b u + c too
        cand = np.roots([3 * coef[3], 2 * coef[2], coef[1]]).real
        u = cand[np.argmin(np.abs(np.polyval(coef[::-1], cand)))]
        out.append((np.sqrt(v), np.sqrt(u)))
    return out


def duffing_peak():
    """max A: dA/dW = 0 gives 1 - W^2 + c A^2 = 2 z^2, then
    4 z^2 c u^2 + 4 z^2 (1 - z^2) u - F^2 = 0."""
    u = max(np.roots([4 * Z * Z * C3, 4 * Z * Z * (1 - Z * Z), -F * F]).real)
    return np.sqrt(u), np.sqrt(1 + C3 * u - 2 * Z * Z)


# ------------------------------------------------------------------- folds
def test_cubic_passes_both_folds():
    br = continuation(cubic, [-1.3], -1.0, 1.0)
    assert isinstance(br, Branch)
    assert br.success and br.stop_reason == STOP_END_OF_RANGE, br.message
    dp = br.tangent[:, -1]
    assert np.count_nonzero(np.sign(dp[:-1]) != np.sign(dp[1:])) == 2  # p reverses twice
    np.testing.assert_allclose(br.x[0], [-PLASTIC], atol=1e-10)
    assert br.p[-1] == 1.0  # placed exactly at p_end
    np.testing.assert_allclose(br.x[-1], [PLASTIC], atol=1e-10)
    # every point solves R = 0 and the whole branch is there, unstable middle included
    np.testing.assert_allclose(br.x[:, 0] ** 3 - br.x[:, 0] - br.p, 0.0, atol=1e-9)
    assert br.x.min() < -1.3 and br.x.max() > 1.3 and np.any(np.abs(br.x) < 0.1)
    folds = br.folds
    assert [f.kind for f in folds] == ["fold", "fold"]
    p_fold = 2.0 / (3.0 * SQRT3)
    assert abs(folds[0].p - p_fold) < 1e-8 and abs(folds[1].p + p_fold) < 1e-8
    np.testing.assert_allclose(folds[0].x, [-1 / SQRT3], atol=1e-7)
    np.testing.assert_allclose(folds[1].x, [1 / SQRT3], atol=1e-7)
    for f in folds:
        assert f.data["located"] and abs(f.data["dp_ds"]) < 1e-7
        assert br.tangent[f.index, -1] * br.tangent[f.index + 1, -1] < 0
        assert f.bracket == (br.p[f.index], br.p[f.index + 1])
    assert isinstance(folds[0], SpecialPoint)


def test_cubic_downwards_from_upper_branch():
    br = continuation(cubic, [1.3], 1.0, -1.0, options=ContinuationOptions(direction=-1))
    assert br.success and br.p[-1] == -1.0
    np.testing.assert_allclose(br.x[-1], [-PLASTIC], atol=1e-10)
    np.testing.assert_allclose(sorted(f.p for f in br.folds), [-2 / (3 * SQRT3), 2 / (3 * SQRT3)],
                               atol=1e-8)


def test_fold_location_can_be_turned_off():
    br = continuation(cubic, [-1.3], -1.0, 1.0, options=ContinuationOptions(locate_folds=False))
    assert br.success and br.special_points == []


def test_left_the_range_after_fold():
    br = continuation(parabola, [1.0], 0.0, 2.0)
    assert br.success and br.stop_reason == STOP_LEFT_RANGE, br.message
    assert br.p[-1] < 0.0 and np.all(br.p[:-1] >= 0.0)
    assert br.x[-1, 0] < -0.99  # came back on the lower half x = -sqrt(1 - p)
    (fold,) = br.folds
    assert abs(fold.p - 1.0) < 1e-10 and abs(fold.x[0]) < 1e-7


# ------------------------------------------------------------------ Duffing
def test_duffing_frequency_response():
    br = continuation(duffing, duffing_linear_guess(0.5), 0.5, 2.0,
                      options=ContinuationOptions(ds_max=0.05))
    assert br.success and br.stop_reason == STOP_END_OF_RANGE, br.message
    amp = np.hypot(br.x[:, 0], br.x[:, 1])
    # every point satisfies the amplitude equation
    w = br.p
    lhs = amp ** 2 * ((1 - w ** 2 + C3 * amp ** 2) ** 2 + (2 * Z * w) ** 2)
    np.testing.assert_allclose(lhs, F * F, rtol=1e-8)
    # folds against the discriminant of the amplitude cubic
    (w_up, a_up), (w_down, a_down) = duffing_folds()
    assert 1.10 < w_up < 1.13 and 1.26 < w_down < 1.28  # ~1.1156 and ~1.2675
    folds = br.folds
    assert len(folds) == 2
    assert abs(folds[0].p - w_down) < 1e-8  # jump-down fold reached first
    assert abs(folds[1].p - w_up) < 1e-8
    assert abs(np.hypot(*folds[0].x) - a_down) < 1e-6
    assert abs(np.hypot(*folds[1].x) - a_up) < 1e-6
    # peak amplitude A = 2.8416 (backbone near W = 1.267): parabola through the
    # three branch points around the sampled maximum
    a_max, w_max = duffing_peak()
    assert 2.83 < a_max < 2.85
    k = int(np.argmax(amp))
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(np.column_stack([br.x / br.scale, br.p]),
                                                    axis=0), axis=1))]
    c = np.polyfit(s[k - 1:k + 2] - s[k], amp[k - 1:k + 2], 2)
    a_fit = c[2] - c[1] ** 2 / (4 * c[0])
    assert amp[k] <= a_max + 1e-9
    assert abs(a_fit - a_max) < 1e-4
    assert abs(br.p[k] - w_max) < 0.01
    assert br.p[k] < w_down  # the peak precedes the fold on the upper branch


# ------------------------------------------------ steps and stop reasons
def test_small_target_iter_shrinks_steps():
    opts = dict(ds=0.05, ds_min=1e-3, ds_max=0.2, max_steps=40)
    small = continuation(cubic, [-1.3], -1.0, 1.0,
                         options=ContinuationOptions(target_iter=1, **opts))
    large = continuation(cubic, [-1.3], -1.0, 1.0,
                         options=ContinuationOptions(target_iter=6, **opts))
    steps = small.ds[1:]
    assert np.all(np.diff(steps) <= 1e-15)  # never grows when the target is 1
    assert steps[-1] < 0.05 / 4
    assert large.ds[1:].max() == pytest.approx(0.2) and len(large.p) < len(small.p)


def test_step_too_small():
    def broken(x, p):  # the residual is undefined beyond p = 0.5
        r, j, rp = line(x, p)
        return (r * np.nan if p > 0.5 else r), j, rp
    br = continuation(broken, [0.0], 0.0, 1.0, options=ContinuationOptions(ds_min=1e-5))
    assert not br.success and br.stop_reason == STOP_STEP_TOO_SMALL, br.message
    assert 0.5 - 1e-3 < br.p[-1] <= 0.5


def test_max_steps():
    br = continuation(cubic, [-1.3], -1.0, 1.0, options=ContinuationOptions(max_steps=5))
    assert not br.success and br.stop_reason == STOP_MAX_STEPS
    assert br.x.shape == (6, 1) and br.tangent.shape == (6, 2) and len(br.data) == 6


def test_point_hook_data_and_step_hook():
    calls = []

    def hook(x, p):
        calls.append(p)
        return 0.5

    br = continuation(line, [0.0], 0.0, 1.0, options=ContinuationOptions(ds=0.01, ds_min=1e-4),
                      point_hook=lambda x, p: {"p2": p * p, "x": float(x[0])}, step_hook=hook)
    assert br.success and br.p[-1] == 1.0
    assert len(br.data) == len(br.p)
    np.testing.assert_allclose([d["p2"] for d in br.data], br.p ** 2, rtol=1e-14)
    np.testing.assert_allclose([d["x"] for d in br.data], br.p, atol=1e-12)
    # the hook halves ds = 0.01 at the start; then line is linear, nit = 1 every
    # step, so the step law gives sqrt(4/1) = 2 (grow) times the hook's 0.5
    np.testing.assert_allclose(br.ds[1:-1], 0.005, rtol=1e-12)
    assert len(calls) == len(br.p)  # called at every point
    with pytest.raises(ValueError, match="step_hook"):
        continuation(line, [0.0], 0.0, 1.0, step_hook=lambda x, p: 1.5)
    with pytest.raises(ValueError, match="point_hook"):
        continuation(line, [0.0], 0.0, 1.0, point_hook=lambda x, p: 3.0)


def test_explicit_scale_gives_same_branch():
    br = continuation(duffing, duffing_linear_guess(0.5), 0.5, 2.0,
                      options=ContinuationOptions(scale=[1.0, 2.0], ds_max=0.05))
    (w_up, _), (w_down, _) = duffing_folds()
    assert br.success and np.allclose(br.scale, [1.0, 2.0])
    np.testing.assert_allclose([f.p for f in br.folds], [w_down, w_up], atol=1e-8)


def test_fixed_parameter_solve():
    res = fixed_parameter_solve(cubic, [2.0], 1.0)
    assert res.success and abs(res.x[0] - PLASTIC) < 1e-10  # tol 1e-10 on R, R_x ~ 4.3
    assert res.njev == res.nit  # Newton: one Jacobian per iteration


def test_initial_failure_is_reported():
    br = continuation(lambda x, p: (x ** 2 + 1.0, np.diag(2 * x), np.zeros(1)), [1.0], 0.0, 1.0)
    assert not br.success and br.x.shape == (0, 1) and "did not converge" in br.message


@pytest.mark.parametrize("kwargs, name", [
    (dict(ds=1.0, ds_max=0.5), "ds_max"), (dict(ds_min=0.0), "ds_min"),
    (dict(ds=-0.1), "ds"), (dict(ds_min=0.1, ds=0.01), "ds_min"),
    (dict(max_steps=0), "max_steps"), (dict(target_iter=0), "target_iter"),
    (dict(grow=0.5), "grow"), (dict(shrink=1.0), "shrink"), (dict(shrink=0.0), "shrink"),
    (dict(tol=-1e-3), "tol"), (dict(max_corrector_iter=0), "max_corrector_iter"),
    (dict(scale=[1.0, -1.0]), "scale"), (dict(scale="manual"), "scale"),
    (dict(direction=2), "direction"), (dict(direction=True), "direction"),
    (dict(locate_folds=1), "locate_folds"), (dict(fold_tol=0.0), "fold_tol")])
def test_bad_options(kwargs, name):
    value = next(iter(kwargs.values()))
    with pytest.raises(ValueError, match=name) as info:
        ContinuationOptions(**kwargs)
    assert repr(value) in str(info.value)


def test_bad_arguments():
    with pytest.raises(ValueError, match="p_end"):
        continuation(cubic, [-1.3], 1.0, 1.0)
    with pytest.raises(ValueError, match="direction"):
        continuation(cubic, [-1.3], -1.0, 1.0, options=ContinuationOptions(direction=-1))
    with pytest.raises(ValueError, match="x0"):
        continuation(cubic, [np.nan], -1.0, 1.0)
    with pytest.raises(ValueError, match="scale"):
        continuation(duffing, [0.1, 0.0], 0.5, 2.0, options=ContinuationOptions(scale=[1, 2, 3]))
    with pytest.raises(ValueError, match="dR/dp"):
        continuation(lambda x, p: (x - p, np.eye(1), np.ones(2)), [0.0], 0.0, 1.0)
    with pytest.raises(ValueError, match=r"\(R, dR/dx, dR/dp\)"):
        continuation(lambda x, p: x - p, [0.0], 0.0, 1.0)


def corner(x, p):
    """R = p - g(x), g(x) = x (x < 0), -3x (x >= 0): a branch that turns by 117 degrees at
    the origin, the fold of a piecewise-linear residual (the AFT of a dead zone)."""
    g, dg = (x[0], 1.0) if x[0] < 0 else (-3.0 * x[0], -3.0)
    return np.array([p - g]), np.array([[-dg]]), np.ones(1)


def test_corner_turning_more_than_90_degrees_is_crossed():
    from hbgear.continuation import STOP_LEFT_RANGE
    opts = ContinuationOptions(ds=0.05, ds_max=0.1, ds_min=1e-8)
    br = continuation(corner, [-1.0], -1.0, 1.0, options=opts)
    assert br.success and br.stop_reason == STOP_LEFT_RANGE, br.message
    # every point is on the branch, and the outgoing leg was followed (x > 0, p = -3x)
    g = np.where(br.x[:, 0] < 0, br.x[:, 0], -3.0 * br.x[:, 0])
    assert np.max(np.abs(br.p - g)) < 1e-10
    assert br.x[-1, 0] > 0.3 and br.p[-1] < -1.0
    kinds = [sp.kind for sp in br.special_points]
    assert "corner" in kinds
    fold = [sp for sp in br.special_points if sp.kind == "fold"]
    assert len(fold) == 1 and fold[0].data["corner"] and abs(fold[0].p) < 1e-6
    cos = [sp.data["cos_turn"] for sp in br.special_points if sp.kind == "corner"][0]
    assert cos == pytest.approx((1 - 3) / (np.sqrt(2) * np.sqrt(10)), abs=1e-6)
    # without the corner step the steps pile up on the corner
    stuck = continuation(corner, [-1.0], -1.0, 1.0,
                         options=ContinuationOptions(ds=0.05, ds_max=0.1, ds_min=1e-8, corners=False))
    assert not stuck.success and stuck.stop_reason == STOP_STEP_TOO_SMALL
    assert abs(stuck.p[-1]) < 1e-6


def test_max_norm_stops_an_unbounded_branch():
    """x (p* - p) = 1: x grows without bound towards the asymptote p* = 1."""
    from hbgear.continuation import STOP_UNBOUNDED

    def pole(x, p):
        return np.array([x[0] * (1.0 - p) - 1.0]), np.array([[1.0 - p]]), np.array([-x[0]])
    opts = ContinuationOptions(ds=0.05, ds_max=0.1, max_norm=100.0, max_steps=5000)
    br = continuation(pole, [1.0], 0.0, 2.0, options=opts)
    assert not br.success and br.stop_reason == STOP_UNBOUNDED, br.message
    assert 100.0 < br.x[-1, 0] < 200.0 and 0.99 < br.p[-1] < 1.0
    fast = continuation(pole, [1.0], 0.0, 2.0, options=ContinuationOptions(
        ds=0.05, ds_max=0.1, max_norm=100.0, large_norm=3.0, max_steps=5000))
    assert fast.stop_reason == STOP_UNBOUNDED and fast.p.size < br.p.size / 3
    assert np.max(np.abs(fast.x[:, 0] * (1.0 - fast.p) - 1.0)) < 1e-8


def test_point_between_is_on_the_branch():
    from hbgear.continuation import point_between
    br = continuation(cubic, [-1.3], -1.0, 1.0, options=ContinuationOptions(ds=0.1, ds_max=0.2))
    for i in (0, len(br.p) // 2, len(br.p) - 2):
        x, p, t = point_between(cubic, br, i, 0.5)
        assert abs(x[0] ** 3 - x[0] - p) < 1e-9
        lo, hi = sorted((br.p[i], br.p[i + 1]))
        assert lo - 1e-3 <= p <= hi + 1e-3
        assert abs(np.linalg.norm(t) - 1) < 1e-12
    with pytest.raises(ValueError, match="fraction"):
        point_between(cubic, br, 0, 1.0)
    with pytest.raises(ValueError, match="index"):
        point_between(cubic, br, len(br.p) - 1, 0.5)


def test_angle_control_bounds_the_turn_per_step():
    """A step whose tangent turns by more than acos(MIN_TURN_COS) is redone shorter (with
    steps this long the cubic's folds turn the tangent by up to 77 degrees otherwise)."""
    br = continuation(cubic, [-1.5], -1.875, 1.875,
                      options=ContinuationOptions(ds=1.5, ds_max=1.5, ds_min=1e-6, corners=False))
    assert br.success and br.stop_reason == STOP_END_OF_RANGE and len(br.folds) == 2
    dots = np.einsum("ij,ij->i", br.tangent[1:], br.tangent[:-1])
    assert dots.min() >= 0.6                            # MIN_TURN_COS: 53 degrees at most
    assert np.all(np.diff(br.x[:, 0]) > 0)              # x runs one way along the S: no retrace
