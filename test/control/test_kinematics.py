"""Exact unicycle integration of eq. (1), the wheel maps of eq. (37), angle wrapping."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import pytest
from vfo_avoid_ros.control.angles import wrap as wrap_angle
from vfo_avoid_ros.control.kinematics import arc_step, integrate_unicycle, sinc
from vfo_avoid_ros.control.wheels import unicycle_to_wheels, wheels_to_unicycle

speeds = st.floats(-20.0, 20.0)
rates = st.floats(-20.0, 20.0)
angles = st.floats(-10.0, 10.0)
coords = st.floats(-5.0, 5.0)
steps = st.floats(0.0, 2.0)


def rk4(x, y, theta, u1, u2, dt, n=2000):
    """Integrate eq. (1) by classical RK4, the reference."""
    def f(s):
        return (u2 * math.cos(s[2]), u2 * math.sin(s[2]), u1)
    s = (x, y, theta)
    h = dt / n
    for _ in range(n):
        k1 = f(s)
        k2 = f(tuple(a + 0.5 * h * b for a, b in zip(s, k1, strict=True)))
        k3 = f(tuple(a + 0.5 * h * b for a, b in zip(s, k2, strict=True)))
        k4 = f(tuple(a + h * b for a, b in zip(s, k3, strict=True)))
        s = tuple(a + h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4)
                  for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4, strict=True))
    return s


@settings(max_examples=15, deadline=None)
@given(coords, coords, angles, rates, speeds, steps)
def test_matches_rk4(x, y, theta, u1, u2, dt):
    exact = integrate_unicycle(x, y, theta, u1, u2, dt)
    ref = rk4(x, y, theta, u1, u2, dt)
    assert exact == pytest.approx(ref, abs=1e-8)


@given(coords, coords, angles, rates, speeds, steps)
def test_two_half_steps_equal_one_step(x, y, theta, u1, u2, dt):
    half = integrate_unicycle(x, y, theta, u1, u2, 0.5 * dt)
    two = integrate_unicycle(*half, u1, u2, 0.5 * dt)
    one = integrate_unicycle(x, y, theta, u1, u2, dt)
    assert two == pytest.approx(one, abs=1e-9)


@given(coords, coords, angles, rates, steps)
def test_pure_rotation_keeps_position(x, y, theta, u1, dt):
    x1, y1, th1 = integrate_unicycle(x, y, theta, u1, 0.0, dt)
    assert (x1, y1) == (x, y)
    assert th1 == pytest.approx(theta + u1 * dt)


@given(coords, coords, angles, speeds, steps)
def test_straight_line(x, y, theta, u2, dt):
    x1, y1, th1 = integrate_unicycle(x, y, theta, 0.0, u2, dt)
    assert th1 == theta
    assert x1 == pytest.approx(x + u2 * dt * math.cos(theta), abs=1e-12)
    assert y1 == pytest.approx(y + u2 * dt * math.sin(theta), abs=1e-12)


def test_quarter_circle():
    # radius u2/u1 = 0.5 m, a quarter turn from the origin heading +x
    x, y, th = integrate_unicycle(0.0, 0.0, 0.0, 1.0, 0.5, math.pi / 2)
    assert (x, y, th) == pytest.approx((0.5, 0.5, math.pi / 2), abs=1e-12)


def test_full_circle_returns_to_start():
    x, y, th = integrate_unicycle(1.0, 2.0, 0.3, 2.0, 0.7, math.pi)
    assert (x, y) == pytest.approx((1.0, 2.0), abs=1e-12)
    assert th == pytest.approx(0.3 + 2 * math.pi)


@pytest.mark.parametrize('h0', [1e-3, -1e-3])
def test_sinc_continuous_at_series_limit(h0):
    below, above = sinc(h0 * (1 - 1e-9)), sinc(h0 * (1 + 1e-9))
    assert abs(below - above) < 1e-14
    assert sinc(0.0) == 1.0
    assert sinc(0.3) == pytest.approx(math.sin(0.3) / 0.3, rel=1e-15)


@given(st.floats(-1e-3, 1e-3))
def test_small_turn_series_accurate(h):
    exact = math.sin(h) / h if h else 1.0
    assert sinc(h) == pytest.approx(exact, rel=1e-15, abs=1e-16)


def test_arc_step_is_integrate_with_increments():
    assert arc_step(0.1, 0.2, 0.3, 0.05, 0.4) == pytest.approx(
        integrate_unicycle(0.1, 0.2, 0.3, 0.4 / 0.5, 0.05 / 0.5, 0.5), abs=1e-15)


@given(st.floats(-1e4, 1e4))
def test_wrap_angle_range_and_equivalence(a):
    w = wrap_angle(a)
    assert -math.pi < w <= math.pi
    assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-9)


def test_wrap_angle_edges():
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(0.0) == 0.0
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(-7.0) == pytest.approx(-7.0 + 2 * math.pi)


@given(rates, speeds, st.floats(0.01, 0.2), st.floats(0.02, 0.5))
def test_wheel_maps_are_inverse(u1, u2, r, b):
    w_r, w_l = unicycle_to_wheels(u1, u2, r, b)
    assert wheels_to_unicycle(w_r, w_l, r, b) == pytest.approx((u1, u2), abs=1e-9)


def test_wheel_map_values():
    # eq. (37) with r = 0.026 m, b = 0.066 m
    assert wheels_to_unicycle(10.0, 10.0, 0.026, 0.066) == pytest.approx((0.0, 0.26))
    assert wheels_to_unicycle(10.0, -10.0, 0.026, 0.066) == pytest.approx(
        (0.52 / 0.066, 0.0))
    assert unicycle_to_wheels(1.0, 0.1, 0.026, 0.066) == pytest.approx(
        ((0.1 + 0.033) / 0.026, (0.1 - 0.033) / 0.026))
