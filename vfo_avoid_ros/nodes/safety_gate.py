"""The controller's safety gate: may the law run on this pose, and if not, why not.

Before a step the node checks, in this order: a pose at all, an obstacle list at all
(never drive blind: an empty list is a list), a pose no older than the pose timeout and
a stamp no further ahead of the node clock. A pose that fails gets exact zeros with the
stop reason (control.stop_reason) and the text that says what to check.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

from vfo_avoid_ros.control.stop_reason import StopReason
from vfo_avoid_ros.nodes.pose_intake import ReceivedPose


@dataclass(frozen=True)
class Refusal:
    """Why no law runs on a pose: the stop reason and the detail logged with it."""

    reason: StopReason
    detail: str = ''


def safety_gate(pose: Optional[ReceivedPose], now: float, timeout: float,
                obstacles_received: bool, pose_problem: Callable[[], str]) -> Optional[Refusal]:
    """Return why the law must not run on ``pose`` at node-clock time ``now`` (None: it may).

    ``timeout``: the pose timeout [s]; ``pose_problem``: what is wrong with the poses that
    arrive ('' when none is refused), asked only when there is no usable pose.
    """
    if pose is None:
        return Refusal(StopReason.NO_POSE, pose_problem())
    if not obstacles_received:
        return Refusal(StopReason.NO_OBSTACLES)
    age = pose.age(now)
    if age > timeout:
        return Refusal(StopReason.STALE_POSE, pose_problem() or (
            f'the pose is {age:.3f} s old (pose timeout {timeout:g} s; check use_sim_time '
            'if this persists)'))
    if age < -timeout:
        return Refusal(StopReason.FUTURE_POSE, f'the pose stamp is {-age:.3f} s ahead of the '
                       'node clock (check use_sim_time)')
    return None
