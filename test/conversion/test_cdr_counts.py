"""conversion.cdr_counts: the counts of a serialized Path or Float64MultiArray, unparsed."""

from __future__ import annotations

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
import pytest
from rclpy import serialization
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from vfo_avoid_ros.conversion.cdr_counts import float64_array_length, path_pose_count
from vfo_avoid_ros.conversion.messages import InvalidMessageError


@pytest.mark.parametrize('frame', ['', 'm', 'map', 'odom_long_frame_name'])
@pytest.mark.parametrize('poses', [0, 1, 7, 300])
def test_path_pose_count_reads_the_sequence_length_whatever_the_frame(frame, poses):
    msg = Path()
    msg.header.frame_id = frame
    msg.poses = [PoseStamped() for _ in range(poses)]
    for pose in msg.poses:
        pose.header.frame_id = frame * 3
    assert path_pose_count(serialization.serialize_message(msg)) == poses


@pytest.mark.parametrize('labels', [[], ['obstacles'], ['obstacles', 'fields'], ['a', 'bcdef']])
@pytest.mark.parametrize('values', [0, 4, 13, 4000])
def test_float64_array_length_skips_the_layout(labels, values):
    msg = Float64MultiArray(data=[0.5] * values)
    msg.layout.dim = [MultiArrayDimension(label=k, size=3, stride=5) for k in labels]
    msg.layout.data_offset = 2
    assert float64_array_length(serialization.serialize_message(msg)) == values


def test_a_truncated_header_is_refused():
    data = serialization.serialize_message(Float64MultiArray(data=[1.0]))
    with pytest.raises(InvalidMessageError):
        float64_array_length(data[:6])
    with pytest.raises(InvalidMessageError):
        path_pose_count(b'\x00\x01')
