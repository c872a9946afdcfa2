"""Element counts of serialized messages, read from their CDR header without parsing them.

The controller refuses a Path or an obstacle list above its cap (``max_path_poses``,
``max_obstacles``) before anything proportional to the message's size runs: the counts
are a few integers at the start of the serialized bytes, read with a ``conversion.cdr``
reader.

``path_arrays`` reads a whole Path's stamps and poses the same way, as numpy views of its
bytes: rclpy's deserialization makes four message objects per pose, most of the time a
Path took to come into force.
"""

from __future__ import annotations

from typing import Any, Callable, Optional, Tuple

import numpy as np
from vfo_avoid_ros.conversion.cdr import CdrReader, HEADER
from vfo_avoid_ros.conversion.messages import InvalidMessageError, PathArrays

#: float64 values per obstacle row [x, y, r, R]
ROW = 4


def path_pose_count(data: bytes) -> int:
    """Return the number of poses of a serialized nav_msgs/Path."""
    return _header_count(data, _pose_count)


def float64_array_length(data: bytes) -> int:
    """Return the number of values of a serialized std_msgs/Float64MultiArray."""
    return _header_count(data, _value_count)


def _header_count(data: bytes, count: Callable[[CdrReader], Any]) -> Any:
    """Return ``count`` read from ``data``; InvalidMessageError if the bytes end first."""
    if len(data) < HEADER:
        raise InvalidMessageError(f'a serialized message of {len(data)} bytes')
    try:
        return count(CdrReader(data))
    except InvalidMessageError:
        raise InvalidMessageError('the serialized message ends in its header') from None


def _pose_count(reader: CdrReader) -> int:
    reader.skip(8)                   # header.stamp: sec, nanosec
    reader.skip(reader.uint32())     # header.frame_id (its length counts the NUL)
    return reader.uint32()


def _value_count(reader: CdrReader) -> int:
    return _float64_array_header(reader)[3]


def _float64_array_header(reader: CdrReader) -> Tuple[bool, tuple, int, int]:
    """Read a Float64MultiArray up to its values: (byte order, dims, data_offset, count).

    dims: (label bytes with their NUL, size, stride) of each layout.dim.
    """
    dims = tuple((reader.octets(reader.uint32()), reader.uint32(), reader.uint32())
                 for _ in range(reader.uint32()))
    data_offset, count = reader.uint32(), reader.uint32()
    return reader.little_endian, dims, data_offset, count


def _align(offset: int, size: int) -> int:
    return offset + (-offset % size)


def path_arrays(data: bytes) -> Optional[PathArrays]:
    """Read the arrays of a serialized nav_msgs/Path without making message objects.

    Its poses' frame ids must all have one length (every pose then has one stride) and
    the encoding be little-endian; None otherwise (deserialize it then), and for bytes
    that end early. 100,000 poses take milliseconds here, about 8 s through rclpy's
    deserialization.
    """
    reader = CdrReader(data)
    if not reader.little_endian:
        return None
    try:
        return _path_arrays(reader)
    except InvalidMessageError:
        return None


def _path_arrays(reader: CdrReader) -> Optional[PathArrays]:
    header_ns = reader.stamp_ns()
    # the frame's bytes without its NUL; a length of 0 (no NUL) reads as ''
    frame_id = reader.octets(reader.uint32())[:-1].decode('utf-8', 'replace')
    n = reader.uint32()
    stamps = np.empty(n, dtype=np.int64)
    values = np.empty((n, 7))
    if n == 0:
        return PathArrays(header_ns, frame_id, stamps, values)
    # the first pose: its doubles' padding depends on where it starts
    stamps[0] = reader.stamp_ns()
    l0 = reader.uint32()
    reader.skip(l0)
    values[0] = reader.float64s(7)
    # now 8-aligned: every later pose has one stride
    stride = _align(12 + l0, 8) + 56
    rest = n - 1
    if rest:
        def field(dtype: str, offset: int, shape: Tuple[int, ...] = (rest,),
                  strides: Tuple[int, ...] = (stride,)) -> np.ndarray:
            return reader.view(dtype, shape, strides, offset)
        poses = field('f8', _align(12 + l0, 8), (rest, 7), (stride, 8))   # to the last byte
        if np.any(field('u4', 8) != l0):
            return None
        stamps[1:] = field('i4', 0).astype(np.int64) * 1_000_000_000 + field('u4', 4)
        values[1:] = poses
    return PathArrays(header_ns, frame_id, stamps, values)


def same_float64_array(data: bytes, other: bytes) -> bool:
    """Tell whether two serialized Float64MultiArray hold the same layout and values.

    Not a byte compare: the serializer leaves the padding after a dimension's label
    uninitialized, so one message serialized twice can differ in those bytes (seen with
    rclpy's serialize_message; a publisher's middleware may do the same). False when
    either does not read as one.
    """
    try:
        ours, theirs = _float64_array_fields(data), _float64_array_fields(other)
    except InvalidMessageError:
        return False
    (head, start, end), (other_head, other_start, other_end) = ours, theirs
    return head == other_head and data[start:end] == other[other_start:other_end]


def _float64_array_fields(data: bytes) -> Tuple[tuple, int, int]:
    """Return ``_float64_array_header`` and where the values lie in ``data``."""
    def fields(reader: CdrReader) -> Tuple[tuple, int, int]:
        head = _float64_array_header(reader)
        start = HEADER + _align(reader.offset, 8)
        return head, start, start + 8 * head[3]

    head, start, end = _header_count(data, fields)
    if end > len(data):
        raise InvalidMessageError('the values run past the end')
    return head, start, end
