"""nodes.stop_log: one line per stop episode, at the level of the reason's severity."""

from __future__ import annotations

from typing import List, Tuple

from vfo_avoid_ros.control.controller import ControlOutput, zero_output
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from vfo_avoid_ros.control.stop_reason import StopReason
from vfo_avoid_ros.nodes.stop_log import StopLog


class Logger:
    """Records (level, text) as an rclpy logger would log them."""

    def __init__(self) -> None:
        self.lines: List[Tuple[str, str]] = []

    def info(self, text: str) -> None:
        self.lines.append(('info', text))

    def warning(self, text: str) -> None:
        self.lines.append(('warning', text))

    def error(self, text: str) -> None:
        self.lines.append(('error', text))


RUNNING = ControlOutput(1.0, 1.0, (0.0,) * len(STATE_FIELDS))


def stop(reason: StopReason, detail: str = '') -> ControlOutput:
    return zero_output(0.0, (0.0, 0.0, 0.0), reason, detail)


def test_each_episode_is_logged_once_at_its_severity():
    logger = Logger()
    log = StopLog(logger)
    log.report(stop(StopReason.NO_POSE))
    log.report(stop(StopReason.NO_POSE))
    log.report(stop(StopReason.STALE_POSE), 'the pose is 1 s old')
    log.report(stop(StopReason.STALE_POSE), 'the pose is 2 s old')   # same episode
    log.report(RUNNING)
    log.report(RUNNING)
    log.report(stop(StopReason.IN_DELTA))
    log.report(stop(StopReason.GOAL_REACHED))
    assert logger.lines == [
        ('warning', 'zero command: no pose yet'),
        ('warning', 'zero command: stale pose: the pose is 1 s old'),
        ('info', 'control running'),
        ('error', 'zero command: robot inside an obstacle collision area Delta'),
        ('info', 'reference finished: at the final point'),
    ]


def test_the_first_step_is_logged_and_a_new_failure_is_a_new_episode():
    logger = Logger()
    log = StopLog(logger)
    log.report(RUNNING)
    log.report(stop(StopReason.STEP_FAILED, 'a'))
    log.report(stop(StopReason.STEP_FAILED, 'a'))
    log.report(stop(StopReason.STEP_FAILED, 'b'))
    assert logger.lines == [('info', 'control running'),
                            ('error', 'zero command: control step failed: a'),
                            ('error', 'zero command: control step failed: b')]
