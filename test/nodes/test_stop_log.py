"""nodes.stop_log: one line per stop episode, at the level of the reason's severity."""

from __future__ import annotations

from log_rig import Logger, RUNNING, stop
from vfo_avoid_ros.control.stop_reason import StopReason
from vfo_avoid_ros.nodes.stop_log import StopLog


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
