"""The controller's input process: preparation, the mirror, errors, death and restart."""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.references import Line
from vfo_avoid_ros.conversion.messages import (
    InvalidMessageError,
    obstacles_msg,
    reference_path_msg,
)
from vfo_avoid_ros.nodes.input_prep import (
    InForce,
    InputPreparer,
    InputProcessError,
    ObstaclesResult,
    PreparerProcess,
    Situation,
)

SEC = 10**9
TABLE = np.array([[0.5, 0.0, 0.1, 0.3], [3.0, 3.0, 0.1, 0.3]])
AT_REST = Situation(ControllerParams(), position=(0.3, 0.0))   # in obstacle 0's Gamma


def obstacles_bytes(table) -> bytes:
    return serialize_message(obstacles_msg(np.asarray(table, dtype=float)))


def line_bytes(start_ns: int, x0: float = 0.0, seconds: float = 2.0) -> bytes:
    return serialize_message(reference_path_msg(Line((x0, 0.0), 0.0, 0.1), start_ns, seconds,
                                                0.02, 'map'))


def codes(issues) -> list:
    return sorted(i.code for i in issues)


def test_obstacles_are_parsed_checked_and_mirrored():
    prep = InputPreparer()
    result = prep.prepare('obstacles', obstacles_bytes(TABLE), AT_REST)
    np.testing.assert_array_equal(result.obstacles.as_array(), TABLE)
    assert 'start-in-Gamma' in codes(result.issues)          # the position, at the start
    np.testing.assert_array_equal(prep.obstacles.as_array(), TABLE)
    running = Situation(ControllerParams(), position=(0.3, 0.0), running=True)
    again = prep.prepare('obstacles', obstacles_bytes(TABLE[::-1]), running)
    assert 'start-in-Gamma' not in codes(again.issues)       # avoidance, not a start


def test_a_refused_input_changes_nothing_in_the_mirror():
    prep = InputPreparer()
    prep.prepare('obstacles', obstacles_bytes(TABLE), AT_REST)
    with pytest.raises(InvalidMessageError):
        prep.prepare('obstacles', obstacles_bytes([[1.0, 1.0, 0.3, 0.1]]), AT_REST)  # R < r
    np.testing.assert_array_equal(prep.obstacles.as_array(), TABLE)


def test_a_reference_is_checked_against_the_mirrored_obstacles():
    prep = InputPreparer()
    prep.prepare('obstacles', obstacles_bytes(TABLE), AT_REST)
    result = prep.prepare('reference', line_bytes(100 * SEC, seconds=5.0), AT_REST)  # into D
    assert result.new_mission and result.frame_id == 'map' and result.poses == 251
    assert 'A1' in codes(result.issues)
    assert prep.reference is result.reference and prep.reference_start == 100.0


def test_a_continuation_keeps_the_old_samples_the_schedule_still_needs():
    prep = InputPreparer()
    prep.prepare('reference', line_bytes(100 * SEC, seconds=1.0), AT_REST)
    at = Situation(ControllerParams(), schedule_now=100.5)
    later = prep.prepare('reference', line_bytes(int(100.8 * SEC), x0=0.08, seconds=1.0), at)
    assert not later.new_mission
    assert later.start == pytest.approx(100.0)                # merged from 100 s on
    assert later.reference.sample(0.3).x == pytest.approx(0.03)


def test_restore_replaces_the_mirror():
    prep = InputPreparer()
    obstacles = Obstacles.from_array(TABLE)
    prep.prepare('restore', InForce(obstacles, None, 0.0, None), None)
    assert prep.obstacles is obstacles
    issues = prep.prepare('check', None, AT_REST)
    assert 'start-in-Gamma' in codes(issues)


@pytest.fixture
def child():
    in_force = {'value': InForce(Obstacles.empty(), None, 0.0, None)}
    process = PreparerProcess('test-inputs', lambda: in_force['value'])
    process.in_force = in_force
    yield process
    process.stop()


def test_the_child_prepares_in_another_process_and_reports_refusals(child):
    result = child.call('obstacles', obstacles_bytes(TABLE), AT_REST)
    assert isinstance(result, ObstaclesResult) and child.pid not in (None, os.getpid())
    np.testing.assert_array_equal(result.obstacles.as_array(), TABLE)
    with pytest.raises(InvalidMessageError):
        child.call('obstacles', obstacles_bytes([[1.0, 1.0, 0.0, 0.1]]), AT_REST)   # r = 0
    assert child.call('check', None, AT_REST)                # the child is still there


def _kill(pid: int) -> None:
    os.kill(pid, signal.SIGKILL)
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        try:
            os.waitpid(pid, os.WNOHANG)   # not our child (the fork server's): may raise
        except ChildProcessError:
            pass
        time.sleep(0.01)


def test_a_dead_child_is_replaced_and_restored_from_what_is_in_force(child):
    child.call('obstacles', obstacles_bytes(TABLE), AT_REST)
    first = child.pid
    child.in_force['value'] = InForce(Obstacles.from_array(TABLE), None, 0.0, None)
    _kill(first)
    issues = child.call('check', None, AT_REST)               # a new child, same mirror
    assert child.pid != first and child.starts == 2
    assert 'start-in-Gamma' in codes(issues)


def test_after_stop_every_call_is_refused(child):
    child.call('check', None, AT_REST)
    child.stop()
    with pytest.raises(InputProcessError):
        child.call('check', None, AT_REST)
