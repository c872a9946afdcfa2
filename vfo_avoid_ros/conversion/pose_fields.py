"""The fields of a pose message that the controller reads, straight from its CDR bytes.

A pose message taken as a Python object costs its subscriber the making of every nested
message (Header, Time, Pose, Point, Quaternion; with an Odometry the twist and two
covariances too): about 50 us per pose warm and three times that at the controller's
45 Hz, where its caches are cold, all of it between the pose's arrival and its command.
The controller's pose subscription takes the serialized message instead, and
``fields_from_cdr`` reads the stamp, the frames and the pose's seven float64 from it
with a ``conversion.cdr`` reader (XCDR1, either byte order). The values are the
message's own doubles, bit for bit; ``fields_from_msg`` reads the same fields from a
message object. Any other encapsulation raises ``UnsupportedEncodingError`` (the caller
deserializes the message instead).
"""

from __future__ import annotations

import enum
from typing import Any, NamedTuple, Optional, Tuple

from vfo_avoid_ros.control.records import record
from vfo_avoid_ros.conversion.cdr import CdrReader, XCDR1
from vfo_avoid_ros.conversion.messages import planar_from_values, pose_values, stamp_ns

#: (x, y, z, qx, qy, qz, qw)
PoseValues = Tuple[float, float, float, float, float, float, float]


class PoseLayout(enum.Enum):
    """Where a pose message type keeps its pose: (a child frame first, the pose nested).

    ``child_frame``: a child_frame_id follows the header; ``nested``: the pose is
    ``pose.pose`` (a PoseWithCovariance), not ``pose``. Plain attributes, not properties:
    ``fields_from_cdr`` reads one per pose.
    """

    POSE_STAMPED = (False, False)              # geometry_msgs/PoseStamped: header, pose
    ODOMETRY = (True, True)                    # nav_msgs/Odometry: header, child, pose.pose
    POSE_WITH_COVARIANCE = (False, True)       # PoseWithCovarianceStamped: header, pose.pose

    def __init__(self, child_frame: bool, nested: bool) -> None:
        self.child_frame = child_frame
        self.nested = nested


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


def fields_from_cdr(data: bytes, layout: PoseLayout) -> PoseFields:
    """Read the PoseFields of a serialized pose message of ``layout``.

    Raises UnsupportedEncodingError for an encapsulation other than XCDR1 and
    InvalidMessageError for bytes too short for the message.
    """
    if data[:2] not in XCDR1:
        raise UnsupportedEncodingError(f'encapsulation {bytes(data[:2]).hex()} is not XCDR1')
    reader = CdrReader(data)
    stamp = reader.stamp_ns()
    frame_id = reader.string()
    child = reader.string() if layout.child_frame else None
    return record(PoseFields, (stamp, frame_id, child, reader.float64s(7)))


def fields_from_msg(msg: Any, layout: PoseLayout) -> PoseFields:
    """Read the PoseFields of a pose message object of ``layout``."""
    pose = msg.pose.pose if layout.nested else msg.pose
    child = msg.child_frame_id if layout.child_frame else None
    return PoseFields(stamp_ns(msg.header.stamp), msg.header.frame_id, child,
                      pose_values(pose))
