"""nodes.stall_report: a gap between fresh commands over two periods, logged once."""

from __future__ import annotations

import pytest
from vfo_avoid_ros.nodes.activity import Activity, ActivityLog
from vfo_avoid_ros.nodes.loop_stats import LoopStatistics
from vfo_avoid_ros.nodes.stall_report import STALL_THROTTLE, StallReport

RATE = 10.0   # control rate [Hz]: a stall is a gap above 0.2 s


class Logger:
    """Keeps the warnings."""

    def __init__(self) -> None:
        self.warnings = []

    def warning(self, text: str, **kwargs) -> None:
        self.warnings.append((text, kwargs))


def _report(simulated: bool = False):
    logger, stats, activity = Logger(), LoopStatistics(), ActivityLog()
    return StallReport(logger, stats, activity, lambda: simulated), logger, stats, activity


def test_a_gap_over_two_periods_is_logged_with_what_the_node_did_then_forgotten():
    report, logger, _, activity = _report()
    assert report.fresh_step(1.0, RATE) is None          # the first: no gap
    activity.add(Activity.INPUT_SWAP, 0.2)
    assert report.fresh_step(1.3, RATE) == pytest.approx(0.3)
    assert len(logger.warnings) == 1
    text, kwargs = logger.warnings[0]
    assert text.startswith('no fresh command for 300 ms (more than 2 periods); meanwhile: '
                           'input swap 200.0 ms')
    assert kwargs == {'throttle_duration_sec': STALL_THROTTLE}
    assert activity.spent() == {}                        # reset at each fresh command


def test_a_gap_within_two_periods_is_not_logged_and_the_activity_is_reset():
    report, logger, _, activity = _report()
    report.fresh_step(1.0, RATE)
    activity.add(Activity.STEP, 0.001)
    report.fresh_step(1.15, RATE)
    assert logger.warnings == [] and activity.spent() == {}


def test_no_stall_is_logged_under_simulated_time():
    report, logger, _, _ = _report(simulated=True)
    report.fresh_step(1.0, RATE)
    report.fresh_step(5.0, RATE)
    assert logger.warnings == []
