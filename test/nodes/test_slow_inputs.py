"""nodes.slow_inputs: inputs prepared in a child, put in force at the end of a step."""

from __future__ import annotations

import os
import signal
import threading
from types import SimpleNamespace

from cdr_padding import with_padding
from controller_rig import lissajous_path, OBSTACLE
from nodes_harness import HANG
import numpy as np
import pytest
from rclpy.clock import Clock, ClockType
from rclpy.serialization import serialize_message
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.config.schema import replace
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.conversion.messages import obstacles_msg
from vfo_avoid_ros.nodes import after_step, qos
from vfo_avoid_ros.nodes.input_worker import InputWorker
from vfo_avoid_ros.nodes.slow_inputs import SlowInputs
from vfo_avoid_ros.nodes.timers import OneShots
from visualization_msgs.msg import MarkerArray

#: one control period a second: an input within 0.5 s of a step's end goes in at once,
#: steps count as running for 1.5 s (nodes.after_step)
SLOW = replace(ControllerParams(), control_rate=1.0)


@pytest.fixture
def inputs(h):
    """Yield SlowInputs on the harness node (law: a VfoController with SLOW)."""
    made = SlowInputs(h.node, VfoController(SLOW),
                      OneShots(h.node, Clock(clock_type=ClockType.STEADY_TIME)), lambda: SLOW,
                      lambda: 10.0, lambda: 'map', lambda: None)
    yield made
    made.stop()


def _obstacles(rows) -> bytes:
    return serialize_message(obstacles_msg(np.array(rows, dtype=float).reshape(-1, 4)))


def test_while_no_step_runs_a_prepared_input_goes_in_at_once(h, inputs):
    assert not inputs.ready and inputs.idle
    inputs.submit('obstacles', _obstacles(OBSTACLE))
    inputs.submit('reference', serialize_message(lissajous_path(0)))
    h.spin_until(lambda: inputs.ready, what='both inputs in force')
    h.spin_until(lambda: inputs.idle, what='the checks of the list')   # they follow it
    assert inputs.applied == {'obstacles': 1, 'reference': 1}
    assert inputs.reference_frame == 'map' and inputs.new_missions == 1
    assert inputs.process_pid is not None


def test_late_in_a_period_an_input_waits_for_the_next_step(h, inputs, monkeypatch):
    now = [100.0]
    monkeypatch.setattr(after_step, 'time', SimpleNamespace(monotonic=lambda: now[0]))
    inputs.submit('obstacles', _obstacles(OBSTACLE))
    h.spin_until(lambda: inputs.obstacles_received, what='the first list')
    inputs.end_of_step()                            # a step ran ...
    now[0] += 0.5 * (after_step.SLACK + after_step.STEP_WAIT)   # ... past its slack
    inputs.submit('obstacles', _obstacles([OBSTACLE, [5.0, 5.0, 0.1, 0.3]]))
    h.spin_until(lambda: inputs.intake.idle, what='the preparation')
    h.spin_for(0.3)
    assert inputs.applied['obstacles'] == 1 and not inputs.idle   # waiting for a step
    inputs.end_of_step()
    assert inputs.applied['obstacles'] == 2
    stages = inputs.timing.stages['obstacles']
    assert stages['waited'] >= 0.3


def test_in_the_slack_after_a_step_an_input_goes_in_at_once(h, inputs, monkeypatch):
    now = [100.0]   # the steps' time stands still: the input comes right after a step
    monkeypatch.setattr(after_step, 'time', SimpleNamespace(monotonic=lambda: now[0]))
    inputs.submit('obstacles', _obstacles(OBSTACLE))
    h.spin_until(lambda: inputs.obstacles_received, what='the first list')
    inputs.end_of_step()
    inputs.submit('obstacles', _obstacles([OBSTACLE, [5.0, 5.0, 0.1, 0.3]]))
    h.spin_until(lambda: inputs.applied['obstacles'] == 2, what='the second list')
    # put in force as it was handed over: not after the step wait (1.5 s) of the timer
    assert inputs.timing.stages['obstacles']['waited'] < 1.0


