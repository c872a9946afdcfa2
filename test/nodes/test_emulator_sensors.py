"""nodes.emulator_sensors: pose and odom of the camera's measurements, joint states."""

from __future__ import annotations

import dataclasses

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
import pytest
from vfo_avoid_ros.config.nodes import EmulatorNodeParams
from vfo_avoid_ros.conversion.messages import stamp_ns, yaw_from_quaternion
from vfo_avoid_ros.nodes.emulator_sensors import JOINT_NAMES, joint_state_msg, SensorOutputs
from vfo_avoid_ros.plant.vision import PoseMeasurement

EPOCH_NS = 3 * 10**9
FIRST = PoseMeasurement(0.5, 1.0, 2.0, 0.3)
SECOND = PoseMeasurement(0.6, 1.1, 2.1, 0.4)


def test_joint_state_msg_names_the_wheels_right_first():
    msg = joint_state_msg(1_500_000_000, (1.0, 2.0), (3.0, -4.0))
    assert stamp_ns(msg.header.stamp) == 1_500_000_000
    assert list(msg.name) == list(JOINT_NAMES) == ['wheel_right_joint', 'wheel_left_joint']
    assert list(msg.position) == [1.0, 2.0] and list(msg.velocity) == [3.0, -4.0]


def _outputs(h):
    outputs = SensorOutputs(h.node)
    poses = h.collect(PoseStamped, 'pose')
    odoms = h.collect(Odometry, 'odom')
    h.spin_until(lambda: outputs.listeners() == 2, what='the pose and odom listeners')
    return outputs, poses, odoms


def test_poses_are_stamped_at_capture_and_odom_carries_the_twist(h):
    outputs, poses, odoms = _outputs(h)
    names = EmulatorNodeParams(frame_id='world', child_frame_id='robot')
    outputs.publish_poses([FIRST, SECOND], EPOCH_NS, 0.2, -0.1, names)
    h.spin_until(lambda: len(poses) == 2 and len(odoms) == 2, what='the poses')
    assert outputs.poses_published == 2
    assert [stamp_ns(m.header.stamp) for m in poses] == [3_500_000_000, 3_600_000_000]
    assert poses[1].header.frame_id == 'world'
    assert (poses[1].pose.position.x, poses[1].pose.position.y) == (1.1, 2.1)
    assert yaw_from_quaternion(poses[1].pose.orientation) == pytest.approx(0.4)
    odom = odoms[1]
    assert stamp_ns(odom.header.stamp) == 3_600_000_000 and odom.child_frame_id == 'robot'
    assert (odom.twist.twist.linear.x, odom.twist.twist.angular.z) == (0.2, -0.1)


def test_pose_freeze_republishes_the_last_pose_stamp_included(h):
    outputs, poses, _ = _outputs(h)
    names = EmulatorNodeParams()
    outputs.publish_poses([FIRST], EPOCH_NS, 0.0, 0.0, names)
    outputs.publish_poses([SECOND], EPOCH_NS, 0.0, 0.0,
                          dataclasses.replace(names, pose_freeze=True))
    h.spin_until(lambda: len(poses) == 2, what='the poses')
    assert [stamp_ns(m.header.stamp) for m in poses] == [3_500_000_000] * 2
    assert poses[1].pose.position.x == 1.0
    assert outputs.poses_published == 2
