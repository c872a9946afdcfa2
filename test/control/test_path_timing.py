"""control.path_timing: a geometric path (an untimed Path's poses) gets a schedule."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from vfo_avoid_ros.control.path_timing import (
    clean_points,
    PathTiming,
    robot_limits,
    rounded_curve,
    SpeedLimits,
    time_path,
    times_here,
)
from vfo_avoid_ros.control.references import SampledReference

# a TurtleBot-class robot: 33 mm wheels 160 mm apart, 6.6 rad/s at the wheels
LIMITS = robot_limits(0.15, 0.3, 0.3, 6.6, 0.033, 0.16)
RIM_MAX = 6.6 * 0.033   # the wheel limit itself [m/s]


def motion(x, y, theta=None, limits=LIMITS, n=4001):
    """Return the SampledReference of the timed path and its samples at n instants."""
    theta = np.zeros(len(x)) if theta is None else theta
    timed = time_path(x, y, theta, limits)
    ref = SampledReference(timed.t, timed.x, timed.y, timed.theta)
    rows = [ref.sample(float(t)) for t in np.linspace(0.0, ref.duration, n)]
    return timed, ref, rows


def speeds(rows) -> np.ndarray:
    return np.array([math.hypot(r.dx, r.dy) for r in rows])


def rims(rows) -> np.ndarray:
    """Return the faster wheel's rim speed |u_2d| + |u_1d| b / 2."""
    return np.array([abs(r.u2d) + abs(r.u1d) * 0.08 for r in rows])


def polyline_distance(px, py, x, y) -> np.ndarray:
    """Return the distance of each point (px, py) to the polyline through (x, y)."""
    a = np.column_stack([x[:-1], y[:-1]])
    d = np.column_stack([np.diff(x), np.diff(y)])
    p = np.column_stack([px, py])[:, None, :]
    u = np.clip(np.sum((p - a) * d, axis=2) / np.sum(d * d, axis=1), 0.0, 1.0)
    return np.min(np.linalg.norm(p - (a + u[..., None] * d), axis=2), axis=1)


def test_auto_times_here_only_when_the_stamps_do_not_increase_strictly():
    assert not times_here(PathTiming.AUTO, np.array([1, 2, 3]))
    assert times_here(PathTiming.AUTO, np.array([5, 5, 5]))
    assert times_here(PathTiming.AUTO, np.array([0, 0, 0]))
    assert times_here(PathTiming.AUTO, np.array([1, 2, 2]))
    assert times_here(PathTiming.SPEED, np.array([1, 2, 3]))
    assert not times_here(PathTiming.STAMPS, np.array([0, 0, 0]))


def test_a_line_accelerates_cruises_at_path_speed_and_stops_at_its_end():
    timed, ref, rows = motion([0.0, 2.0], [0.0, 0.0])
    v = speeds(rows)
    assert v.max() == pytest.approx(0.15, rel=1e-3)
    assert v[0] < 1e-9 and ref.sample(ref.duration).dx == 0.0
    # 2 m at 0.15 m/s, 0.5 s to reach it at 0.3 m/s^2 (twice), the 0.25 s smoothing window
    # (the end of the acceleration falls between two 5 mm grid points: a little slower)
    assert ref.duration == pytest.approx(2.0 / 0.15 + 0.5 + 0.25, abs=2e-3)
    assert (timed.x[0], timed.x[-1]) == (0.0, pytest.approx(2.0, abs=1e-9))
    assert np.all(timed.theta == 0.0) and timed.sigma == 1.0
    acc = np.array([math.hypot(r.ddx, r.ddy) for r in rows])
    assert acc.max() <= 0.3 * 1.01


def test_a_90_degree_corner_is_rounded_within_the_tolerance_and_taken_slowly():
    x, y = np.array([0.0, 1.0, 1.0]), np.array([0.0, 0.0, 1.0])
    timed, ref, rows = motion(x, y)
    corner = np.hypot(timed.x - 1.0, timed.y)
    assert corner.min() == pytest.approx(0.05, abs=2e-3)       # CORNER_TOLERANCE
    assert polyline_distance(timed.x, timed.y, x, y).max() <= 0.05 + 1e-9
    v = speeds(rows)
    near = np.array([math.hypot(r.x - 1.0, r.y) < 0.2 for r in rows])
    assert v[near].min() < 0.11        # the wheels cap the speed in the arc of radius 0.12 m
    assert rims(rows).max() <= RIM_MAX
    assert timed.theta[0] == 0.0 and timed.theta[-1] == pytest.approx(math.pi / 2)
    assert {r.sigma for r in rows} == {1.0}


def test_a_spiral_slows_where_it_curves_most_and_keeps_the_wheels_in_their_limit():
    a = np.linspace(0.0, 6.0 * math.pi, 400)
    r = 0.1 + 0.05 * a
    timed, ref, rows = motion(r * np.cos(a), r * np.sin(a))
    v = speeds(rows)
    assert rims(rows).max() <= LIMITS.wheel_speed * 1.01     # the share, to spline ripple
    assert v.max() == pytest.approx(0.15, rel=1e-3)          # the outer turns: cruise
    # inside r = 0.15 m the curvature is above 6.9 /m: the wheels cap the speed at
    # 0.8 omega_max r_w / (1 + kappa b / 2) < 0.113 m/s
    inner = np.array([math.hypot(rw.x, rw.y) < 0.15 for rw in rows])
    assert v[inner].max() < 0.113 * 1.01
    assert {rw.sigma for rw in rows} == {1.0}
    # the orientation at rest at the start is the path's tangent, not a rounding's
    assert ref.sample(-1.0).theta == pytest.approx(math.atan2(r[1] * math.sin(a[1]),
                                                              r[1] * math.cos(a[1]) - 0.1),
                                                   abs=0.05)


