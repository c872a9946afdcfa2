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
    path_arrays_of,
    path_from_msg,
    path_msg,
    reference_path_msg,
)
from vfo_avoid_ros.nodes.input_prep import (
    InForce,
    InputPreparer,
    InputProcessError,
    parse_obstacles,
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
    issues = prep.prepare_obstacles(obstacles_bytes(TABLE), AT_REST)
    assert 'start-in-Gamma' in codes(issues)                 # the position, at the start
    np.testing.assert_array_equal(prep.obstacles.as_array(), TABLE)
    running = Situation(ControllerParams(), position=(0.3, 0.0), running=True)
    again = prep.prepare_obstacles(obstacles_bytes(TABLE[::-1]), running)
    assert 'start-in-Gamma' not in codes(again)              # avoidance, not a start


def test_the_controller_side_parse_is_the_childs_without_the_checks():
    """parse_obstacles (the obstacle thread, nodes.obstacle_intake) gives the same zones."""
    footprint = Situation(ControllerParams(robot_radius=0.1), position=(0.3, 0.0))
    parsed = parse_obstacles(obstacles_bytes(TABLE), footprint)
    prep = InputPreparer()
    checked = prep.prepare_obstacles(obstacles_bytes(TABLE), footprint)
    np.testing.assert_array_equal(parsed.obstacles.as_array(), prep.obstacles.as_array())
    assert checked and parsed.velocity is None
    with pytest.raises(InvalidMessageError):
        parse_obstacles(obstacles_bytes([[1.0, 1.0, 0.3, 0.1]]), footprint)   # R < r


def test_a_refused_input_changes_nothing_in_the_mirror():
    prep = InputPreparer()
    prep.prepare_obstacles(obstacles_bytes(TABLE), AT_REST)
    with pytest.raises(InvalidMessageError):
        prep.prepare_obstacles(obstacles_bytes([[1.0, 1.0, 0.3, 0.1]]), AT_REST)  # R < r
    np.testing.assert_array_equal(prep.obstacles.as_array(), TABLE)


def test_a_reference_is_checked_against_the_mirrored_obstacles():
    prep = InputPreparer()
    prep.prepare_obstacles(obstacles_bytes(TABLE), AT_REST)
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
    issues = child.call('obstacles', obstacles_bytes(TABLE), AT_REST)   # its checks
    assert child.pid not in (None, os.getpid())
    assert issues == InputPreparer().prepare_obstacles(obstacles_bytes(TABLE), AT_REST)
    assert 'start-in-Gamma' in codes(issues)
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


# -- untimed paths (control.path_timing) and the footprint (control.footprint) ---------
def planner_path(stamp_ns: int, header_ns: int = 0, x=(0.0, 0.5, 1.0, 1.0),
                 y=(0.0, 0.0, 0.0, 0.5)):
    """Return a Nav2-style Path: every pose stamped alike, identity orientations."""
    return path_msg([stamp_ns] * len(x), x, y, [0.0] * len(x), 'odom', header_ns)


def test_a_planner_path_is_timed_from_its_stamp_and_tracked_at_path_speed():
    params = ControllerParams(path_speed=0.2)
    result = InputPreparer().prepare(
        'reference', serialize_message(planner_path(50 * SEC)), Situation(params))
    ref = result.reference
    assert result.start == 50.0 and result.new_mission and result.frame_id == 'odom'
    assert ref.sample(0.0).u2d == pytest.approx(0.0, abs=1e-9)
    assert max(abs(ref.sample(t).u2d) for t in np.linspace(0.0, ref.duration, 500)) \
        == pytest.approx(0.2, rel=1e-3)
    end = ref.sample(ref.duration)
    assert (end.x, end.y) == (pytest.approx(1.0), pytest.approx(0.5))
    assert np.all(np.diff(result.samples[0]) > 0)


def test_zero_stamps_start_at_the_header_stamp_else_at_arrival_else_are_refused():
    prep = InputPreparer()
    header = prep.prepare('reference', serialize_message(planner_path(0, 7 * SEC)), AT_REST)
    assert header.start == 7.0
    now = Situation(ControllerParams(), now_ns=9 * SEC)
    assert prep.prepare('reference', serialize_message(planner_path(0)), now).start == 9.0
    with pytest.raises(InvalidMessageError, match='header.stamp'):
        prep.prepare('reference', serialize_message(planner_path(0)), AT_REST)


def test_timed_paths_keep_their_stamps_and_stamps_mode_refuses_untimed_ones():
    msg = reference_path_msg(Line((0.0, 0.0), 0.0, 0.1), 100 * SEC, 2.0, 0.02, 'map')
    samples = InputPreparer.path_samples(path_arrays_of(msg), AT_REST)
    for got, want in zip(samples, path_from_msg(msg), strict=True):
        np.testing.assert_array_equal(got, want)   # bit for bit, as before path_timing
    stamps = Situation(ControllerParams(path_timing='stamps'))
    with pytest.raises(InvalidMessageError, match='stamps must increase strictly'):
        InputPreparer.path_samples(path_arrays_of(planner_path(5 * SEC)), stamps)
    speed = Situation(ControllerParams(path_timing='speed', path_speed=0.05))
    timed = InputPreparer.path_samples(path_arrays_of(msg), speed)     # 0.2 m retimed at 0.05 m/s
    assert timed[0][0] == 100 * SEC and (timed[0][-1] - timed[0][0]) * 1e-9 > 4.0


def test_a_path_that_reverses_is_refused_as_a_cusp():
    msg = planner_path(5 * SEC, x=(0.0, 1.0, 0.2), y=(0.0, 0.0, 0.05))
    with pytest.raises(InvalidMessageError, match='untimed path: .*cusp'):
        InputPreparer().prepare('reference', serialize_message(msg), AT_REST)


def test_robot_radius_inflates_r_and_R_of_every_obstacle_for_the_checks():
    footprint = Situation(ControllerParams(robot_radius=0.105), position=(0.15, 0.0))
    prep = InputPreparer()
    issues = prep.prepare_obstacles(obstacles_bytes(TABLE), footprint)
    np.testing.assert_allclose(prep.obstacles.as_array(),
                               TABLE + np.array([0.0, 0.0, 0.105, 0.105]))
    # the centre is 0.35 m from obstacle 0: outside its R = 0.3, inside the inflated 0.405
    assert 'start-in-Gamma' in codes(issues)
    point = Situation(ControllerParams(), position=(0.15, 0.0))
    bare = InputPreparer().prepare_obstacles(obstacles_bytes(TABLE), point)
    assert 'start-in-Gamma' not in codes(bare)


def test_the_child_reports_its_stages_and_under_fifo_so_does_a_new_child(child):
    child.call('obstacles', obstacles_bytes(TABLE), AT_REST)
    assert list(child.stages) == ['parsed', 'checked', 'pipe']
    assert all(s >= 0.0 for s in child.stages.values())
    refused = child.realtime(1)
    if refused:
        pytest.skip(f'SCHED_FIFO refused here ({refused})')
    first = child.pid
    assert os.sched_getscheduler(first) & ~getattr(os, 'SCHED_RESET_ON_FORK', 0) \
        == os.SCHED_FIFO
    _kill(first)
    child.call('check', None, AT_REST)                        # a new child, also FIFO
    assert child.pid != first
    assert os.sched_getscheduler(child.pid) & ~getattr(os, 'SCHED_RESET_ON_FORK', 0) \
        == os.SCHED_FIFO


def test_lists_checked_against_one_reference_share_its_a1_samples():
    """A1 samples the reference once; a new reference (or a restore) is sampled anew."""
    prep = InputPreparer()
    prep.prepare('reference', line_bytes(100 * SEC, seconds=5.0), AT_REST)
    samples = prep.a1_samples
    for table in (TABLE, TABLE[::-1], TABLE + 0.01):
        issues = prep.prepare_obstacles(obstacles_bytes(table), AT_REST)
        assert 'A1' in codes(issues) and prep.a1_samples is samples
    prep.prepare('reference', line_bytes(200 * SEC, seconds=5.0), AT_REST)
    assert prep.a1_samples is not samples and prep.a1_samples.serves(
        prep.reference, prep.reference.duration, 0.01)
