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
    assert stats.rates(10.0, 1.0) == {'pose_rate_hz': 0.0, 'control_rate_hz': 0.0,
                                      'largest_gap_s': pytest.approx(math.nan, nan_ok=True)}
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