def test_a_path_that_reverses_is_refused_naming_the_cusp():
    with pytest.raises(ValueError, match='turns back at pose 2 .*cusp'):
        time_path([0.0, 0.5, 1.0, 0.4], [0.0, 0.0, 0.0, 0.01], np.zeros(4), LIMITS)


def test_repeated_points_are_removed_and_one_point_is_refused():
    x, y, th = clean_points([0.0, 0.0, 1.0, 1.0, 2.0], [0.0, 0.0, 0.0, 1e-9, 0.0],
                            [0.0] * 5)
    np.testing.assert_array_equal(x, [0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match='fewer than 2'):
        time_path([1.0, 1.0], [2.0, 2.0], [0.0, 0.0], LIMITS)


def test_poses_facing_against_the_motion_make_it_a_backward_drive():
    timed, ref, rows = motion([0.0, 1.0], [0.0, 0.0], theta=np.array([math.pi, math.pi]))
    assert timed.sigma == -1.0 and {r.sigma for r in rows} == {-1.0}
    assert timed.theta[5] == pytest.approx(math.pi)
    assert rows[len(rows) // 2].u2d < 0.0


def test_speed_limits_refuse_non_positive_values():
    with pytest.raises(ValueError, match='accel'):
        SpeedLimits(0.1, 0.0, 0.1, 0.1, 0.1)


def test_the_curve_is_g1_with_pieces_of_constant_curvature():
    curve = rounded_curve(np.array([0.0, 1.0, 1.0, 2.0]), np.array([0.0, 0.0, 1.0, 1.0]))
    ends = curve.s0[1:]
    before = np.array(curve.at(ends - 1e-9))
    after = np.array(curve.at(ends + 1e-9))
    np.testing.assert_allclose(before, after, atol=1e-7)   # position and tangent continue
    assert curve.total < 3.0


points = st.lists(st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)), min_size=2,
                  max_size=8)


@settings(max_examples=40, deadline=None)
@given(points, st.floats(0.05, 0.5), st.floats(0.1, 1.0))
def test_any_forward_path_is_timed_within_the_limits(pts, speed, accel):
    x, y = (np.array(c) for c in zip(*pts, strict=True))
    limits = robot_limits(speed, accel, 0.3, 6.6, 0.033, 0.16)
    try:
        timed = time_path(x, y, np.zeros(len(x)), limits)
    except ValueError as err:   # one point, or a cusp: refused, saying why
        assert 'fewer than 2' in str(err) or 'cusp' in str(err)
        return
    assert np.all(np.diff(timed.t) > 0.0) and timed.t[0] == 0.0
    steps = np.hypot(np.diff(timed.x), np.diff(timed.y)) / np.diff(timed.t)
    assert steps.max() <= speed * (1.0 + 1e-6)
    assert steps[0] < 1e-3 * speed and steps[-1] < 1e-3 * speed     # at rest at both ends
    cx, cy, _ = clean_points(x, y, np.zeros(len(x)))
    assert polyline_distance(timed.x, timed.y, cx, cy).max() <= 0.05 + 1e-9
    assert math.hypot(timed.x[0] - cx[0], timed.y[0] - cy[0]) < 1e-9
    assert math.hypot(timed.x[-1] - cx[-1], timed.y[-1] - cy[-1]) < 1e-9
    ref = SampledReference(timed.t, timed.x, timed.y, timed.theta)
    rows = [ref.sample(float(t)) for t in np.linspace(0.0, ref.duration, 1001)]
    assert speeds(rows).max() <= speed * 1.05            # the spline between samples
    assert rims(rows).max() <= RIM_MAX
    assert {r.sigma for r in rows} == {1.0}


def test_the_lateral_acceleration_caps_the_speed_in_curves_when_the_wheels_do_not():
    a = np.linspace(0.0, 6.0 * math.pi, 400)
    r = 0.1 + 0.05 * a
    fast_wheels = robot_limits(0.5, 0.3, 0.1, 1000.0, 0.033, 0.16)
    _, _, rows = motion(r * np.cos(a), r * np.sin(a), limits=fast_wheels)
    lateral = np.array([abs(rw.u1d * rw.u2d) for rw in rows])   # v^2 |kappa|
    assert 0.09 < lateral.max() <= 0.1 * 1.05


def test_a_path_of_a_few_millimetres_is_timed_from_rest_to_rest():
    """Found by hypothesis: 3.9 mm made a grid of one interval, at rest at both ends."""
    limits = robot_limits(0.5, 1.0, 0.3, 6.6, 0.033, 0.16)
    timed = time_path([0.0, 0.0], [0.0, 0.0039], [0.0, 0.0], limits)
    assert np.isfinite(timed.t).all() and 0.0 < timed.t[-1] < 1.0
    assert (timed.y[0], timed.y[-1]) == (pytest.approx(0.0, abs=1e-12), pytest.approx(0.0039))