def test_a_list_is_in_force_before_the_child_checks_it_and_the_report_follows(h, inputs):
    """The child is off a list's path to in force; its checks come after (A3 here)."""
    release, prepare = threading.Event(), inputs.prepare

    def held(kind, item):
        if kind == 'obstacles':
            assert release.wait(HANG)
        return prepare(kind, item)

    inputs.prepare = held
    overlapping = [[0.0, 0.0, 0.1, 0.3], [0.2, 0.0, 0.1, 0.3]]
    data = _obstacles(overlapping)
    inputs.submit('obstacles', data)
    h.spin_until(lambda: inputs.obstacles_received, what='the list in force')
    assert inputs.in_force('obstacles') == data and inputs.scene_issues == []
    release.set()
    h.spin_until(lambda: inputs.idle, what='its checks')
    assert 'A3' in [issue.code for issue in inputs.scene_issues]
    assert inputs.refused['obstacles'] == 0


def test_failed_checks_of_a_list_in_force_are_no_refusal(h, inputs, capfd):
    def failing(kind, item):
        raise RuntimeError('the child is gone')

    inputs.prepare = failing
    inputs.submit('obstacles', _obstacles(OBSTACLE))
    h.spin_until(lambda: inputs.obstacles_received and inputs.idle, what='the list')
    assert inputs.refused['obstacles'] == 0 and inputs.applied['obstacles'] == 1
    assert 'the scene checks of the obstacle list in force failed' in capfd.readouterr().err


def test_the_list_in_force_sent_again_behind_another_one_is_the_latest_and_wins(h, inputs):
    """A, then B (being parsed), then A again: A ends in force, not B (latest wins)."""
    first, second = _obstacles(OBSTACLE), _obstacles([[5.0, 5.0, 0.1, 0.3]])
    inputs.submit('obstacles', first)
    h.spin_until(lambda: inputs.idle, what='the first list')
    release, parse = threading.Event(), inputs.intake.parse

    def held(item):
        assert release.wait(HANG)
        return parse(item)

    inputs.intake.parse = held
    inputs.submit('obstacles', second)
    h.spin_until(lambda: not inputs.intake.worker.waiting, what='the second being parsed')
    inputs.submit('obstacles', first)   # equal to the list in force, but B is on its way
    assert inputs.unchanged['obstacles'] == 0
    release.set()
    h.spin_until(lambda: inputs.idle, what='both lists')
    assert inputs.in_force('obstacles') == first and inputs.applied['obstacles'] == 3


def test_the_list_in_force_is_not_prepared_again_and_a_refused_one_changes_nothing(h, inputs):
    table = _obstacles(OBSTACLE)
    inputs.submit('obstacles', table)
    h.spin_until(lambda: inputs.obstacles_received, what='the list')
    prepared = inputs.intake.worker.prepared
    inputs.submit('obstacles', table)
    inputs.submit('obstacles', with_padding(table, 0xAB))   # serialized again: same values
    assert inputs.unchanged['obstacles'] == 2 and inputs.intake.worker.prepared == prepared
    inputs.submit('obstacles', _obstacles([0.5, 0.5, 0.3, 0.1]))   # R < r
    h.spin_until(lambda: inputs.refused['obstacles'] == 1, what='the refusal')
    assert inputs.applied['obstacles'] == 1


def test_where_the_time_to_in_force_went_is_kept_per_kind(h, inputs):
    inputs.submit('obstacles', _obstacles(OBSTACLE))
    h.spin_until(lambda: inputs.obstacles_received, what='the list')
    stages = inputs.timing.stages['obstacles']
    assert list(stages) == ['queued', 'parsed', 'tree', 'handed', 'waited', 'swap']
    assert sum(stages.values()) == pytest.approx(inputs.timing.seconds['obstacles'])
    report = inputs.timing.values()
    assert report['obstacles_in_force_stages'].startswith('queued ')
    assert report['reference_in_force_stages'] == '' and np.isnan(
        report['reference_in_force_s'])


