"""The VFO law (eq. 8-12), Atan2c, the wheel scaling (eq. 37-39) and reference freezing."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
from law_rig import closed_loop, Ramp
import numpy as np
import pytest
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.angles import atan2c, wrap
from vfo_avoid_ros.control.apf import ZERO_TERMS
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.freeze import ReferenceSchedule
from vfo_avoid_ros.control.reference_types import ReferenceSample
from vfo_avoid_ros.control.state_row import FIELD_INDEX
from vfo_avoid_ros.control.stop_reason import StopReason
from vfo_avoid_ros.control.vfo import vfo_law
from vfo_avoid_ros.control.wheels import clamp, scale_wheels, unicycle_to_wheels


@settings(max_examples=300, deadline=None)
@given(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(0.1, 100.0))
def test_scaling_limits_and_keeps_curvature(wR, wL, wmax):
    cR, cL, s = scale_wheels(wR, wL, wmax)
    assert abs(cR) <= wmax and abs(cL) <= wmax
    assert s >= 1.0
    assert cR * s == pytest.approx(wR) and cL * s == pytest.approx(wL)
    if max(abs(wR), abs(wL)) <= wmax:
        assert s == 1.0 and (cR, cL) == (wR, wL)


@given(st.floats(allow_nan=True, allow_infinity=True), st.floats(0.0, 1e3))
def test_clamp_is_min_of_max_bit_for_bit(value, limit):
    expected = min(max(value, -limit), limit)
    got = clamp(value, limit)
    assert repr(got) == repr(expected)   # NaN stays NaN, -0.0 stays -0.0


def _scaled_by_max(wR, wL, wmax):
    """Eq. (38-39) as first written: s = max(1, |wR| / wmax, |wL| / wmax)."""
    if abs(wR) <= wmax and abs(wL) <= wmax:
        return wR, wL, 1.0
    s = max(1.0, abs(wR) / wmax, abs(wL) / wmax)
    if s == 1.0:
        return wR, wL, s
    return min(max(wR / s, -wmax), wmax), min(max(wL / s, -wmax), wmax), s


@settings(max_examples=500, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True),
       st.floats(allow_nan=True, allow_infinity=True), st.floats(1e-3, 1e3))
def test_scaling_is_the_max_formula_bit_for_bit(wR, wL, wmax):
    assert repr(scale_wheels(wR, wL, wmax)) == repr(_scaled_by_max(wR, wL, wmax))


def test_wheels_eq37():
    wR, wL = unicycle_to_wheels(1.0, 0.2, 0.05, 0.3)
    assert wR == pytest.approx((0.2 + 0.15) / 0.05) and wL == pytest.approx((0.2 - 0.15) / 0.05)


def test_atan2c_follows_many_turns_without_jumps():
    phi = np.linspace(0.0, 40 * math.pi, 20001)
    out, prev = [], None
    for a in phi:
        prev = atan2c(math.sin(a), math.cos(a), prev)
        out.append(prev)
    out = np.array(out)
    assert np.max(np.abs(np.diff(out))) < 0.01
    assert np.allclose(out, phi, atol=1e-9)


@given(st.floats(-100, 100))
def test_wrap_range(a):
    w = wrap(a)
    assert -math.pi < w <= math.pi and math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)


def test_remark_4_2_keeps_theta_a_when_h_vanishes():
    ref = ReferenceSample(1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    out = vfo_law(1.0, 1.0, 0.3, ref, ZERO_TERMS, 2.0, 1.0, theta_a_prev=2.5)
    assert out.theta_a == 2.5 and out.dtheta_a == 0.0 and out.u2 == 0.0


def test_backward_reference_points_theta_a_backwards():
    ref = ReferenceSample(0.0, 0.0, -0.2, 0.0, 0.0, 0.0, 0.0, -1.0)  # moving -x, facing +x
    out = vfo_law(0.0, 0.0, 0.0, ref, ZERO_TERMS, 2.0, 1.0, None)
    assert out.theta_a == pytest.approx(0.0) and out.u2 == pytest.approx(-0.2)


def _simulate(controller, pose, steps, dt=1 / 200, sub=10):
    return closed_loop(controller, pose, steps, dt, sub)


def test_exact_dtheta_a_matches_finite_difference_along_a_run():
    c = VfoController(ControllerParams(omega_wheel_max=1e9, saddle_escape=False,
                                       freeze_mode='none'))  # no jumps of q_d
    c.set_reference(Ramp(0.15))
    c.set_obstacles(np.array([[0.6, 0.05, 0.1, 0.3]]))  # the robot passes through Gamma
    rows = _simulate(c, (-0.2, 0.2, 1.0), 6000, dt=1 / 1000, sub=4)
    theta_a, d = rows[:, FIELD_INDEX['theta_a']], rows[:, FIELD_INDEX['dtheta_a']]
    fd = np.gradient(theta_a, 1 / 1000)
    assert rows[:, FIELD_INDEX['in_gamma']].any()
    err = np.abs(fd[5:-5] - d[5:-5])
    assert np.max(err) < 0.05 * (1 + np.max(np.abs(d)))
    assert np.median(err) < 1e-3


def test_e_a_decays_as_exp_minus_k1_t():
    c = VfoController(ControllerParams(k1=2.0, omega_wheel_max=1e9))
    c.set_reference(Ramp(0.1))
    rows = _simulate(c, (0.0, -0.3, 2.0), 200)
    e_a = rows[:, FIELD_INDEX['e_a']]
    t = np.arange(200) / 200
    assert np.allclose(e_a, e_a[0] * np.exp(-2.0 * t), atol=0.01 * abs(e_a[0]))


def test_schedule_modes():
    for mode, expect_after in (('none', 0.1 * 3.0), ('jump', 0.1 * 3.0), ('resume', 0.1 * 2.0)):
        sched = ReferenceSchedule(Ramp(0.1), 0.0, mode)
        sched(0.0, False)
        held = sched(1.0, True)
        during = sched(2.0, True)
        after = sched(3.0, False)
        if mode == 'none':
            assert not held.frozen and during.sample.x == pytest.approx(0.2)
        else:
            assert held.frozen and during.frozen
            assert during.sample.x == pytest.approx(0.1) and during.sample.dx == 0.0
        assert not after.frozen
        assert after.sample.x == pytest.approx(expect_after)


def test_reached_time_is_where_the_schedule_is_on_the_reference_in_absolute_time():
    sched = ReferenceSchedule(Ramp(0.1), 100.0, 'resume')
    assert sched.reached_time == 100.0                    # before the first call: its start
    sched(101.0, False)
    assert sched.reached_time == pytest.approx(101.0)
    sched(102.0, True)                                     # held from 102 s on: paused
    sched(103.5, True)
    assert sched.reached_time == pytest.approx(102.0)     # the 1.5 s of pause not counted


def test_inside_delta_and_nan_pose_give_exact_zeros():
    c = VfoController(ControllerParams())
    c.set_reference(Ramp())
    c.set_obstacles(np.array([[0.0, 0.0, 0.1, 0.3]]))
    out = c.step(0.0, 0.05, 0.0, 0.0)
    assert (out.omega_R, out.omega_L) == (0.0, 0.0) and out.reason is StopReason.IN_DELTA
    assert out.row[FIELD_INDEX['in_delta']] == 1.0
    out = c.step(0.0, float('nan'), 0.0, 0.0)
    assert (out.omega_R, out.omega_L) == (0.0, 0.0) and out.stopped
    assert out.reason is StopReason.NON_FINITE_POSE


def test_no_reference_gives_zeros():
    out = VfoController(ControllerParams()).step(0.0, 0.0, 0.0, 0.0)
    assert (out.omega_R, out.omega_L) == (0.0, 0.0) and out.reason is StopReason.NO_REFERENCE


def test_saddle_point_is_left():
    """A robot behind the obstacle on the line to a frozen reference (Fig. 4) gets round."""
    params = ControllerParams(omega_wheel_max=1e9, freeze_mode='jump')
    c = VfoController(params)
    c.set_reference(Ramp(0.0 + 1e-9))       # a (nearly) still reference at the origin
    c.set_obstacles(np.array([[0.5, 0.0, 0.1, 0.3]]))
    rows = _simulate(c, (0.9, 0.0, math.pi), 200 * 40)
    assert c.saddle.events, 'the saddle point was not detected'
    e = np.hypot(rows[:, FIELD_INDEX['ex']], rows[:, FIELD_INDEX['ey']])
    assert e[-1] < 0.01
    dist = np.hypot(rows[:, 1] - 0.5, rows[:, 2])
    assert dist.min() > 0.1


@given(st.floats(-math.pi, math.pi), st.floats(0.5, 2.0))
def test_yaw_from_quaternion_ignores_the_norm(yaw, scale):
    from vfo_avoid_ros.control.angles import yaw_from_quaternion

    w, z = scale * math.cos(yaw / 2), scale * math.sin(yaw / 2)
    assert math.isclose(math.cos(yaw_from_quaternion(w, 0.0, 0.0, z)), math.cos(yaw),
                        abs_tol=1e-9)
    assert math.isclose(math.sin(yaw_from_quaternion(w, 0.0, 0.0, z)), math.sin(yaw),
                        abs_tol=1e-9)


def test_a_republished_reference_keeps_the_freeze_state():
    """Found in review: a new Path used to reset the pause (resume) and the hold (jump)."""
    c = VfoController(ControllerParams(freeze_mode='resume', omega_wheel_max=1e9))
    c.set_reference(Ramp(0.1), 0.0)
    sched = c.schedule
    sched(0.0, False)
    held = sched(1.0, True)
    sched(3.0, True)                      # paused for 2 s
    c.set_reference(Ramp(0.1), 0.0)       # the same Path again (rolling window, frame id)
    assert c.schedule is sched and sched(3.5, True).sample == held.sample
    after = sched(4.0, False)
    assert after.sample.x == pytest.approx(0.1 * (4.0 - 2.5))   # paused from 1 to 3.5 s
