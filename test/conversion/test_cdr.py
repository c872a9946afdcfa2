"""conversion.cdr: the CDR reader and writer against rclpy's serialization, both byte orders.

rclpy serializes little endian only; it deserializes either byte order (the encapsulation
says which), so big-endian bytes written here are checked by deserializing them.
"""

from __future__ import annotations

import math
import struct
from typing import List

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64, Float64MultiArray, Int32, MultiArrayDimension
from vfo_avoid_ros.conversion.cdr import CDR_BE, CDR_LE, CdrReader, CdrWriter, HEADER
from vfo_avoid_ros.conversion.messages import InvalidMessageError, stamp_ns

ORDERS = pytest.mark.parametrize('little_endian', [True, False], ids=['LE', 'BE'])
#: frame names of every length modulo 8: every padding before the doubles
FRAMES = ['', 'm', 'od', 'map', 'odom', 'frame', 'camera', 'world_1', 'base_link']


def _odometry(frame: str, child: str) -> Odometry:
    msg = Odometry()
    msg.header.stamp.sec, msg.header.stamp.nanosec = -3, 999_999_999
    msg.header.frame_id, msg.child_frame_id = frame, child
    p = msg.pose.pose
    p.position.x, p.position.y, p.position.z = 1.25, -0.5, 1e-300
    p.orientation.z, p.orientation.w = math.sin(0.4), math.cos(0.4)
    msg.pose.covariance = [0.1 * k for k in range(36)]
    msg.twist.twist.linear.x, msg.twist.twist.angular.z = 3.0, -math.pi
    msg.twist.covariance[35] = 7.0
    return msg


def _array(labels: List[str], values: List[float]) -> Float64MultiArray:
    msg = Float64MultiArray(data=values)
    msg.layout.dim = [MultiArrayDimension(label=k, size=len(k) + 1, stride=2 ** len(k))
                      for k in labels]
    msg.layout.data_offset = 5
    return msg


def _write_array(msg: Float64MultiArray, little_endian: bool) -> bytes:
    w = CdrWriter(little_endian)
    w.values('I', len(msg.layout.dim))
    for dim in msg.layout.dim:
        w.string(dim.label)
        w.values('I', dim.size, dim.stride)
    w.values('I', msg.layout.data_offset)
    w.float64_rows(np.asarray(msg.data).reshape(-1, 1))
    return w.getvalue()


def _read_array(data: bytes) -> Float64MultiArray:
    reader = CdrReader(data)
    msg = Float64MultiArray()
    for _ in range(reader.uint32()):
        label = reader.string()
        size, stride = reader.uint32(), reader.uint32()
        msg.layout.dim.append(MultiArrayDimension(label=label, size=size, stride=stride))
    msg.layout.data_offset = reader.uint32()
    n = reader.uint32()
    reader.align(8)
    view = reader.view('f8', (n,))
    assert reader.float64s(n) == tuple(view)   # the struct unpack and the numpy view agree
    msg.data = view.tolist()
    assert reader.offset == len(data) - HEADER   # every byte read
    return msg


@pytest.mark.parametrize('child', ['', 'base', 'base_link'])
@pytest.mark.parametrize('frame', FRAMES)
def test_the_reader_reads_rclpys_bytes_field_by_field(frame, child):
    msg = _odometry(frame, child)
    data = serialize_message(msg)
    reader = CdrReader(data)
    assert reader.little_endian and reader.offset == 0
    assert reader.stamp_ns() == stamp_ns(msg.header.stamp) == -2_000_000_001
    assert (reader.string(), reader.string()) == (frame, child)
    p = msg.pose.pose
    assert reader.float64s(7) == (p.position.x, p.position.y, p.position.z, p.orientation.x,
                                  p.orientation.y, p.orientation.z, p.orientation.w)
    assert reader.float64s(36) == tuple(msg.pose.covariance)
    twist = msg.twist.twist
    assert reader.float64s(6) == (twist.linear.x, twist.linear.y, twist.linear.z,
                                  twist.angular.x, twist.angular.y, twist.angular.z)
    assert reader.view('f8', (6, 6)).tolist() == msg.twist.covariance.reshape(6, 6).tolist()
    reader.skip(36 * 8)
    assert reader.offset == len(data) - HEADER


@pytest.mark.parametrize('labels', [[], ['obstacles'], ['obstacles', 'fields'], ['a', 'bcdefgh']])
@pytest.mark.parametrize('values', [[], [0.5], [1.0, -2.0, math.inf, 5e-324]])
def test_sequences_read_as_rclpy_wrote_them(labels, values):
    msg = _array(labels, values)
    assert _read_array(serialize_message(msg)) == msg


def test_scalars_of_each_type():
    assert CdrReader(serialize_message(Int32(data=-7))).int32() == -7
    assert CdrReader(serialize_message(Int32(data=-7))).uint32() == 2 ** 32 - 7
    reader = CdrReader(serialize_message(Float64(data=-0.1)))
    assert reader.float64() == -0.1 and reader.offset == 8   # at once: offset 0 is aligned