def test_a_kind_is_pending_while_it_waits_is_prepared_or_waits_to_be_applied(h):
    gate, done = threading.Event(), []

    def prepare(kind, msg):
        assert gate.wait(HANG)
        return msg

    worker = InputWorker(h.node, prepare, lambda kind, result: done.append(kind),
                         lambda kind, err: None)
    try:
        assert not worker.pending('obstacles')
        worker.submit('obstacles', 1)
        worker.submit('reference', 2)
        assert worker.pending('obstacles') and worker.pending('reference')   # begun, waits
        gate.set()
        h.spin_until(lambda: len(done) == 2, what='both applied')
        assert not worker.pending('obstacles') and not worker.pending('reference')
    finally:
        worker.stop()


def test_markers_and_checks_are_begun_only_when_no_input_waits(h):
    gate, begun = threading.Event(), []

    def prepare(kind, msg):
        begun.append(kind)
        gate.wait(HANG)
        return msg

    done = []
    worker = InputWorker(h.node, prepare, lambda kind, result: done.append(kind),
                         lambda kind, err: None, later=('markers', 'check'))
    try:
        worker.submit('obstacles', 1)                 # begun at once, held at the gate
        h.spin_until(lambda: begun == ['obstacles'], what='the first list begun')
        worker.submit('markers', 2)
        worker.submit('check', 3)
        worker.submit('reference', 4)
        gate.set()
        h.spin_until(lambda: worker.idle and len(done) == 4, what='all four')
        assert begun == ['obstacles', 'reference', 'markers', 'check']
    finally:
        gate.set()
        worker.stop()


def _disks(markers) -> int:
    """Return the collision disks drawn in a MarkerArray (points of ns 'obstacle_r')."""
    return sum(len(m.points) for m in markers.markers if m.ns == 'obstacle_r')


def test_markers_are_built_apart_and_never_hold_an_input_back(h, inputs, monkeypatch):
    """A list that comes while the markers' child is held is in force all the same.

    The markers' child is not the input process and stays at normal scheduling, fed the
    table in force (nodes.marker_pipeline); the newest list's markers follow once it runs.
    The child is stopped (SIGSTOP) while the second list comes: the markers' build is
    held as long as the test needs, whatever the machine's speed.
    """
    got = h.collect(MarkerArray, 'obstacle_markers', qos.LATCHED)
    h.spin_until(lambda: h.matched(inputs.markers.publisher), what='the markers listener')
    published = []   # the lists in force when each markers message went out
    publish = inputs.markers.publish
    monkeypatch.setattr(inputs.markers, 'publish', lambda markers: (
        published.append(inputs.applied['obstacles']), publish(markers)))
    rng = np.random.default_rng(5)
    big = np.column_stack([rng.uniform(-50.0, 50.0, (10_000, 2)),
                           rng.choice([0.05, 0.1], 10_000), rng.choice([0.3, 0.4], 10_000)])
    inputs.submit('obstacles', _obstacles(big))
    h.spin_until(lambda: published and got, timeout=60.0, what="the large list's markers")
    assert published == [1] and _disks(got[-1]) == 10_000
    markers_pid = inputs.markers.process_pid
    assert markers_pid not in (None, inputs.process_pid)
    os.kill(markers_pid, signal.SIGSTOP)
    try:
        inputs.submit('obstacles', _obstacles([OBSTACLE, [5.0, 5.0, 0.1, 0.3]]))
        h.spin_until(lambda: inputs.applied['obstacles'] == 2, what='the second list in force')
        assert published == [1]   # its markers wait for the held child, the list did not
    finally:
        os.kill(markers_pid, signal.SIGCONT)
    h.spin_until(lambda: got and _disks(got[-1]) == 2, timeout=60.0,
                 what="the newest list's markers")
    assert published[-1] == 2
    assert os.sched_getscheduler(inputs.markers.process_pid) == os.SCHED_OTHER
