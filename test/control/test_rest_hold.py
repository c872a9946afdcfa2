"""A robot at rest stays at rest (issue 23 item 3): control/rest.py and its use by the law."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.reference_types import ReferenceSample
from vfo_avoid_ros.control.references import Line
from vfo_avoid_ros.control.rest import at_rest, Rest, RestHold
from vfo_avoid_ros.control.state_row import FIELD_INDEX
from vfo_avoid_ros.control.stop_reason import Severity, StopReason
from vfo_avoid_ros.evaluation.metrics import turns_in_place
from vfo_avoid_ros.plant.simulator import simulate

ROBOT_SCENES = 'config/robot_scenes.yaml'
U1 = FIELD_INDEX['u1']


# -- the piece -------------------------------------------------------------------------
def test_hold_only_while_the_reference_rests():
    hold = RestHold(0.01, 0.1)
    assert hold.update(False, 0.0, 0.0) is Rest.RUN
    assert hold.update(True, 0.0, 0.0) is Rest.HOLD


def test_position_tolerance_with_hysteresis():
    hold = RestHold(0.01, 0.1)
    assert hold.update(True, 0.025, 0.0) is Rest.RUN      # far: the law
    assert hold.update(True, 0.012, 0.0) is Rest.ALIGN    # close: fine positioning
    assert hold.update(True, 0.009, 0.0) is Rest.HOLD     # in
    assert hold.update(True, 0.019, 0.0) is Rest.HOLD     # noise up to 2x keeps it
    assert hold.update(True, 0.021, 0.0) is Rest.RUN      # released beyond 2x
    assert hold.update(True, 0.015, 0.0) is Rest.ALIGN    # and in again only below 1x


def test_the_position_counts_as_inside_once_settled():
    hold = RestHold(0.01, 0.1, settle=0.2)
    assert hold.update(True, 0.005, 0.0, t=0.0) is Rest.ALIGN
    assert hold.update(True, 0.005, 0.0, t=0.1) is Rest.ALIGN
    assert hold.update(True, 0.012, 0.0, t=0.15) is Rest.ALIGN   # out: settling anew
    assert hold.update(True, 0.005, 0.0, t=0.3) is Rest.ALIGN
    assert hold.update(True, 0.005, 0.0, t=0.5) is Rest.HOLD


def test_a_point_beside_the_robot_is_left_to_the_law():
    """Fine positioning along the heading cannot reach a point 1.2 cm to the side."""
    hold = RestHold(0.005, 0.05, release=4.0)
    assert hold.update(True, 0.012, 0.0, e_across=0.002) is Rest.ALIGN   # ahead: along
    assert hold.update(True, 0.012, 0.0, e_across=0.0118) is Rest.RUN    # beside: the law
    assert hold.update(True, 0.008, 0.0, e_across=0.001) is Rest.RUN     # ... till inside
    assert hold.update(True, 0.004, 0.0, e_across=0.001) is Rest.HOLD
    assert hold.update(True, 0.012, 0.0, e_across=0.002) is Rest.HOLD    # hysteresis 4x


def test_heading_off_turns_on_the_spot_then_holds():
    hold = RestHold(0.01, 0.1)
    assert hold.update(True, 0.0, 0.5) is Rest.ALIGN
    assert hold.update(True, 0.0, 0.09) is Rest.HOLD
    assert hold.update(True, 0.0, -0.19) is Rest.HOLD     # hysteresis on the heading too
    assert hold.update(True, 0.0, 0.21) is Rest.ALIGN


def test_without_a_heading_tolerance_only_the_position_counts():
    hold = RestHold(0.005)
    assert hold.update(True, 0.008, math.pi) is Rest.RUN   # and no fine positioning
    assert hold.update(True, 0.004, math.pi) is Rest.HOLD


def test_a_reference_that_moves_releases_and_forgets():
    hold = RestHold(0.01, 0.1)
    assert hold.update(True, 0.0, 0.0) is Rest.HOLD
    assert hold.update(False, 0.0, 0.0) is Rest.RUN
    assert hold.update(True, 0.015, 0.0) is Rest.ALIGN    # not held: the 2x band is gone


@pytest.mark.parametrize('bad', [{'tolerance_xy': 0.0}, {'tolerance_yaw': -1.0},
                                 {'release': 0.5}])
def test_bad_tolerances_are_refused(bad):
    args = {'tolerance_xy': 0.01, 'tolerance_yaw': 0.1, 'release': 2.0} | bad
    with pytest.raises(ValueError):
        RestHold(**args)


def test_at_rest_means_no_velocity_and_no_acceleration():
    assert at_rest(ReferenceSample(1.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.3, 1))
    assert not at_rest(ReferenceSample(1.0, 2.0, 0.1, 0.0, 0.0, 0.0, 0.0, 1))
    assert not at_rest(ReferenceSample(1.0, 2.0, 0.0, 0.0, 0.0, 0.01, 0.0, 1))


def test_at_rest_is_a_stop_of_ok_severity():
    assert StopReason.AT_REST.severity is Severity.OK


# -- composed by the law ---------------------------------------------------------------
def _waiting_controller(**options) -> VfoController:
    """Return a controller whose Line reference starts at t = 10 s at the origin, heading 0."""
    c = VfoController(ControllerParams(**options))
    c.set_obstacles(np.zeros((0, 4)))
    c.set_reference(Line((0.0, 0.0), 0.0, 0.1, 5.0), start_time=10.0)
    return c


def _noisy_poses(n: int, noise_xy: float, noise_theta: float, seed: int = 3):
    rng = np.random.default_rng(seed)
    return [(0.02 * k, *(rng.normal(0.0, noise_xy, 2)), rng.normal(0.0, noise_theta))
            for k in range(n)]


def test_before_the_start_noise_gives_exact_zeros_with_the_rest_hold():
    c = _waiting_controller(rest_hold=True)
    outs = [c.step(t, x, y, th) for t, x, y, th in _noisy_poses(400, 0.002, 0.005)]
    first = next(k for k, o in enumerate(outs) if o.reason is StopReason.AT_REST)
    assert first < 50   # within 5 mm for goal_settle_time (0.2 s), as the noise soon is
    held = outs[first:]   # then it stays held: the noise stays within goal_release x 5 mm
    assert all(o.omega_R == 0.0 and o.omega_L == 0.0 for o in held)
    assert {o.reason for o in held} == {StopReason.AT_REST}


def test_before_the_start_the_paper_law_turns_on_noise():
    """The behaviour the rest hold removes: the law steers by the direction of the noise."""
    c = _waiting_controller()
    outs = [c.step(t, x, y, th) for t, x, y, th in _noisy_poses(400, 0.002, 0.005)]
    assert max(abs(o.row[U1]) for o in outs) > 1.0   # u1 [rad/s]
    assert all(o.reason is None for o in outs)


def test_leaving_the_tolerance_resumes_the_law():
    c = _waiting_controller(rest_hold=True, goal_tolerance_xy=0.01, goal_release=2.0,
                            goal_settle_time=0.0)
    assert c.step(0.0, 0.0, 0.0, 0.0).reason is StopReason.AT_REST
    assert c.step(0.02, 0.015, 0.0, 0.0).reason is StopReason.AT_REST   # within 2x
    out = c.step(0.04, 0.03, 0.0, 0.0)                                   # pushed 3 cm
    assert out.reason is None and out.omega_R != 0.0
    assert out.row[U1] != -2.0 * out.row[FIELD_INDEX['e_theta']]   # the law, not aligning


def test_within_position_but_heading_off_turns_to_the_reference_heading():
    c = _waiting_controller(rest_hold=True)
    out = c.step(0.0, 0.0, 0.0, 0.6)   # on the point, heading 0.6 rad off
    assert out.reason is None
    u1, u2 = out.row[U1], out.row[FIELD_INDEX['u2']]
    assert u2 == 0.0 and u1 == pytest.approx(-2.0 * 0.6)   # k1 (theta_d - theta)


def test_the_end_of_a_finite_reference_is_the_goal():
    c = VfoController(ControllerParams(rest_hold=True))
    c.set_obstacles(np.zeros((0, 4)))
    c.set_reference(Line((0.0, 0.0), 0.0, 0.1, 1.0))
    reasons = [c.step(2.0 + 0.02 * k, 0.1, 0.0, 0.0).reason for k in range(12)]
    assert reasons[:10] == [None] * 10   # settling: goal_settle_time 0.2 s
    assert reasons[-1] is StopReason.GOAL_REACHED


def test_a_centimetre_past_the_point_the_robot_backs_up_instead_of_turning_round():
    c = _waiting_controller(rest_hold=True)
    out = c.step(0.0, 0.01, 0.0, 0.0)   # 1 cm past the point, heading along the path
    u1, u2 = out.row[U1], out.row[FIELD_INDEX['u2']]
    assert u1 == 0.0 and u2 == pytest.approx(-0.01)   # kp (e . n): backwards


def test_beside_the_end_of_the_reference_the_robot_still_arrives():
    """Issue 23 item 7: at rest 1.2 cm beside the end, heading along it, the robot arrives.

    Fine positioning along the heading kept it there for good (u1 = k1 e_theta = 0, u2 =
    kp e . n = 0); the law turns to the point, drives to it, then turns back and holds.
    """
    c = VfoController(ControllerParams(rest_hold=True, goal_tolerance_xy=0.005,
                                       goal_tolerance_yaw=0.05, goal_release=4.0,
                                       goal_settle_time=0.2))
    c.set_obstacles(np.zeros((0, 4)))
    c.set_reference(Line((-0.1, 0.0), 0.0, 0.1, 1.0))   # ends at rest at the origin
    x, y, theta = 0.0, -0.012, 0.0
    dt = 0.02
    for k in range(1500):
        out = c.step(2.0 + dt * k, x, y, theta)
        v = (out.omega_R + out.omega_L) * c.params.wheel_radius / 2.0
        w = (out.omega_R - out.omega_L) * c.params.wheel_radius / c.params.wheel_base
        x, y, theta = x + v * dt * math.cos(theta), y + v * dt * math.sin(theta), theta + w * dt
    assert math.hypot(x, y) < 0.005 and abs(theta) < 0.05 * 4.0
    assert out.reason is StopReason.GOAL_REACHED


def test_waiting_on_the_diff_drive_plant_turns_no_more_than_noise():
    """The issue's second finding: 10 s before the Path's start, 5 mm / 0.01 rad noise."""
    base = load_experiment(ROBOT_SCENES)
    for rest_hold, most in ((True, 0.05), (False, None)):
        e = dataclasses.replace(
            base, duration=10.0,
            controller=dataclasses.replace(base.controller, rest_hold=rest_hold),
            scenario=dataclasses.replace(base.scenario, start_time=10.0),
            drive=dataclasses.replace(base.drive, pose_noise_xy=0.005, pose_noise_theta=0.01))
        r = simulate(e)
        turns = turns_in_place(*r.true_pose.T)
        if most is not None:
            assert turns <= most
        else:
            assert turns > 1.0
