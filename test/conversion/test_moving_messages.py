"""Obstacle arrays with 4 or 6 fields, and the controller's preparation of moving lists."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.moving import MovingObstacles
from vfo_avoid_ros.conversion.messages import (
    InvalidMessageError,
    obstacle_rows_from_msg,
    obstacles_from_msg,
    obstacles_msg,
)
from vfo_avoid_ros.nodes.input_prep import (
    InputPreparer,
    moving_obstacles,
    parse_obstacles,
    Situation,
)

MOVING = np.array([[0.5, 0.0, 0.1, 0.3, 0.2, -0.1], [3.0, 3.0, 0.1, 0.3, 0.0, 0.0]])


def test_rows_of_six_fields_round_trip_and_four_stay_four():
    msg = obstacles_msg(MOVING)
    assert [(d.label, d.size, d.stride) for d in msg.layout.dim] == [
        ('obstacles', 2, 12), ('fields', 6, 6)]
    np.testing.assert_array_equal(obstacle_rows_from_msg(msg), MOVING)
    np.testing.assert_array_equal(obstacles_from_msg(msg), MOVING[:, :4])
    four = obstacles_msg(MOVING[:, :4])
    assert obstacle_rows_from_msg(four).shape == (2, 4)
    bare = Float64MultiArray(data=MOVING[:, :4].ravel().tolist())   # no layout: 4 each
    np.testing.assert_array_equal(obstacle_rows_from_msg(bare), MOVING[:, :4])


@pytest.mark.parametrize('fields, size', [(5, 10), (6, 8), (4, 12)])
def test_a_layout_that_does_not_describe_the_rows_is_refused(fields, size):
    msg = Float64MultiArray(data=[0.5] * size)
    msg.layout.dim = [MultiArrayDimension(label='obstacles', size=2, stride=2 * fields),
                      MultiArrayDimension(label='fields', size=fields, stride=fields)]
    with pytest.raises(InvalidMessageError):
        obstacle_rows_from_msg(msg)


def test_a_moving_list_is_anchored_at_its_arrival_and_warned_of_when_too_fast():
    prep = InputPreparer()
    arrival = Situation(ControllerParams(), now_ns=12_500_000_000)
    result = parse_obstacles(serialize_message(obstacles_msg(MOVING)), arrival)
    issues = prep.prepare_obstacles(serialize_message(obstacles_msg(MOVING)), arrival)
    assert result.received == 12.5
    np.testing.assert_array_equal(result.velocity, MOVING[:, 4:])
    motion = moving_obstacles(result)
    assert isinstance(motion, MovingObstacles) and motion.t0 == 12.5
    assert motion.at(14.5).x[0] == pytest.approx(0.9)
    assert 'faster-obstacle' not in [i.code for i in issues]
    fast = MOVING.copy()
    fast[0, 4] = 100.0   # beyond omega_wheel_max * wheel_radius
    issues = prep.prepare_obstacles(serialize_message(obstacles_msg(fast)), arrival)
    assert 'faster-obstacle' in [i.code for i in issues]


def test_a_static_list_stays_the_static_obstacles():
    static = MOVING.copy()
    static[:, 4:] = 0.0
    arrival = Situation(ControllerParams(), now_ns=1)
    result = parse_obstacles(serialize_message(obstacles_msg(static)), arrival)
    assert result.velocity is None and moving_obstacles(result) is result.obstacles
