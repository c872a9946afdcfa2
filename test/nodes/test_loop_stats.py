"""nodes.loop_stats: the counts, rates and gaps the controller's diagnostics report."""

from __future__ import annotations

import math

import pytest
from vfo_avoid_ros.nodes.loop_stats import LoopStatistics


def test_counts():
    stats = LoopStatistics()
    for _ in range(3):
        stats.command_sent()
    stats.watchdog_step()
    assert (stats.steps, stats.watchdog_steps) == (3, 1)


def test_rates_count_the_last_period_and_the_gap_spans_the_window():
    stats = LoopStatistics()
    nan = pytest.approx(math.nan, nan_ok=True)
    assert stats.rates(10.0, 1.0) == {'pose_rate_hz': 0.0, 'control_rate_hz': 0.0,
                                      'largest_gap_s': nan, 'largest_gap_minute_s': nan,
                                      'dropped_poses_minute': 0}
    for t in (1.0, 8.0, 9.2, 9.4, 9.6, 9.8):
        stats.fresh_step(t)
    for t in (9.1, 9.3, 9.5, 9.7, 9.9, 9.95):
        stats.pose_arrived(t)
    rates = stats.rates(10.0, 1.0)
    assert rates['control_rate_hz'] == 4.0       # 9.2 .. 9.8
    assert rates['pose_rate_hz'] == 6.0
    assert rates['largest_gap_s'] == pytest.approx(7.0)   # 1.0 -> 8.0, older than the period
    assert stats.rates(10.0, 0.5)['control_rate_hz'] == 4.0   # 2 steps in 0.5 s


def test_the_window_keeps_the_newest_steps():
    stats = LoopStatistics(window=3)
    for t in (0.0, 5.0, 5.1, 5.2):
        stats.fresh_step(t)
    assert stats.rates(5.3, 10.0)['largest_gap_s'] == pytest.approx(0.1)   # 0.0 dropped


def test_the_minute_keeps_the_largest_gap_and_the_dropped_poses_of_the_last_60_s():
    stats = LoopStatistics(window=3)
    assert stats.fresh_step(0.0) is None
    assert stats.fresh_step(0.4) == pytest.approx(0.4)   # the gap it closes
    for t in (30.0, 30.02, 30.04, 30.06):                  # 0.4 -> 30.0: 29.6 s
        stats.fresh_step(t)
    stats.poses_dropped(0.5, 9)
    stats.poses_dropped(30.5, 2)
    stats.poses_dropped(30.6, 0)
    rates = stats.rates(31.0, 1.0)
    # the 3-step window forgot the long gap; the minute did not
    assert rates['largest_gap_s'] == pytest.approx(0.02)
    assert rates['largest_gap_minute_s'] == pytest.approx(29.6)
    assert rates['dropped_poses_minute'] == 11 and stats.dropped_poses == 11
    later = stats.rates(60.7, 1.0)    # the second of 0.4 s and 0.5 s is over a minute ago
    assert later['dropped_poses_minute'] == 2
    assert later['largest_gap_minute_s'] == pytest.approx(29.6)   # closed at 30.0 s
    assert math.isnan(stats.rates(90.5, 1.0)['largest_gap_minute_s'])   # none in the minute
