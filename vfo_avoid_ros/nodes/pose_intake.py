"""The controller's pose intake: a message in, a checked pose value out.

The pose source (``pose_source``) names the topic, the message type and its decoder
(POSE_TOPICS: the stamp, frames and pose values read straight from the serialized message,
conversion.pose_fields); a pose is refused (InvalidMessageError) when its values are not
usable (conversion.messages) or when its frame is not the expected one (no transform is
applied). A taken pose is a
``ReceivedPose``: its stamp and (x, y, theta) and the steady time it arrived, which the
stale-pose rule (``stale``) judges together with the node clock. The intake keeps the
newest pose taken (``latest``): the 'timer' trigger's tick and the watchdog step on it
when no new one came.

Newest pose only (both triggers): the poses waiting when a step runs (the 'timer' tick, or
a pose callback that drains its subscription, nodes.polled ``take_all``) go to
``take_newest``: the newest good one is stepped on, the older ones are dropped unparsed
and counted (a stall never turns into a burst of commands from stale poses).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Callable, Optional, Sequence, Tuple

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from vfo_avoid_ros.conversion.messages import InvalidMessageError
from vfo_avoid_ros.conversion.pose_fields import (
    fields_from_cdr,
    fields_from_msg,
    PoseFields,
    PoseLayout,
    UnsupportedEncodingError,
)


class PoseDecoder:
    """Read the PoseFields of a pose message: serialized (CDR bytes) or a message object.

    The controller's pose subscription takes serialized messages (conversion.pose_fields:
    no message objects between a pose and its command); bytes in an encapsulation other
    than XCDR1 are deserialized. A message object is read as it is (tests, tools).
    """

    def __init__(self, msg_type: type, layout: PoseLayout) -> None:
        self.msg_type, self.layout = msg_type, layout

    def __call__(self, msg: Any) -> PoseFields:
        """Return the fields of ``msg``; InvalidMessageError if they cannot be read."""
        if not isinstance(msg, (bytes, bytearray, memoryview)):
            return fields_from_msg(msg, self.layout)
        try:
            return fields_from_cdr(msg, self.layout)
        except UnsupportedEncodingError:
            pass
        try:
            message = deserialize_message(bytes(msg), self.msg_type)
        except Exception as err:   # rclpy's RMWError (or a TypeError): bytes it cannot read
            raise InvalidMessageError(f'malformed message: {err}') from None
        return fields_from_msg(message, self.layout)


#: a pose message (serialized or not) -> its PoseFields; raises InvalidMessageError
Decode = Callable[[Any], PoseFields]
#: the pose topic, message type and decoder of each pose_source
POSE_TOPICS = {'pose': ('pose', PoseStamped,
                        PoseDecoder(PoseStamped, PoseLayout.POSE_STAMPED)),
               'odometry': ('odom', Odometry, PoseDecoder(Odometry, PoseLayout.ODOMETRY)),
               'pose_with_covariance': ('pose', PoseWithCovarianceStamped,
                                        PoseDecoder(PoseWithCovarianceStamped,
                                                    PoseLayout.POSE_WITH_COVARIANCE))}


@dataclass(frozen=True, slots=True)
class ReceivedPose:
    """A checked pose: stamp t [s, node clock], (x, y, theta), arrival [s, steady clock]."""

    t: float
    x: float
    y: float
    theta: float
    arrived: float

    @property
    def xytheta(self) -> Tuple[float, float, float]:
        """Return (x, y, theta)."""
        return self.x, self.y, self.theta

    def age(self, now: float) -> float:
        """Return the pose's age at node-clock time ``now`` [s] (negative: from the future)."""
        return now - self.t


def frame_problem(frame_id: str, expected_frame: str, reference_frame: str) -> Optional[str]:
    """Say why a pose in ``frame_id`` cannot be used (None: it can).

    ``expected_frame`` (the parameter) wins; '' means the reference Path's frame; with
    neither known every frame is accepted.
    """
    expected = expected_frame or reference_frame
    if expected and frame_id != expected:
        source = 'expected_frame' if expected_frame else 'the reference Path frame'
        return (f'pose in frame {frame_id!r}, expected {expected!r} ({source}): no '
                'transform is applied')
    return None


def child_frame_problem(child_frame_id: Optional[str], expected_child_frame: str) -> Optional[str]:
    """Say why an Odometry of ``child_frame_id`` cannot be used (None: it can).

    ``child_frame_id`` None: the message has none (a PoseStamped); ``expected_child_frame``
    '': not checked.
    """
    if child_frame_id is None or not expected_child_frame:
        return None
    if child_frame_id != expected_child_frame:
        return (f'odometry of child frame {child_frame_id!r}, expected '
                f'{expected_child_frame!r} (expected_child_frame): the pose must be that of '
                'the robot base')
    return None


