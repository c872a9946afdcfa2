"""The fields of a pose message that the controller reads, straight from its CDR bytes.

A pose message taken as a Python object costs its subscriber the making of every nested
message (Header, Time, Pose, Point, Quaternion; with an Odometry the twist and two
covariances too): about 50 us per pose warm and three times that at the controller's
45 Hz, where its caches are cold, all of it between the pose's arrival and its command.
The controller's pose subscription takes the serialized message instead, and
``fields_from_cdr`` reads the stamp, the frames and the pose's seven float64 from it
(XCDR1, either byte order: each field aligned to its size counted from the end of the
encapsulation header, as rmw_fastrtps and rmw_cyclonedds write it). The values are the
message's own doubles, bit for bit; ``fields_from_msg`` reads the same fields from a
message object. Any other encapsulation raises ``UnsupportedEncodingError`` (the caller
deserializes the message instead).
"""

from __future__ import annotations

import enum
import struct
from typing import Any, NamedTuple, Optional, Tuple

from vfo_avoid_ros.conversion.messages import (
    InvalidMessageError,
    planar_from_values,
    pose_values,
    stamp_ns,
)

#: XCDR1 representation identifiers (the encapsulation's first two bytes)
CDR_BE, CDR_LE = b'\x00\x00', b'\x00\x01'
#: the encapsulation header's size; alignment counts from its end
HEADER = 4

#: (x, y, z, qx, qy, qz, qw)
PoseValues = Tuple[float, float, float, float, float, float, float]


class PoseLayout(enum.Enum):
    """Where a pose message type keeps its pose: (a child frame first, the pose nested)."""

    POSE_STAMPED = (False, False)              # geometry_msgs/PoseStamped: header, pose
    ODOMETRY = (True, True)                    # nav_msgs/Odometry: header, child, pose.pose
    POSE_WITH_COVARIANCE = (False, True)       # PoseWithCovarianceStamped: header, pose.pose

    @property
    def child_frame(self) -> bool:
        """Tell whether a child_frame_id follows the header."""
        return self.value[0]

    @property
    def nested(self) -> bool:
        """Tell whether the pose is ``pose.pose`` (a PoseWithCovariance), not ``pose``."""
        return self.value[1]


class PoseFields(NamedTuple):
    """A pose message's stamp [int ns], frame, child frame (None: none) and pose values."""

    stamp_ns: int
    frame_id: str
    child_frame_id: Optional[str]
    values: PoseValues

    def planar(self) -> Tuple[float, float, float, float]:
        """Return (stamp [s], x, y, yaw), checked; InvalidMessageError if unusable."""
        return (self.stamp_ns * 1e-9, *planar_from_values(self.values))


class UnsupportedEncodingError(ValueError):
    """Serialized bytes in an encapsulation other than XCDR1."""


class _Reader:
    """Unpack XCDR1 fields in one byte order (struct formats compiled once)."""

    def __init__(self, order: str) -> None:
        self.stamp = struct.Struct(order + 'iI')
        self.length = struct.Struct(order + 'I')
        self.pose = struct.Struct(order + '7d')

    def string(self, data: bytes, offset: int) -> Tuple[str, int]:
        """Return the string at ``offset`` (4-aligned) and the offset after it."""
        offset += -(offset - HEADER) % 4
        (size,) = self.length.unpack_from(data, offset)   # with its terminating NUL
        start = offset + 4
        end = start + size
        if size == 0 or end > len(data):
            raise InvalidMessageError('malformed message: bad string length')
        return data[start:end - 1].decode('utf-8'), end


_READERS = {CDR_LE: _Reader('<'), CDR_BE: _Reader('>')}


def fields_from_cdr(data: bytes, layout: PoseLayout) -> PoseFields:
    """Read the PoseFields of a serialized pose message of ``layout``.

    Raises UnsupportedEncodingError for an encapsulation other than XCDR1 and
    InvalidMessageError for bytes too short for the message.
    """
    reader = _READERS.get(bytes(data[:2]))
    if reader is None:
        raise UnsupportedEncodingError(f'encapsulation {bytes(data[:2]).hex()} is not XCDR1')
    try:
        sec, nanosec = reader.stamp.unpack_from(data, HEADER)
        frame_id, offset = reader.string(data, HEADER + 8)
        child = None
        if layout.child_frame:
            child, offset = reader.string(data, offset)
        offset += -(offset - HEADER) % 8
        values = reader.pose.unpack_from(data, offset)
    except (struct.error, UnicodeDecodeError) as err:
        raise InvalidMessageError(f'malformed message: {err}') from None
    return PoseFields(sec * 1_000_000_000 + nanosec, frame_id, child, values)


def fields_from_msg(msg: Any, layout: PoseLayout) -> PoseFields:
    """Read the PoseFields of a pose message object of ``layout``."""
    pose = msg.pose.pose if layout.nested else msg.pose
    child = msg.child_frame_id if layout.child_frame else None
    return PoseFields(stamp_ns(msg.header.stamp), msg.header.frame_id, child,
                      pose_values(pose))
