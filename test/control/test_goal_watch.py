"""A FollowPath goal's verdicts (control.goal_watch) and its distance to go (remaining_path)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from vfo_avoid_ros.control.goal_watch import GoalLimits, GoalWatch, Outcome
from vfo_avoid_ros.control.progress import ProgressParams
from vfo_avoid_ros.control.remaining_path import RemainingPath

FINAL = (1.0, 0.0, 0.0)
LIMITS = GoalLimits(xy=0.01, yaw=0.05, time_limit=2.0,
                    progress=ProgressParams(progress_distance=0.1, progress_timeout=3.0))


def watch() -> GoalWatch:
    return GoalWatch(LIMITS, FINAL, end_time=10.0)


def test_success_needs_the_end_of_the_reference_and_both_tolerances():
    w = watch()
    assert w.update(5.0, (1.0, 0.0, 0.0), (1.0, 0.0), False, True).outcome is Outcome.RUNNING
    assert w.update(10.0, (1.02, 0.0, 0.0), (1.0, 0.0), True, True).outcome \
        is Outcome.RUNNING
    assert w.update(10.1, (1.0, 0.005, 0.1), (1.0, 0.0), True, True).outcome \
        is Outcome.RUNNING   # heading off while the law still acts: it may turn yet
    verdict = w.update(10.2, (1.0, 0.005, 0.04), (1.0, 0.0), True, True)
    assert verdict.outcome is Outcome.SUCCEEDED and '0.0050 m' in verdict.message


def test_at_rest_with_the_heading_off_is_its_own_outcome():
    verdict = watch().update(10.0, (1.0, 0.0, 0.3), (1.0, 0.0), True, True, at_rest=True)
    assert verdict.outcome is Outcome.HEADING_OFF and '0.300 rad' in verdict.message


def test_no_progress_towards_the_held_reference_fails():
    w = watch()
    for t in np.arange(0.0, 3.0, 0.1):   # stuck 0.5 m from the held reference
        assert w.update(t, (0.5, 0.0, 0.0), (1.0, 0.0), False, True).outcome \
            is Outcome.RUNNING
    verdict = w.update(3.1, (0.5, 0.0, 0.0), (1.0, 0.0), False, True)
    assert verdict.outcome is Outcome.NO_PROGRESS and 'no progress' in verdict.message


def test_a_fault_longer_than_the_time_limit_exceeds_patience():
    w = GoalWatch(GoalLimits(time_limit=2.0), FINAL, end_time=100.0)
    w.update(0.0, (0.0, 0.0, 0.0), (0.0, 0.0), False, True)
    nan = (math.nan, math.nan, math.nan)
    assert w.update(1.9, nan, (math.nan, math.nan), False, False).outcome is Outcome.RUNNING
    assert w.update(2.1, nan, (math.nan, math.nan), False, False).outcome \
        is Outcome.PATIENCE_EXCEEDED


def test_the_time_limit_counts_from_the_paths_scheduled_end():
    limits = GoalLimits(time_limit=2.0, progress=ProgressParams(progress_timeout=1e6))
    w = GoalWatch(limits, FINAL, end_time=10.0)
    # on its reference (progress), the law running, but never at the goal
    for t in np.arange(0.0, 12.0, 0.5):
        assert w.update(t, (0.9, 0.0, 0.0), (0.9, 0.0), t >= 10.0, True).outcome \
            is Outcome.RUNNING
    verdict = w.update(12.1, (0.9, 0.0, 0.0), (0.9, 0.0), True, True)
    assert verdict.outcome is Outcome.TIMED_OUT and '0.100 m away' in verdict.message


def test_no_time_limit_means_neither_patience_nor_timeout():
    limits = GoalLimits(time_limit=0.0, progress=ProgressParams(progress_timeout=1e6))
    w = GoalWatch(limits, FINAL, end_time=0.0)
    w.update(0.0, (0.9, 0.0, 0.0), (0.9, 0.0), True, True)
    assert w.update(1e5, (0.9, 0.0, 0.0), (0.9, 0.0), True, False).outcome \
        is Outcome.RUNNING


def test_the_distance_to_go_runs_along_the_path_from_the_robots_projection():
    path = RemainingPath([0.0, 1.0, 1.0], [0.0, 0.0, 1.0])   # 2 m with a corner
    assert path.length == pytest.approx(2.0)
    assert path.distance(0.0, 0.0) == pytest.approx(2.0)
    assert path.distance(0.25, 0.1) == pytest.approx(0.1 + 1.75)   # gap + arc to go
    assert path.distance(1.1, 0.5) == pytest.approx(0.1 + 0.5)
    assert path.distance(1.0, 1.0) == pytest.approx(0.0)


def test_the_nearest_segment_never_moves_back():
    # out along y = 0 and back along y = 0.05: the return leg is nearest at the end
    path = RemainingPath([0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 0.05, 0.05])
    assert path.distance(0.9, 0.05) == pytest.approx(0.9 + 0.0, abs=1e-9)
    # back near the start: still on the return leg (gap 0.05 m + 0.1 m), not 1.9 m again
    assert path.distance(0.1, 0.0) == pytest.approx(0.15, abs=1e-9)