def obstacles_frame_problem(obstacles_frame: str, pose_frame: str) -> Optional[str]:
    """Say why obstacles in ``obstacles_frame`` and poses in ``pose_frame`` do not go together.

    Either '' (not stated, not known yet): they do.
    """
    if obstacles_frame and pose_frame and obstacles_frame != pose_frame:
        return (f'obstacles in frame {obstacles_frame!r} (obstacles_frame), poses in '
                f'{pose_frame!r}: no transform is applied')
    return None


def stale(pose: Optional[ReceivedPose], now: float, now_wall: float, timeout: float) -> bool:
    """Tell whether the watchdog must stop the robot: a pose older than ``timeout``.

    Older on the node clock (``now``) and none received for that long on the steady
    clock (``now_wall``), so that a simulation slower or faster than real time (or in
    lockstep) is judged by its own time only when poses really stop. No pose: False
    (nothing to watch yet).
    """
    return (pose is not None and now_wall - pose.arrived > timeout
            and pose.age(now) > timeout)


class PoseIntake:
    """Check pose messages of one source; keep the newest pose taken."""

    def __init__(self, decode: Decode) -> None:
        self._decode = decode
        self.latest: Optional[ReceivedPose] = None
        self.frame_id = ''   # the frame of ``latest``
        self.refused = 0
        #: (steady time, reason) of the last refused pose (None: none refused)
        self.last_refusal: Optional[Tuple[float, str]] = None
        #: steady time of the watchdog's first zero since the last pose (None: not stale)
        self.stale_since: Optional[float] = None

    def take(self, msg: Any, arrived: float, expected_frame: str, reference_frame: str,
             expected_child_frame: str = '', obstacles_frame: str = '') -> ReceivedPose:
        """Check a pose message that arrived at steady time ``arrived``; return its pose.

        ``msg``: serialized or a message object (PoseDecoder). The frames: frame_problem,
        child_frame_problem (an Odometry) and obstacles_frame_problem (never a pose and
        obstacles in two frames). Raises InvalidMessageError (counted in ``refused``,
        kept in ``last_refusal``): ``latest`` is kept then.
        """
        try:
            fields = self._decode(msg)
            t, x, y, theta = fields.planar()
            frame = fields.frame_id
            problem = (frame_problem(frame, expected_frame, reference_frame)
                       or child_frame_problem(fields.child_frame_id, expected_child_frame)
                       or obstacles_frame_problem(obstacles_frame, frame))
            if problem:
                raise InvalidMessageError(problem)
        except InvalidMessageError as err:
            self.refused += 1
            self.last_refusal = (arrived, str(err))
            raise
        self.latest = ReceivedPose(t, x, y, theta, arrived)
        self.frame_id = frame
        self.stale_since = None
        return self.latest

    def stamp_of(self, msg: Any) -> float:
        """Return the stamp of a pose message [s] (NaN: it cannot be read)."""
        try:
            return self._decode(msg).stamp_ns * 1e-9
        except InvalidMessageError:
            return math.nan

    def take_newest(self, messages: Sequence[Tuple[Any, float]], expected_frame: str,
                    reference_frame: str,
                    refused: Callable[[Any, InvalidMessageError], None],
                    expected_child_frame: str = '',
                    obstacles_frame: str = '') -> Tuple[Optional[ReceivedPose], int]:
        """Take the newest good pose of (message, arrival) pairs given oldest first.

        Messages are checked newest first; ``refused`` is called for each refused one
        checked, and the ones older than the pose taken are dropped unchecked. Return the
        pose (None: none good; ``latest`` stays) and the number dropped.
        """
        for i in range(len(messages) - 1, -1, -1):
            msg, arrived = messages[i]
            try:
                return self.take(msg, arrived, expected_frame, reference_frame,
                                 expected_child_frame, obstacles_frame), i
            except InvalidMessageError as err:
                refused(msg, err)
        return None, 0

    def refusing(self, now_wall: float, within: float) -> Optional[str]:
        """Return why poses are refused if one was within ``within`` s of ``now_wall``.

        None: no pose refused that recently (poses do not arrive, or they are taken).
        """
        if self.last_refusal is None:
            return None
        at, reason = self.last_refusal
        return reason if now_wall - at <= within else None

    def pose_frame(self, expected_frame: str, reference_frame: str) -> str:
        """Return the frame the poses are in: expected, the Path's, or the latest's ('')."""
        return expected_frame or reference_frame or self.frame_id

    def note_stale(self, now_wall: float) -> None:
        """Note that the watchdog stopped the robot at steady time ``now_wall``."""
        if self.stale_since is None:
            self.stale_since = now_wall

    def age(self, now: float) -> float:
        """Return the age of the newest pose at node-clock time ``now`` (NaN: none yet)."""
        return math.nan if self.latest is None else self.latest.age(now)
