"""conversion.pose_fields: a pose message's stamp, frames and pose read from its CDR bytes."""

from __future__ import annotations

import math
import struct

from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
import pytest
from rclpy.serialization import serialize_message
from vfo_avoid_ros.conversion.messages import (
    InvalidMessageError,
    pose_from_msg,
    pose_msg,
    stamp_seconds,
)
from vfo_avoid_ros.conversion.pose_fields import (
    fields_from_cdr,
    fields_from_msg,
    PoseLayout,
    UnsupportedEncodingError,
)

SEC = 10**9


def _odometry(frame: str, child: str) -> Odometry:
    msg = Odometry()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1_700_000_000, 123
    msg.header.frame_id, msg.child_frame_id = frame, child
    p = msg.pose.pose
    p.position.x, p.position.y, p.position.z = 1.25, -0.5, 0.01
    p.orientation.z, p.orientation.w = math.sin(0.4), math.cos(0.4)
    msg.pose.covariance[0] = 7.0
    msg.twist.twist.linear.x = 3.0
    return msg


def _covariance(frame: str) -> PoseWithCovarianceStamped:
    msg = PoseWithCovarianceStamped()
    msg.header.stamp.sec = 42
    msg.header.frame_id = frame
    msg.pose.pose.position.x, msg.pose.pose.orientation.w = -3.5, 1.0
    return msg


@pytest.mark.parametrize('frame', ['', 'm', 'map', 'odom', 'a_rather_long_frame_name_17'])
def test_a_pose_stamped_reads_as_its_message_object_does_bit_for_bit(frame):
    for k in range(50):
        theta = -3.0 + 0.12 * k
        msg = pose_msg(1_700_000_000 * SEC + 977 * k, 0.1 * k - 2.0, 1e-9 * k, theta, frame)
        fields = fields_from_cdr(serialize_message(msg), PoseLayout.POSE_STAMPED)
        assert fields == fields_from_msg(msg, PoseLayout.POSE_STAMPED)
        assert fields.planar() == pose_from_msg(msg)
        assert fields.stamp_ns * 1e-9 == stamp_seconds(msg.header.stamp)


@pytest.mark.parametrize('frame, child', [('odom', 'base_link'), ('', ''), ('o', 'base')])
def test_an_odometry_reads_its_child_frame_and_the_pose_not_the_twist(frame, child):
    msg = _odometry(frame, child)
    fields = fields_from_cdr(serialize_message(msg), PoseLayout.ODOMETRY)
    assert fields == fields_from_msg(msg, PoseLayout.ODOMETRY)
    assert (fields.frame_id, fields.child_frame_id) == (frame, child)
    assert fields.values[:3] == (1.25, -0.5, 0.01)


@pytest.mark.parametrize('frame', ['map', 'mocap_world'])
def test_a_pose_with_covariance_reads_the_pose(frame):
    msg = _covariance(frame)
    fields = fields_from_cdr(serialize_message(msg), PoseLayout.POSE_WITH_COVARIANCE)
    assert fields == fields_from_msg(msg, PoseLayout.POSE_WITH_COVARIANCE)
    assert fields.child_frame_id is None and fields.values[0] == -3.5


def test_big_endian_bytes_read_the_same():
    values = (0.5, -0.25, 0.0, 0.0, 0.0, math.sin(0.3), math.cos(0.3))
    frame = b'map\x00'
    data = (b'\x00\x00\x00\x00' + struct.pack('>iI', 12, 34) + struct.pack('>I', len(frame))
            + frame + struct.pack('>7d', *values))
    fields = fields_from_cdr(data, PoseLayout.POSE_STAMPED)
    assert fields == (12 * SEC + 34, 'map', None, values)


def test_a_pose_that_is_not_usable_is_refused_with_the_message_objects_reason():
    msg = pose_msg(SEC, 0.0, 0.0, 0.0, 'map')
    msg.pose.position.x = math.nan
    fields = fields_from_cdr(serialize_message(msg), PoseLayout.POSE_STAMPED)
    with pytest.raises(InvalidMessageError, match='position contains NaN'):
        fields.planar()
    with pytest.raises(InvalidMessageError, match='position contains NaN'):
        pose_from_msg(msg)


def test_truncated_bytes_are_refused_and_another_encapsulation_is_not_read():
    data = serialize_message(pose_msg(SEC, 0.1, 0.2, 0.3, 'map'))
    for cut in (6, 14, 18, len(data) - 1):
        with pytest.raises(InvalidMessageError, match='malformed'):
            fields_from_cdr(data[:cut], PoseLayout.POSE_STAMPED)
    with pytest.raises(UnsupportedEncodingError):
        fields_from_cdr(b'\x00\x07' + data[2:], PoseLayout.POSE_STAMPED)
