"""Frames: the odometry's child frame, the obstacles' frame, a Path in another frame."""

from __future__ import annotations

from controller_rig import lissajous_path, OBSTACLE, Rig, SEC
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.references import Line
from vfo_avoid_ros.control.stop_reason import StopReason
from vfo_avoid_ros.conversion.messages import obstacles_msg, odometry_msg, reference_path_msg
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.controller import ControllerNode
from vfo_avoid_ros.nodes.input_prep import InputPreparer, Situation
from vfo_avoid_ros.nodes.pose_intake import child_frame_problem, obstacles_frame_problem


def test_the_child_frame_of_odometry_is_checked_unless_disabled():
    assert 'chassis' in child_frame_problem('chassis', 'base_link')
    assert 'expected_child_frame' in child_frame_problem('chassis', 'base_link')
    assert child_frame_problem('base_link', 'base_link') is None
    assert child_frame_problem('chassis', '') is None          # '': not checked
    assert child_frame_problem(None, 'base_link') is None      # a PoseStamped has none


def test_obstacles_and_poses_in_two_frames_do_not_go_together():
    problem = obstacles_frame_problem('map', 'odom')
    assert "'map'" in problem and "'odom'" in problem and 'no transform' in problem
    assert obstacles_frame_problem('odom', 'odom') is None
    assert obstacles_frame_problem('', 'odom') is None         # '': the Path's frame
    assert obstacles_frame_problem('map', '') is None          # poses' frame not known yet


def _line(start_ns: int, frame: str, x0: float = 0.0) -> bytes:
    return serialize_message(reference_path_msg(Line((x0, 0.0), 0.0, 0.1), start_ns, 1.0,
                                                0.02, frame))


def test_a_path_in_another_frame_than_the_mission_in_force_is_a_new_mission():
    prep = InputPreparer()
    prep.prepare('reference', _line(100 * SEC, 'map'), Situation(ControllerParams()))
    at = Situation(ControllerParams(), schedule_now=100.5, reference_frame='map')
    same = prep.prepare('reference', _line(int(100.8 * SEC), 'map', 0.08), at)
    assert not same.new_mission                         # a continuation in its frame
    moved = prep.prepare('reference', _line(int(100.8 * SEC), 'odom', 0.08), at)
    assert moved.new_mission and moved.frame_id == 'odom'


class OdometryRig:
    """A controller on odometry (pose_source) with the harness's publishers."""

    def __init__(self, h, **params) -> None:
        self.h = h
        self.node = h.add(ControllerNode, trigger='pose', pose_timeout=0.5,
                          pose_source='odometry', **params)
        self.wheels = h.collect(Float64MultiArray, 'wheel_velocities')
        self.odom_pub = h.publisher(Odometry, 'odom')
        self.ref_pub = h.publisher(Path, 'reference', qos.LATCHED)
        self.obs_pub = h.publisher(Float64MultiArray, 'obstacles', qos.LATCHED)
        h.spin_until(lambda: h.matched(self.odom_pub), what='odom subscription')
        self.ref_pub.publish(lissajous_path(self.now_ns()))
        self.obs_pub.publish(obstacles_msg(np.array(OBSTACLE).reshape(-1, 4)))
        h.spin_until(lambda: self.node.ready, what='reference and obstacles')

    def now_ns(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def send(self, child_frame: str) -> None:
        """Publish one Odometry of ``child_frame``; wait for the command that answers it."""
        n = len(self.wheels)
        self.odom_pub.publish(odometry_msg(self.now_ns(), 0.0, 0.0, 0.0, 0.0, 0.0, 'map',
                                           child_frame))
        self.h.spin_until(lambda: len(self.wheels) > n, what='the answer to the odometry')


def test_odometry_of_another_child_frame_is_refused_with_a_clear_error(h, capfd):
    rig = OdometryRig(h)
    rig.send('chassis')
    assert list(rig.wheels[-1].data) == [0.0, 0.0]
    assert rig.node.outputs.last.reason is StopReason.POSE_REFUSED
    assert rig.node.refused['pose'] == 1
    err = capfd.readouterr().err
    assert "child frame 'chassis', expected 'base_link' (expected_child_frame)" in err


def test_an_empty_expected_child_frame_accepts_any(h):
    rig = OdometryRig(h, expected_child_frame='')
    rig.send('chassis')
    assert rig.node.outputs.last.reason is None and rig.node.refused['pose'] == 0


def test_an_obstacle_list_in_another_frame_than_the_poses_is_refused(h, capfd):
    rig = Rig(h, obstacles_frame='odom')
    rig.ref_pub.publish(lissajous_path(rig.now_ns()))      # in 'map': the poses' frame
    h.spin_until(lambda: rig.node.inputs.reference is not None, what='the reference')
    rig.obs_pub.publish(obstacles_msg(np.array(OBSTACLE).reshape(-1, 4)))
    h.spin_until(lambda: rig.node.refused['obstacles'] == 1, what='the refusal')
    assert not rig.node.inputs.obstacles_received
    err = capfd.readouterr().err
    assert "obstacles in frame 'odom' (obstacles_frame), poses in 'map'" in err


def test_obstacles_in_the_stated_frame_of_the_poses_are_taken(h):
    rig = Rig(h, obstacles_frame='map')
    rig.setup(rig.now_ns())                                  # waits until both are in force
    assert rig.node.refused['obstacles'] == 0


def test_poses_in_another_frame_than_the_stated_obstacles_frame_are_refused(h):
    rig = Rig(h, obstacles_frame='odom')
    # the obstacles come first: no pose frame known yet, so the list is taken ...
    rig.obs_pub.publish(obstacles_msg(np.array(OBSTACLE).reshape(-1, 4)))
    h.spin_until(lambda: rig.node.inputs.obstacles_received, what='the obstacles')
    cmd, _ = rig.step(rig.now_ns(), 0.0, 0.0, 0.0)          # ... and a pose in 'map' is not
    assert cmd == (0.0, 0.0)
    assert rig.node.outputs.last.reason is StopReason.POSE_REFUSED
    assert "obstacles in frame 'odom' (obstacles_frame)" in rig.node.intake.last_refusal[1]


def test_a_path_in_a_new_frame_starts_a_new_mission_on_the_node(h):
    rig = Rig(h)
    rig.setup(rig.now_ns())
    missions = rig.node.inputs.new_missions
    rig.step(rig.now_ns(), 0.0, 0.0, 0.0)
    path = lissajous_path(rig.now_ns())
    path.header.frame_id = 'odom'
    for pose in path.poses:
        pose.header.frame_id = 'odom'
    rig.ref_pub.publish(path)
    h.spin_until(lambda: rig.node.inputs.reference_frame == 'odom', what='the new Path')
    assert rig.node.inputs.new_missions == missions + 1
