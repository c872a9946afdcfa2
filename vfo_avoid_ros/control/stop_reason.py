"""Why a command is exact zeros: the reasons the law and the node stop the robot.

Each reason has a human text (what the logs, the diagnostics and the state say, unchanged
from the free strings it replaces) and a severity: how bad the stop is, on the scale of
diagnostic levels (no ROS here; ``nodes.controller_status`` maps it to
diagnostic_msgs levels). A reason that carries a value (the exception of a failed step)
keeps the value in ``ControlOutput.detail``.
"""

from __future__ import annotations

from enum import Enum, IntEnum
from typing import Optional


class Severity(IntEnum):
    """How bad a stop is; ordered like diagnostic levels (OK < WARN < ERROR)."""

    OK = 0      # nothing wrong: the law chose to rest (the goal)
    WARN = 1    # waiting for an input, or an input too old or refused
    ERROR = 2   # the law cannot act safely (inside Delta, non-finite values, a failure)


class StopReason(Enum):
    """A reason for a zero command: its text and its severity."""

    # the law (control.controller, control.baselines)
    NON_FINITE_POSE = ('non-finite pose', Severity.ERROR)
    NO_REFERENCE = ('no reference', Severity.WARN)
    IN_DELTA = ('robot inside an obstacle collision area Delta', Severity.ERROR)
    NON_FINITE_CONTROL = ('non-finite control', Severity.ERROR)
    GOAL_REACHED = ('reference finished: at the final point', Severity.OK)
    AT_REST = ('reference at rest: the robot within the goal tolerance', Severity.OK)
    # the node (nodes.controller)
    NO_POSE = ('no pose yet', Severity.WARN)
    NO_OBSTACLES = ('no obstacle list yet', Severity.WARN)
    STALE_POSE = ('stale pose', Severity.WARN)
    FUTURE_POSE = ('pose from the future', Severity.WARN)
    POSE_REFUSED = ('pose refused', Severity.WARN)
    STEP_FAILED = ('control step failed', Severity.ERROR)
    STUCK = ('stuck: no progress towards the reference (stop_when_stuck)', Severity.ERROR)

    def __init__(self, text: str, severity: Severity) -> None:
        self.text = text
        self.severity = severity


def reason_text(reason: Optional[StopReason], detail: str = '') -> str:
    """Return the written form of a stop: '' (none), the text, or 'text: detail'."""
    if reason is None:
        return ''
    return f'{reason.text}: {detail}' if detail else reason.text


def law_ran(reason: Optional[StopReason]) -> bool:
    """Tell whether a step's command came from the law on a fresh pose (no fault stopped it).

    True for a running step and for a rest at the goal (Severity.OK).
    """
    return reason is None or reason.severity is Severity.OK
