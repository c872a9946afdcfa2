"""What the controller says when it has no usable pose: once, and naming the real cause.

``NoPoseWarning``: no pose taken ``no_pose_warning`` seconds after the wiring (start, or
configure) gives one warning that names the resolved pose topic and how many publishers
it has: a wrong remapping is then one line in the log, not a silent controller. Poses
that arrive but are refused are named as such (``pose_problem``): the stale-pose and
no-pose stops never blame a pose that is arriving.
"""

from __future__ import annotations

import math
from typing import Optional

from rclpy.clock import Clock
from rclpy.node import Node
from vfo_avoid_ros.nodes.pose_intake import PoseIntake


def pose_problem(intake: PoseIntake, now_wall: float, within: float) -> Optional[str]:
    """Say that poses arrive but are refused, if one was within ``within`` s (else None)."""
    reason = intake.refusing(now_wall, within)
    return None if reason is None else f'poses arrive but are refused: {reason}'


def no_pose_text(topic: str, publishers: int, after: float, refused: Optional[str]) -> str:
    """Return the warning of no pose on ``topic`` ``after`` s from the start.

    ``refused``: why the poses that arrived were refused (None: none arrived).
    """
    if refused is not None:
        return f'no pose taken from {topic} in {after:g} s: {refused}'
    if publishers == 0:
        return (f'no pose on {topic} in {after:g} s: it has no publisher (check the '
                'remapping, e.g. odom_topic:=/diff_drive_controller/odom, and the namespace)')
    return (f'no pose on {topic} in {after:g} s although it has {publishers} publisher(s): '
            'check their QoS, use_sim_time and that they publish')


class NoPoseWarning:
    """One warning if no pose was taken ``after`` seconds after it is made."""

    def __init__(self, node: Node, intake: PoseIntake, topic: str, after: float,
                 steady: Clock) -> None:
        """``topic``: the resolved name of the pose subscription."""
        self._node, self._intake, self._topic, self._after = node, intake, topic, after
        self.said: Optional[str] = None   # the warning, once given
        self._timer = node.create_timer(after, self.check, clock=steady)

    def check(self) -> None:
        """Warn now if no pose was taken yet (the timer calls it once, ``after`` s on)."""
        self._timer.cancel()
        if self._intake.latest is not None:
            return
        refused = pose_problem(self._intake, 0.0, math.inf)   # any refusal so far
        self.said = no_pose_text(self._topic, self._node.count_publishers(self._topic),
                                 self._after, refused)
        self._node.get_logger().warning(self.said)
