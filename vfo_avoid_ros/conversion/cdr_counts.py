"""Element counts of serialized messages, read from their CDR header without parsing them.

The controller refuses a Path or an obstacle list above its cap (``max_path_poses``,
``max_obstacles``) before anything proportional to the message's size runs: the counts
are a few integers at the start of the serialized bytes (XCDR1, as rmw_fastrtps and
rmw_cyclonedds write them: a 4-byte encapsulation header, then each field aligned to its
size counted from the end of that header).
"""

from __future__ import annotations

import struct

from vfo_avoid_ros.conversion.messages import InvalidMessageError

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
