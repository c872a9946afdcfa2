"""APF of eq. (2-5, 10): limits, smoothness, gradient and Hessian against differences."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from vfo_avoid_ros.control.apf import (
    apf_terms,
    barrier,
    Obstacles,
    potential_derivatives,
    TREE_MIN,
)
from vfo_avoid_ros.control.zones import in_d


def one(x=0.0, y=0.0, r=0.1, R=0.3):
    return Obstacles.from_array(np.array([[x, y, r, R]]))


def test_barrier_limits():
    r, R = 1.0, 2.0
    assert barrier(np.array(1.0), r, R) == pytest.approx(1.0)
    assert barrier(np.array(2.0 - 1e-9), r, R) == pytest.approx(0.0, abs=1e-12)
    assert barrier(np.array(2.5), r, R) == 0.0
    assert math.isnan(float(barrier(np.array(0.5), r, R)))
    inside = np.linspace(1.0, 2.0, 50, endpoint=False)
    assert np.all(np.diff(barrier(inside, r, R)) < 0.0)


def test_potential_limits_and_smoothness_at_R():
    r, R = 1.0, 2.0
    V, dV, ddV = potential_derivatives(np.array([1.0 + 1e-6, 2.0 - 1e-3]), r, R)
    assert V[0] > 1e5                      # V -> +inf as l -> r+
    assert V[1] < 1e-100 and abs(dV[1]) < 1e-90 and abs(ddV[1]) < 1e-80  # smooth at R
    dist = np.linspace(1.001, 1.999, 400)
    V, dV, _ = potential_derivatives(dist, r, R)
    assert np.all(V >= 0.0) and np.all(dV <= 0.0) and np.all(dV[:-40] < 0.0)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.02, 0.98), st.floats(-math.pi, math.pi),
       st.floats(0.05, 1.0), st.floats(0.05, 2.0))
def test_gradient_and_hessian_match_differences(frac, angle, r, width):
    R = r + width
    dist = r + frac * width
    obs = one(0.3, -0.2, r, R)
    x, y = 0.3 + dist * math.cos(angle), -0.2 + dist * math.sin(angle)
    terms = apf_terms(x, y, obs)
    h = 1e-6 * width

    def V(px, py):
        d = math.hypot(px - 0.3, py + 0.2)
        return float(potential_derivatives(np.array(d), r, R)[0]) if d < R else 0.0

    def w(px, py):
        t = apf_terms(px, py, obs)
        return np.array([t.wx, t.wy])

    grad = np.array([(V(x + h, y) - V(x - h, y)) / (2 * h), (V(x, y + h) - V(x, y - h)) / (2 * h)])
    scale = 1.0 + np.abs(grad).max()
    assert np.allclose([terms.wx, terms.wy], grad, rtol=1e-4, atol=1e-5 * scale)
    jac = np.column_stack([(w(x + h, y) - w(x - h, y)) / (2 * h),
                           (w(x, y + h) - w(x, y - h)) / (2 * h)])
    hess = np.array([[terms.hxx, terms.hxy], [terms.hxy, terms.hyy]])
    hscale = 1.0 + np.abs(jac).max()
    assert np.allclose(hess, jac, rtol=1e-4, atol=1e-5 * hscale)


@settings(max_examples=100, deadline=None)
@given(st.floats(-3, 3), st.floats(-3, 3))
def test_w_zero_outside_every_D(x, y):
    obs = Obstacles.from_array(np.array([[0.0, 0.0, 0.1, 0.3], [1.0, 1.0, 0.2, 0.5]]))
    terms = apf_terms(x, y, obs)
    dist = obs.distances(x, y)
    if np.all(dist >= obs.R):
        assert (terms.wx, terms.wy) == (0.0, 0.0) and not terms.in_gamma
    elif np.any(dist <= obs.r):
        assert terms.in_delta
    else:
        assert terms.in_gamma and terms.potential >= 0.0
        # w points towards the obstacle centre (V decreases outwards), E = e - w repels.
        i = terms.active[0].index
        toward = np.array([obs.x[i] - x, obs.y[i] - y])
        assert np.dot(toward, [terms.wx, terms.wy]) >= 0.0


def test_vectorised_sum_equals_single_obstacle_terms():
    rows = np.array([[0.0, 0.0, 0.1, 0.3], [2.0, 0.0, 0.1, 0.3], [0.0, 2.0, 0.2, 0.4]])
    many = Obstacles.from_array(rows)
    x, y = 0.15, 0.1
    single = apf_terms(x, y, Obstacles.from_array(rows[:1]))
    combined = apf_terms(x, y, many)
    assert combined.wx == pytest.approx(single.wx) and combined.hxy == pytest.approx(single.hxy)
    assert [c.index for c in combined.active] == [0]


@pytest.mark.parametrize('row', [[0, 0, 0.0, 0.3], [0, 0, 0.3, 0.3], [0, 0, 0.2, 0.1],
                                 [0, float('nan'), 0.1, 0.3]])
def test_invalid_obstacles_rejected(row):
    with pytest.raises(ValueError):
        Obstacles.from_array(np.array([row], dtype=float))


def test_rim_of_delta_in_double_precision_counts_as_delta():
    """(l - r) / (l - R) can underflow to 0 (found by the fuzzer): no division by zero."""
    obs = Obstacles.from_array(np.array([[0.0, 0.0, 1.0, 1e308]]))
    terms = apf_terms(math.nextafter(1.0, 2.0), 0.0, obs)
    assert terms.in_delta


def test_outer_rim_in_double_precision_gives_zero_terms():
    """l^2 < R^2 while sqrt(l^2) rounds to R (found in review): w = 0, no division."""
    obs = Obstacles.from_array(np.array([[0.48, -0.3, 0.1, 0.3]]))
    terms = apf_terms(0.7799994000002, -0.2994000003999999, obs)
    assert (terms.wx, terms.wy) == (0.0, 0.0) and not terms.in_gamma and not terms.in_delta


def brute_force_near(obs, x, y):
    """Every obstacle tested, vectorised: the screening's answer before the short list."""
    dx, dy = x - obs.x, y - obs.y
    return np.flatnonzero(dx * dx + dy * dy < obs.R2).tolist()


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.one_of(st.integers(1, 40), st.integers(250, 700)),
       st.lists(st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0),
                          st.sampled_from([1e-4, 0.01, 0.05, 0.3, 3.0])),
                min_size=1, max_size=60))
