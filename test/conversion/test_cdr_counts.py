"""conversion.cdr_counts: the counts of a serialized Path or Float64MultiArray, unparsed."""

from __future__ import annotations

from cdr_padding import with_padding
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
import numpy as np
import pytest
from rclpy import serialization
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from vfo_avoid_ros.conversion.cdr_counts import (
    float64_array_length,
    path_arrays,
    path_pose_count,
    same_float64_array,
)
from vfo_avoid_ros.conversion.messages import InvalidMessageError, path_arrays_of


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


def _random_path(frame: str, poses: int, seed: int) -> Path:
    rng = np.random.default_rng(seed)
    msg = Path()
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = 5, 7
    for _ in range(poses):
        pose = PoseStamped()
        pose.header.frame_id = frame * 2
        pose.header.stamp.sec = int(rng.integers(-5, 1000))
        pose.header.stamp.nanosec = int(rng.integers(0, 10 ** 9))
        v = [float(a) for a in rng.normal(size=7)]
        p, q = pose.pose.position, pose.pose.orientation
        p.x, p.y, p.z, q.x, q.y, q.z, q.w = v
        msg.poses.append(pose)
    return msg


@pytest.mark.parametrize('frame', ['', 'm', 'map', 'abcdefg', 'odom_x'])
@pytest.mark.parametrize('poses', [0, 1, 2, 3, 17])
def test_path_arrays_read_from_the_bytes_are_those_of_the_message(frame, poses):
    msg = _random_path(frame, poses, seed=poses)
    got, want = path_arrays(serialization.serialize_message(msg)), path_arrays_of(msg)
    assert (got.header_ns, got.frame_id) == (want.header_ns, want.frame_id) == (
        5_000_000_007, frame)
    np.testing.assert_array_equal(got.stamps, want.stamps)
    np.testing.assert_array_equal(got.values, want.values)   # bit for bit


def test_path_arrays_leave_irregular_or_truncated_paths_to_the_deserializer():
    msg = _random_path('map', 3, seed=1)
    msg.poses[2].header.frame_id = 'other'   # another stride
    assert path_arrays(serialization.serialize_message(msg)) is None
    data = serialization.serialize_message(_random_path('map', 3, seed=1))
    assert path_arrays(data[:-8]) is None


@pytest.mark.parametrize('labels', [['obstacles', 'fields'], ['a', 'bcdef'], []])
def test_same_float64_array_ignores_the_padding_and_sees_every_value(labels):
    msg = Float64MultiArray(data=[0.5, -1.0, 2.0, 3.25])
    msg.layout.dim = [MultiArrayDimension(label=label, size=2, stride=4) for label in labels]
    data = serialization.serialize_message(msg)
    padded = with_padding(data, 0xFF)
    assert same_float64_array(data, padded) and same_float64_array(padded, data)
    if any(len(label) % 4 != 3 for label in labels):   # there is padding to differ in
        assert padded != data
    for k in range(4):   # any value changed: not the same
        other = Float64MultiArray(data=list(msg.data), layout=msg.layout)
        other.data[k] += 1e-12 if k else 1.0
        assert not same_float64_array(data, serialization.serialize_message(other))
    if labels:
        relabelled = Float64MultiArray(data=list(msg.data), layout=msg.layout)
        relabelled.layout.dim[0].label += 'x'
        assert not same_float64_array(data, serialization.serialize_message(relabelled))
    assert not same_float64_array(data, data[:-8]) and not same_float64_array(b'', data)