@ORDERS
@pytest.mark.parametrize('labels', [[], ['obstacles', 'fields'], ['a', 'bcdefgh', 'xyz']])
def test_the_writer_writes_what_rclpy_reads_and_the_reader_reads_it_back(labels, little_endian):
    msg = _array(labels, [1.5, -2.0, 1e300])
    data = _write_array(msg, little_endian)
    assert data[:4] == (CDR_LE if little_endian else CDR_BE) + b'\x00\x00'
    assert len(data) == len(serialize_message(msg))
    assert deserialize_message(data, Float64MultiArray) == msg
    reader = CdrReader(data)
    assert reader.little_endian is little_endian
    assert _read_array(data) == msg


@ORDERS
def test_a_pose_written_in_either_byte_order(little_endian):
    msg = PoseStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1_700_000_000, 17
    msg.header.frame_id = 'odom'
    msg.pose.position.x, msg.pose.orientation.w = -4.5, 1.0
    w = CdrWriter(little_endian)
    w.values('i', 1_700_000_000)
    w.values('I', 17)
    w.string('odom')
    w.values('d', -4.5, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    data = w.getvalue()
    assert deserialize_message(data, PoseStamped) == msg
    reader = CdrReader(data)
    assert (reader.stamp_ns(), reader.string()) == (1_700_000_000_000_000_017, 'odom')
    assert reader.float64s(7) == (-4.5, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)


def test_the_writer_pads_with_zeros_and_an_empty_sequence_not_at_all():
    w = CdrWriter()
    w.string('ab')                      # 4 + 3 bytes
    w.float64_rows(np.zeros((0, 3)))    # the count at 8, no padding for no rows
    w.values('?', True)
    w.values('d', 2.0)
    assert w.getvalue() == (CDR_LE + b'\x00\x00' + struct.pack('<I', 3) + b'ab\x00'
                            + b'\x00' + struct.pack('<I', 0) + b'\x01' + bytes(3)
                            + struct.pack('<d', 2.0))


@ORDERS
def test_alignment_counts_from_the_end_of_the_header(little_endian):
    order = '<' if little_endian else '>'
    # a uint32 at offset 0, then a float64 at offset 8 (byte 12 of the bytes, not byte 8:
    # aligning from the start of the bytes would read the sentinel)
    data = ((CDR_LE if little_endian else CDR_BE) + b'\x00\x00' + struct.pack(order + 'I', 7)
            + struct.pack(order + 'f', 99.0) + struct.pack(order + 'd', 2.5)
            + b'\x05' + struct.pack(order + 'i', -9))
    reader = CdrReader(data)
    assert reader.little_endian is little_endian
    assert reader.uint32() == 7 and reader.offset == 4
    assert reader.float64() == 2.5 and reader.offset == 16
    assert reader.octets(1) == b'\x05' and reader.offset == 17
    reader.align(4)
    assert reader.offset == 20
    with pytest.raises(InvalidMessageError):
        reader.int32()   # the int32 is at offset 17, unaligned: not where a reader looks
    reader = CdrReader(data)
    reader.skip(17)
    assert reader.offset == 17
    reader.align(1)
    assert reader.offset == 17
    reader.align(8)
    assert reader.offset == 24


def test_the_byte_order_is_the_encapsulations_second_byte():
    payload = struct.pack('<I', 258)
    assert CdrReader(b'\x00\x01\x00\x00' + payload).uint32() == 258
    assert CdrReader(b'\x00\x00\x00\x00' + payload).uint32() == 0x02010000
    assert CdrReader(b'\x00\x03\x00\x00' + payload).little_endian      # PL_CDR_LE
    assert not CdrReader(b'\x00\x02\x00\x00' + payload).little_endian  # PL_CDR_BE


@pytest.mark.parametrize('frame', ['', 'map', 'base_link'])
def test_truncated_bytes_raise_invalid_message_at_every_cut(frame):
    data = serialize_message(_odometry(frame, 'base'))
    for cut in range(len(data)):
        reader = CdrReader(data[:cut])
        with pytest.raises(InvalidMessageError, match='malformed message'):
            reader.stamp_ns()
            reader.string()
            reader.string()
            reader.float64s(7 + 36 + 6)
            reader.view('f8', (36,))


def test_bad_strings_views_and_octets_are_refused():
    header = CDR_LE + b'\x00\x00'
    for data in (header + struct.pack('<I', 0),                 # no NUL: not a string
                 header + struct.pack('<I', 5) + b'abc\x00',    # longer than the bytes
                 header + struct.pack('<I', 3) + b'\xff\xfe\x00'):   # not UTF-8
        with pytest.raises(InvalidMessageError, match='malformed message'):
            CdrReader(data).string()
    reader = CdrReader(header + bytes(16))
    assert reader.view('u4', (4,)).tolist() == [0] * 4
    with pytest.raises(InvalidMessageError, match='malformed message'):
        reader.view('u4', (3,), offset=8)
    with pytest.raises(InvalidMessageError, match='malformed message'):
        reader.view('f8', (2, 2), (8, 8))
    with pytest.raises(InvalidMessageError, match='malformed message'):
        reader.octets(17)
    for short in (b'', b'\x00', b'\x00\x01\x00'):
        with pytest.raises(InvalidMessageError, match='malformed message'):
            CdrReader(short).uint32()
