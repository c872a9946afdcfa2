"""The controller node takes a planner's untimed Path and the robot's footprint."""

from __future__ import annotations

from nav_msgs.msg import Path
import numpy as np
import pytest
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.conversion.messages import obstacles_msg, path_msg
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.controller import ControllerNode

OBSTACLE = [2.0, 2.0, 0.1, 0.3]


def test_a_planner_path_is_timed_at_path_speed_and_obstacles_grow_by_robot_radius(h):
    node = h.add(ControllerNode, path_speed=0.1, path_accel=0.2, robot_radius=0.105)
    h.node.create_publisher(Float64MultiArray, 'obstacles', qos.LATCHED).publish(
        obstacles_msg(np.array([OBSTACLE])))
    now = node.get_clock().now().nanoseconds
    x, y = [0.0, 0.5, 1.0, 1.0], [0.0, 0.0, 0.0, 0.5]
    # as Nav2's planners publish it: every pose stamped with the planning time
    h.node.create_publisher(Path, 'reference', qos.LATCHED).publish(
        path_msg([now] * 4, x, y, [0.0] * 4, 'map', header_ns=now))
    h.spin_until(lambda: node.ready, what='reference and obstacles')
    ref = node.inputs.reference
    assert node.inputs.refused['reference'] == 0
    # 1.5 m at 0.1 m/s, slower round the corner, accelerating and braking
    assert 15.0 < ref.duration < 20.0
    assert max(abs(ref.sample(t).u2d) for t in np.linspace(0.0, ref.duration, 300)) \
        == pytest.approx(0.1, rel=1e-3)
    obstacles = node.controller.obstacles
    assert (obstacles.r[0], obstacles.R[0]) == (pytest.approx(0.205), pytest.approx(0.405))


def test_path_timing_is_a_described_parameter_with_its_choices(h):
    node = h.add(ControllerNode)
    assert node.get_parameter('path_timing').value == 'auto'
    described = node.describe_parameter('path_timing')
    assert 'one of: stamps, speed, auto' in described.additional_constraints
    assert not node.set_parameters([Parameter('path_timing', value='fast')])[0].successful
    assert node.set_parameters([Parameter('path_timing', value='stamps')])[0].successful
    assert node.describe_parameter('robot_radius').floating_point_range[0].from_value == 0.0


def test_a_path_without_any_stamp_starts_when_it_arrives(h):
    """Every stamp and the header stamp zero (a hand-written script's Path): timed from arrival."""
    node = h.add(ControllerNode, path_speed=0.1)
    h.node.create_publisher(Float64MultiArray, 'obstacles', qos.LATCHED).publish(
        obstacles_msg(np.array([OBSTACLE])))
    before = node.get_clock().now().nanoseconds * 1e-9
    h.node.create_publisher(Path, 'reference', qos.LATCHED).publish(
        path_msg([0] * 3, [0.0, 0.5, 1.0], [0.0] * 3, [0.0] * 3, 'map'))
    h.spin_until(lambda: node.ready, what='reference and obstacles')
    after = node.get_clock().now().nanoseconds * 1e-9
    assert node.inputs.refused['reference'] == 0
    reference = node.inputs.reference
    assert reference is not None and 9.0 < reference.duration < 13.0
    assert before <= node.controller.schedule.start_time <= after
