"""Issue 25 in the controller node: never late on a busy computer (behaviour, not time).

Newest pose only, command spacing, inputs in force at once, large inputs refused from
their header, the stall's log line.
"""

from __future__ import annotations

import math

from controller_rig import lissajous_path, Rig
from geometry_msgs.msg import PoseStamped
from nodes_harness import HANG
import numpy as np
import pytest
from vfo_avoid_ros.control.state_row import FIELD_INDEX
from vfo_avoid_ros.conversion.messages import obstacles_msg, pose_msg, state_from_msg
from vfo_avoid_ros.nodes.command_spacing import MIN_SPACING

QUEUED = 10   # the pose subscription's depth (nodes.qos.SENSOR)
#: poses sent right after an answer until one is put off by the spacing
ATTEMPTS = 20


def _queue_poses(rig: Rig, h) -> list:
    """Publish QUEUED poses while the controller is not spun; return their x."""
    seen = h.collect(PoseStamped, 'pose')
    h.spin_until(lambda: rig.pose_pub.get_subscription_count() >= 2, what='a second listener')
    h.executor.remove_node(rig.node)
    xs = [0.01 * k for k in range(QUEUED)]
    for x in xs:
        rig.pose_pub.publish(pose_msg(rig.now_ns(), x, 0.1, 0.0, 'map'))
    # the helper's listener got all of them: so has the controller's reader
    h.spin_until(lambda: len(seen) >= QUEUED, what='the poses at the second listener')
    h.executor.add_node(rig.node)
    return xs


@pytest.mark.parametrize('trigger', ['pose', 'timer'])
def test_queued_poses_give_one_command_from_the_newest_and_the_rest_are_counted(h, trigger):
    rig = Rig(h, trigger=trigger)
    rig.setup(rig.now_ns())
    if trigger == 'timer':
        rig.node.control_timer.timer.cancel()   # no tick while the poses queue up
    sent = len(rig.wheels)
    xs = _queue_poses(rig, h)
    steps = rig.node.steps
    if trigger == 'timer':
        rig.node.control_timer.timer.reset()
    h.spin_until(lambda: rig.node.steps > steps, what='the command')
    if trigger == 'pose':
        h.spin_for(0.2)   # (less than the pose timeout: no watchdog zeros)
        assert rig.node.steps == steps + 1   # exactly one command, not one per pose
    x = FIELD_INDEX['x']

    def with_pose() -> list:   # (the 'timer' trigger sent zeros without a pose before)
        rows = (state_from_msg(m) for m in rig.states[sent:])
        return [row[x] for row in rows if not math.isnan(row[x])]

    h.spin_until(with_pose, what='the command at the listener')
    assert with_pose()[0] == pytest.approx(xs[-1])   # from the newest
    assert rig.node.stats.dropped_poses == QUEUED - 1
    assert rig.node.status()['dropped_poses_minute'] == QUEUED - 1


def test_no_two_commands_closer_than_half_a_period(h):
    """'pose' trigger: a pose right after a command is stepped once the spacing is over."""
    rig = Rig(h)
    rig.setup(rig.now_ns())
    rig.step(rig.now_ns(), 0.0, 0.1, 0.0)
    sent = [rig.node.spacing.last_sent]
    # each pose sent at once after the answer; on a loaded machine one may still come
    # after the spacing (the answer's way back and the next pose's way in), so up to a few
    for _ in range(ATTEMPTS):
        rig.step(rig.now_ns(), 0.0, 0.1, 0.0)
        sent.append(rig.node.spacing.last_sent)
        if rig.node.spacing.deferred:
            break
    half = MIN_SPACING / rig.node.params.value.control_rate
    assert all(b - a >= half for a, b in zip(sent, sent[1:]))
    assert rig.node.spacing.deferred >= 1
    assert rig.node.status()['commands_deferred'] == rig.node.spacing.deferred


def test_the_input_process_is_warm_before_the_node_spins_and_the_first_inputs_go_in_at_once(h):
    rig = Rig(h)
    pid = rig.node.inputs.process_pid
    assert pid is not None   # started (and warmed) while the node was built
    h.spin_until(lambda: h.matched(rig.ref_pub) and h.matched(rig.obs_pub),
                 what='the input subscriptions')
    rig.ref_pub.publish(lissajous_path(rig.now_ns()))
    rig.obs_pub.publish(obstacles_msg(np.array([[0.48, -0.3, 0.1, 0.3]])))
    spins = 0
    while not rig.node.ready:
        assert spins < 20, 'the first inputs took more than 20 executor wakes'
        h.executor.spin_once(timeout_sec=HANG)
        spins += 1
    assert rig.node.inputs.process_pid == pid   # the first input started no process
    status = rig.node.status()
    assert 0.0 <= status['reference_in_force_s'] < HANG
    assert 0.0 <= status['obstacles_in_force_s'] < HANG