def test_screening_short_list_finds_what_testing_every_obstacle_finds(seed, m, moves):
    """Obstacles.near along a walk (steps inside and beyond the short list's reach).

    Lists of more than TREE_MIN obstacles make their short lists from the k-d tree's
    ball; between the steps the list is refreshed now and then, as between two steps.
    """
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.01, 0.3, m)
    table = np.column_stack([rng.uniform(-2, 2, m), rng.uniform(-2, 2, m), r,
                             r + rng.uniform(1e-3, 0.5, m)])
    obs = Obstacles.from_array(table)
    assert (obs.R_ball is not None) == (m >= TREE_MIN)
    x, y = rng.uniform(-2, 2, 2)
    for ux, uy, size in moves:
        x, y = x + ux * size, y + uy * size
        assert [c.index for c in obs.near(x, y)] == brute_force_near(obs, x, y)
        if rng.random() < 0.5:
            obs.refresh(x, y)
        # and on the rim of D of one obstacle, where rounding decides
        i, angle = int(rng.integers(m)), rng.uniform(0, 2 * math.pi)
        rim = math.nextafter(obs.R[i], 0.0)
        rx, ry = obs.x[i] + rim * math.cos(angle), obs.y[i] + rim * math.sin(angle)
        assert [c.index for c in obs.near(rx, ry)] == brute_force_near(obs, rx, ry)


def test_screening_answers_stay_exact_for_huge_and_non_finite_values():
    obs = Obstacles.from_array(np.array([[0.0, 0.0, 0.1, 1e200], [5.0, 5.0, 0.1, 0.3]]))
    assert [c.index for c in obs.near(1e150, 0.0)] == [0]
    assert [c.index for c in obs.near(5.1, 5.0)] == [0, 1]
    assert obs.near(float('nan'), 0.0) == () and obs.near(float('inf'), 0.0) == ()
    assert [c.index for c in obs.near(5.1, 5.0)] == [0, 1]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(TREE_MIN, 3 * TREE_MIN),
       st.sampled_from([0.0, 0.05, 0.5]))
def test_in_any_d_answers_as_testing_every_obstacle(seed, m, margin):
    """The k-d tree's ball never leaves out an obstacle: points near and on the rims."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.005, 0.05, m)
    R = r + rng.uniform(1e-3, 0.05, m)
    R[: m // 20] += rng.uniform(0.2, 1.0, m // 20)      # a few wide zones among small ones
    table = np.column_stack([rng.uniform(-1, 1, m), rng.uniform(-1, 1, m), r, R])
    obs = Obstacles.from_array(table)
    points = list(rng.uniform(-1.5, 1.5, (30, 2)))
    for i in rng.integers(m, size=30):                 # just inside and on the rims
        angle, rim = rng.uniform(0, 2 * math.pi), obs.R[i] + margin
        for d in (math.nextafter(rim, 0.0), rim, math.nextafter(rim, math.inf)):
            points.append((obs.x[i] + d * math.cos(angle), obs.y[i] + d * math.sin(angle)))
    for x, y in points:
        every = bool(in_d(np.hypot(x - obs.x, y - obs.y), obs.R, margin).any())
        assert obs.in_any_d(x, y, margin) == every


def test_in_any_d_tests_every_obstacle_beyond_the_tree_range():
    small = np.column_stack([np.linspace(0, 1, TREE_MIN), np.zeros(TREE_MIN),
                             np.full(TREE_MIN, 0.01), np.full(TREE_MIN, 0.02)])
    obs = Obstacles.from_array(small)
    assert obs.around(0.5, 0.0, 0.0) is not None
    assert obs.around(float('nan'), 0.0, 0.0) is None and not obs.in_any_d(math.nan, 0.0)
    assert obs.around(1e7, 0.0, 0.0) is None and not obs.in_any_d(1e7, 0.0)
    huge = Obstacles.from_array(np.vstack([small, [[0.0, 0.0, 1.0, 1e200]]]))
    assert huge.R_ball is None and huge.in_any_d(1e150, 0.0)
