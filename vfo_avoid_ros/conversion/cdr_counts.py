"""Element counts of serialized messages, read from their CDR header without parsing them.

The controller refuses a Path or an obstacle list above its cap (``max_path_poses``,
``max_obstacles``) before anything proportional to the message's size runs: the counts
are a few integers at the start of the serialized bytes (XCDR1, as rmw_fastrtps and
rmw_cyclonedds write them: a 4-byte encapsulation header, then each field aligned to its
size counted from the end of that header).

``path_arrays`` reads a whole Path's stamps and poses the same way, as numpy views of its
bytes: rclpy's deserialization makes four message objects per pose, most of the time a
Path took to come into force.
"""

from __future__ import annotations

import struct
from typing import Optional, Tuple

import numpy as np
from vfo_avoid_ros.conversion.messages import InvalidMessageError, PathArrays

#: the encapsulation header's size [bytes]
ENCAPSULATION = 4
#: float64 values per obstacle row [x, y, r, R]
ROW = 4


class _Reader:
    """Reads uint32 fields of one serialized message, aligned as CDR aligns them."""

    def __init__(self, data: bytes) -> None:
        if len(data) < ENCAPSULATION:
            raise InvalidMessageError(f'a serialized message of {len(data)} bytes')
        self._data = data
        self._order = '<' if data[1] & 1 else '>'   # CDR_LE (1) or CDR_BE (0)
        self._at = 0   # offset after the encapsulation header

    def uint32(self) -> int:
        self._at += -self._at % 4
        start = ENCAPSULATION + self._at
        if start + 4 > len(self._data):
            raise InvalidMessageError('the serialized message ends in its header')
        self._at += 4
        return struct.unpack_from(self._order + 'I', self._data, start)[0]

    def skip(self, size: int) -> None:
        self._at += size


def path_pose_count(data: bytes) -> int:
    """Return the number of poses of a serialized nav_msgs/Path."""
    reader = _Reader(data)
    reader.skip(8)                   # header.stamp: sec, nanosec
    reader.skip(reader.uint32())     # header.frame_id (its length counts the NUL)
    return reader.uint32()


def float64_array_length(data: bytes) -> int:
    """Return the number of values of a serialized std_msgs/Float64MultiArray."""
    reader = _Reader(data)
    for _ in range(reader.uint32()):   # layout.dim
        reader.skip(reader.uint32())   # label
        reader.uint32()                # size
        reader.uint32()                # stride
    reader.uint32()                    # layout.data_offset
    return reader.uint32()


def _align(offset: int, size: int) -> int:
    return offset + (-offset % size)


def path_arrays(data: bytes) -> Optional[PathArrays]:
    """Read the arrays of a serialized nav_msgs/Path without making message objects.

    Its poses' frame ids must all have one length (every pose then has one stride) and
    the encoding be little-endian; None otherwise (deserialize it then). 100,000 poses
    take milliseconds here, about 8 s through rclpy's deserialization.
    """
    if len(data) < ENCAPSULATION + 16 or not data[1] & 1:
        return None
    buf = memoryview(data)[ENCAPSULATION:]
    size = len(buf)
    sec, nsec, length = struct.unpack_from('<iII', buf, 0)
    at = 12 + length
    if at > size:
        return None
    frame_id = bytes(buf[12:at - 1]).decode('utf-8', 'replace') if length else ''
    at = _align(at, 4)
    if at + 4 > size:
        return None
    (n,) = struct.unpack_from('<I', buf, at)
    at += 4
    stamps = np.empty(n, dtype=np.int64)
    values = np.empty((n, 7))
    if n == 0:
        return PathArrays(sec * 1_000_000_000 + nsec, frame_id, stamps, values)
    # the first pose: its doubles' padding depends on where it starts
    if at + 12 > size:
        return None
    s0, ns0, l0 = struct.unpack_from('<iII', buf, at)
    d0 = _align(at + 12 + l0, 8)
    if d0 + 56 > size:
        return None
    stamps[0] = s0 * 1_000_000_000 + ns0
    values[0] = struct.unpack_from('<7d', buf, d0)
    start = d0 + 56   # 8-aligned: every later pose has one stride
    stride = _align(12 + l0, 8) + 56
    rest = n - 1
    if start + rest * stride > size:
        return None
    if rest:
        def field(dtype: str, offset: int, shape: Tuple[int, ...] = (rest,),
                  strides: Tuple[int, ...] = (stride,)) -> np.ndarray:
            return np.ndarray(shape, dtype=dtype, buffer=data,
                              offset=ENCAPSULATION + start + offset, strides=strides)
        if np.any(field('<u4', 8) != l0):
            return None
        stamps[1:] = field('<i4', 0).astype(np.int64) * 1_000_000_000 + field('<u4', 4)
        values[1:] = field('<f8', _align(12 + l0, 8), (rest, 7), (stride, 8))
    return PathArrays(sec * 1_000_000_000 + nsec, frame_id, stamps, values)