def test_inputs_above_their_caps_are_refused_unparsed_with_an_error(h, capfd):
    rig = Rig(h, max_path_poses=50, max_obstacles=2)
    inputs = rig.node.inputs
    rig.ref_pub.publish(lissajous_path(rig.now_ns()))              # 1001 poses
    rig.obs_pub.publish(obstacles_msg(np.zeros((3, 4)) + 0.5))       # 3 rows
    h.spin_until(lambda: inputs.refused['reference'] and inputs.refused['obstacles'],
                 what='the refusals')
    assert inputs.worker.prepared == inputs.intake.worker.prepared == 0   # never parsed
    assert not inputs.applied
    err = capfd.readouterr().err
    assert 'a Path of 1001 poses, more than max_path_poses (50)' in err
    assert 'an obstacle list of 3 rows, more than max_obstacles (2)' in err
    rig.ref_pub.publish(lissajous_path(rig.now_ns(), horizon=0.5))   # 26 poses
    rig.obs_pub.publish(obstacles_msg(np.array([[0.48, -0.3, 0.1, 0.3]] * 2)))
    h.spin_until(lambda: rig.node.ready, what='inputs under the caps')


def test_a_gap_over_two_periods_is_logged_with_what_the_node_did(h, capfd):
    rig = Rig(h)
    rig.setup(rig.now_ns())
    rig.step(rig.now_ns(), 0.0, 0.1, 0.0)
    h.spin_for(0.1)   # more than two periods (44 ms) without a pose
    rig.step(rig.now_ns(), 0.0, 0.1, 0.0)
    err = capfd.readouterr().err
    assert 'no fresh command for' in err and '(more than 2 periods); meanwhile: ' in err
    assert 'outside the node code' in err
    assert rig.node.status()['largest_gap_minute_s'] >= 0.1


def test_the_input_and_middleware_threads_run_below_the_control_thread(h, monkeypatch):
    """Neither the input threads (the interpreter lock) nor DDS (the poses) wait off-CPU.

    At normal scheduling either could keep the control thread waiting while other
    processes run: both run one level below. The input process shares no lock: two
    levels below, its work comes after theirs, before the machine's normal processes.
    The markers' thread and child stay at normal scheduling (nodes.marker_pipeline): a
    viewer's markers never run ahead of the machine's other programs.
    """
    from vfo_avoid_ros.nodes import runtime

    calls = []
    monkeypatch.setattr(runtime.os, 'sched_setscheduler',
                        lambda tid, policy, param: calls.append((tid, param.sched_priority)))
    node = Rig(h, realtime_priority=30).node
    assert node.take_realtime_priority() is True
    dds = runtime.middleware_threads()
    assert dds, 'the rmw (Fast DDS) names its threads dds.*'
    assert calls == ([(0, 30)] + [(t, 29) for t in node.inputs.thread_ids]
                     + [(t, 29) for t in dds]
                     + [(node.inputs.process_pid, 28)])
    calls.clear()
    assert Rig(h, realtime_priority=0).node.take_realtime_priority() is False
    assert not calls


def test_the_middleware_threads_are_found_by_name(tmp_path):
    """Fast DDS names its threads dds.*; the others (Python's, numpy's) are left alone."""
    from vfo_avoid_ros.nodes.runtime import middleware_threads

    for tid, name in ((11, 'python'), (12, 'dds.udp.7400'), (13, 'dds.shm.wdog'),
                      (14, 'dds.ev.0'), (15, 'python3')):
        (tmp_path / str(tid)).mkdir()
        (tmp_path / str(tid) / 'comm').write_text(name + '\n')
    (tmp_path / '16').mkdir()   # a thread that ended while the list was read: no comm
    assert middleware_threads(tmp_path) == [12, 13, 14]
    assert middleware_threads(tmp_path / 'missing') == []


def test_the_shared_memory_transport_is_named_under_realtime_priority(monkeypatch):
    """Fast DDS's shared memory stalled every publication on a busy machine: it is told."""
    from vfo_avoid_ros.nodes import runtime

    class Logger:

        def __init__(self):
            self.warnings = []

        def warning(self, text):
            self.warnings.append(text)

        def info(self, text):
            pass

    monkeypatch.setattr(runtime.os, 'sched_setscheduler', lambda tid, policy, param: None)
    for names, told in (({7: 'dds.udp.7400', 8: 'dds.shm.7400', 9: 'dds.shm.wdog'}, True),
                        ({7: 'dds.udp.7400', 8: 'dds.ev.0', 9: 'python'}, False)):
        monkeypatch.setattr(runtime, '_thread_names', lambda task_dir, names=names: names)
        logger = Logger()
        assert runtime.take_realtime_priority(logger, 30) is True
        assert (runtime.SHARED_MEMORY_WARNING in logger.warnings) is told
        assert runtime.middleware_threads(prefix=runtime.SHARED_MEMORY_THREAD_PREFIX) == (
            [8, 9] if told else [])
    logger = Logger()
    assert runtime.take_realtime_priority(logger, 0) is False and not logger.warnings
