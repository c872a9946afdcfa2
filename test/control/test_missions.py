"""A republished Path continues the mission; a different one starts a new schedule."""

from __future__ import annotations

import numpy as np
import pytest
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.missions import continues, merge_windows
from vfo_avoid_ros.control.references import Line, SampledReference

SEC = 10**9


def _window(t0: float, t1: float, speed: float = 0.1, y: float = 0.0):
    """Return samples (ns stamps, x, y, theta) of a line at ``speed`` over [t0, t1]."""
    t = np.arange(t0, t1 + 1e-9, 0.02)
    return ((t * SEC).round().astype(np.int64), speed * t, np.full_like(t, y),
            np.zeros_like(t))


def _reference(samples) -> SampledReference:
    stamps, x, y, theta = samples
    return SampledReference((stamps - stamps[0]) * 1e-9, x, y, theta)


def test_a_rolling_window_of_the_same_trajectory_continues():
    a, b = _window(0.0, 10.0), _window(5.0, 15.0)
    assert continues(_reference(a), 0.0, _reference(b), 5.0)


@pytest.mark.parametrize('other', [_window(5.0, 15.0, speed=0.2),      # faster
                                   _window(5.0, 15.0, y=0.5),         # elsewhere
                                   _window(20.0, 30.0)])              # no common time
def test_a_different_trajectory_is_a_new_mission(other):
    assert not continues(_reference(_window(0.0, 10.0)), 0.0, _reference(other),
                         other[0][0] * 1e-9)


def test_merge_keeps_what_the_schedule_still_needs_and_drops_the_rest():
    old, new = _window(0.0, 10.0), _window(8.0, 18.0)
    merged = merge_windows(old, new, keep_from_ns=3 * SEC)
    stamps = merged[0]
    assert stamps[0] == 3 * SEC and np.all(np.diff(stamps) > 0)
    assert stamps[-1] == new[0][-1]
    assert np.array_equal(merged[1][stamps >= 8 * SEC], new[1])


def test_new_mission_resets_the_resume_schedule_and_a_continuation_keeps_it():
    c = VfoController(ControllerParams(freeze_mode='resume'))
    line = Line((0.0, 0.0), 0.0, 0.1)
    c.set_reference(line, 0.0)
    c.set_obstacles(np.array([[0.3, 0.0, 0.05, 0.2]]))
    for k in range(60):                      # the robot waits in Gamma: the clock pauses
        c.step(k * 0.1, 0.2, 0.0, 0.0)
    paused = c.schedule.reference_time(6.0)
    assert paused < 1.0                       # 6 s of clock, less than 1 s of reference
    c.set_reference(line, 0.0)                # the same again: continuation
    assert c.schedule.reference_time(6.0) == paused
    c.set_reference(line, 0.0, new_mission=True)
    assert c.schedule.reference_time(6.0) == pytest.approx(6.0)
