"""The drive emulator's sensor outputs: ``pose``, ``odom`` and ``joint_states``.

``SensorOutputs`` publishes what a robot's sensors give: the camera's measurements as
geometry_msgs/PoseStamped (stamp = capture time) and nav_msgs/Odometry with the wheel
twist, and the two wheels' sensor_msgs/JointState. Under the fault ``pose_freeze`` the
last pose is republished, stamp included, instead of new ones.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import JointState
from vfo_avoid_ros.config.nodes import EmulatorNodeParams
from vfo_avoid_ros.conversion.messages import (
    odometry_msg,
    pose_msg,
    seconds_to_ns,
    stamp_ns,
    time_msg,
    yaw_from_quaternion,
)
from vfo_avoid_ros.nodes import qos

JOINT_NAMES = ('wheel_right_joint', 'wheel_left_joint')


def joint_state_msg(clock_ns: int, positions: Sequence[float],
                    speeds: Sequence[float]) -> JointState:
    """Return the wheels' JointState at ``clock_ns`` (right wheel first)."""
    msg = JointState()
    msg.header.stamp = time_msg(clock_ns)
    msg.name = list(JOINT_NAMES)
    msg.position = [float(v) for v in positions]
    msg.velocity = [float(v) for v in speeds]
    return msg


class SensorOutputs:
    """The pose, odom and joint_states publishers, and the last pose published."""

    def __init__(self, node: Node) -> None:
        self._pose_pub = node.create_publisher(PoseStamped, 'pose', qos.RELIABLE)
        self._odom_pub = node.create_publisher(Odometry, 'odom', qos.RELIABLE)
        self._joints_pub = node.create_publisher(JointState, 'joint_states', qos.RELIABLE)
        self._last_pose: Optional[PoseStamped] = None
        self.poses_published = 0

    def listeners(self) -> int:
        """Return how many subscriptions listen to the pose or the odometry."""
        return (self._pose_pub.get_subscription_count()
                + self._odom_pub.get_subscription_count())

    def publish_joints(self, clock_ns: int, drive: Any) -> None:
        """Publish the wheels of ``drive`` (wheel_positions, wheel_speeds) at ``clock_ns``."""
        self._joints_pub.publish(joint_state_msg(clock_ns, drive.wheel_positions,
                                                 drive.wheel_speeds))

    def publish_poses(self, released: Sequence[Any], epoch_ns: int, v: float, w: float,
                      names: EmulatorNodeParams) -> None:
        """Publish the camera's ``released`` measurements as pose and odom.

        A measurement has stamp (drive time), x, y, theta; the stamps are epoch + capture
        time; odom carries the wheel twist (v, w).
        """
        for m in released:
            msg = self._last_pose
            if msg is None or not names.pose_freeze:
                msg = pose_msg(epoch_ns + seconds_to_ns(m.stamp), m.x, m.y, m.theta,
                               names.frame_id)
                self._last_pose = msg
            self._pose_pub.publish(msg)
            yaw = yaw_from_quaternion(msg.pose.orientation)
            p = msg.pose.position
            self._odom_pub.publish(odometry_msg(stamp_ns(msg.header.stamp), p.x, p.y, yaw, v,
                                                w, names.frame_id, names.child_frame_id))
            self.poses_published += 1
