"""Slow inputs never block the control step; they are swapped in whole, or not at all."""

from __future__ import annotations

import os
import signal
import threading

from controller_rig import OBSTACLE
from controller_rig import Rig as NodeRig
import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.control.references import Line
from vfo_avoid_ros.control.state_row import FIELD_INDEX
from vfo_avoid_ros.conversion.messages import obstacles_msg, pose_msg, reference_path_msg
from vfo_avoid_ros.nodes.controller import ControllerNode

SEC = 10**9
IN_GAMMA_FIELD = FIELD_INDEX['in_gamma']
IN_GAMMA = (0.48 + 0.15, -0.3, np.pi)     # 0.15 m from obstacle 1: r < l < R


class Rig(NodeRig):
    """The controller rig of controller_rig, answering poses in Gamma by default."""

    def now(self) -> int:
        return self.now_ns()

    def answer(self, pose=IN_GAMMA) -> tuple:
        """Publish one pose stamped now; return the state row of the answer."""
        n = self.node.steps
        self.pose_pub.publish(pose_msg(self.now(), *pose, 'map'))
        self.h.spin_until(lambda: self.node.steps > n, what='the answer to a pose')
        return tuple(self.node.outputs.last.row)


def _hold(node: ControllerNode, kind: str) -> threading.Event:
    """Make the thread that prepares ``kind`` wait on the returned event before it does.

    Obstacle lists: the obstacle thread (nodes.obstacle_intake); the others: the input
    thread.
    """
    release = threading.Event()
    if kind == 'obstacles':
        parse = node.inputs.intake.parse

        def held_list(item):
            assert release.wait(30.0)
            return parse(item)

        node.inputs.intake.parse = held_list
        return release
    prepare = node.inputs.prepare

    def held(k, item):
        if k == kind:
            assert release.wait(30.0)
        return prepare(k, item)

    node.inputs.prepare = held
    return release


def test_control_continues_with_the_old_obstacles_while_new_ones_are_prepared(h):
    rig = Rig(h)
    rig.setup(rig.now())
    before = rig.answer()
    release = _hold(rig.node, 'obstacles')
    far = [[6.0 + 0.1 * k, 6.0, 0.01, 0.03] for k in range(2000)]
    moved = np.array([[5.0, 5.0, 0.1, 0.3]] + far)
    rig.obs_pub.publish(obstacles_msg(moved))
    for _ in range(5):                          # steps keep coming, with obstacle 1
        row = rig.answer()
        assert row[IN_GAMMA_FIELD] == 1.0                   # in_gamma: the old obstacle still acts
    assert len(rig.node.controller.obstacles) == 1
    release.set()
    h.spin_until(lambda: len(rig.node.controller.obstacles) == len(moved), what='the swap')
    assert rig.answer()[24] == 0.0 and before[IN_GAMMA_FIELD] == 1.0


def test_latest_obstacle_list_wins_and_a_refused_one_changes_nothing(h):
    rig = Rig(h)
    rig.setup(rig.now())
    release = _hold(rig.node, 'obstacles')
    first = np.array([[1.0, 1.0, 0.1, 0.3]])
    rig.obs_pub.publish(obstacles_msg(first))             # being parsed, held
    worker = rig.node.inputs.intake.worker
    h.spin_until(lambda: not worker.waiting, what='the worker to take it')
    for k in range(3):                                     # these queue: the last one wins
        rig.obs_pub.publish(obstacles_msg(np.array([[2.0 + k, 2.0, 0.1, 0.3]])))
        h.spin_for(0.05)
    release.set()
    h.spin_until(lambda: worker.idle, what='the worker to finish')
    assert rig.node.controller.obstacles.x.tolist() == [4.0]
    assert worker.superseded >= 1
    bad = Float64MultiArray(data=[1.0, 1.0, 0.3, 0.1])    # R < r: refused
    rig.obs_pub.publish(bad)
    h.spin_until(lambda: rig.node.refused['obstacles'] == 1, what='the refusal')
    assert rig.node.controller.obstacles.x.tolist() == [4.0]


def test_saddle_state_follows_its_obstacle_not_its_index(h):
    rig = Rig(h)
    rig.setup(rig.now())
    saddle = rig.node.controller.saddle
    rig.answer()
    assert saddle.centre == (OBSTACLE[0], OBSTACLE[1])
    kept = np.array([[3.0, 3.0, 0.1, 0.3], OBSTACLE])      # the obstacle moves to index 1
    rig.obs_pub.publish(obstacles_msg(kept))
    h.spin_until(lambda: len(rig.node.controller.obstacles) == 2, what='the swap')
    assert saddle.centre == (OBSTACLE[0], OBSTACLE[1])
    rig.obs_pub.publish(obstacles_msg(np.array([[3.0, 3.0, 0.1, 0.3]])))   # it is gone
    h.spin_until(lambda: len(rig.node.controller.obstacles) == 1, what='the swap')
    assert saddle.centre is None and not saddle.active


def test_a_rolling_window_survives_a_pause_longer_than_itself(h):
    """Resume mode: the robot waits in Gamma 1.5 s, longer than the 1 s window it got."""
    rig = Rig(h, freeze_mode='resume')
    rig.obs_pub.publish(obstacles_msg(np.array([OBSTACLE])))
    h.spin_until(lambda: rig.node.inputs.obstacles_received, what='the obstacles')
    line = Line((0.0, 0.5), 0.0, 0.05)
    t0 = rig.now()
    rig.ref_pub.publish(reference_path_msg(line, t0, 1.0, 0.02, 'map'))
    h.spin_until(lambda: rig.node.ready, what='ready')
    rig.answer((0.0, 0.5, 0.0))                            # outside Gamma: the clock runs
    rig.answer()                                           # in Gamma: held from here on
    schedule = rig.node.controller.schedule
    entered, tau_in = rig.now(), schedule.reference_time(rig.now() * 1e-9)
    while rig.now() < entered + int(1.5 * SEC):            # 1.5 s held in Gamma
        rig.answer()
        h.spin_for(0.02)
    tau = schedule.reference_time(rig.now() * 1e-9)
    # the reference clock paused (on a loaded machine an answer may come late, and the
    # clock runs from the last step to now: a fraction of the 1.5 s)
    assert tau - tau_in < 0.5
    # the source rolls its window on: 1 s of trajectory from 0.8 s on (a continuation)
    later = Line((0.04, 0.5), 0.0, 0.05)
    rig.ref_pub.publish(reference_path_msg(later, t0 + int(0.8 * SEC), 1.0, 0.02, 'map'))
    h.spin_until(lambda: rig.node.inputs.applied['reference'] == 2, what='the second window')
    assert rig.node.inputs.new_missions == 1                      # the first one only
    sample = schedule.reference.sample(schedule.reference_time(rig.now() * 1e-9))
    assert sample.x == pytest.approx(0.05 * tau, abs=0.01)  # where it paused, not 0.04
    assert sample.dx == pytest.approx(0.05, rel=0.01)       # and moving on


def test_a_different_trajectory_starts_a_new_schedule(h):
    rig = Rig(h, freeze_mode='resume')
    t0 = rig.now()
    rig.ref_pub.publish(reference_path_msg(Line((0.0, 0.5), 0.0, 0.05), t0, 5.0, 0.02,
                                           'map'))
    rig.obs_pub.publish(obstacles_msg(np.array([OBSTACLE])))
    h.spin_until(lambda: rig.node.ready, what='ready')
    for _ in range(10):
        rig.answer()
        h.spin_for(0.02)
    assert rig.node.controller.schedule.reference_time(rig.now() * 1e-9) < (
        (rig.now() - t0) * 1e-9 - 0.1)                     # paused
    rig.ref_pub.publish(reference_path_msg(Line((1.0, -1.0), 1.0, 0.05), t0, 5.0, 0.02,
                                           'map'))
    h.spin_until(lambda: rig.node.inputs.new_missions == 2, what='the new mission')
    now = rig.now()
    tau = rig.node.controller.schedule.reference_time(now * 1e-9)
    assert tau == pytest.approx((now - t0) * 1e-9, abs=1e-6)   # no pause carried


def test_the_inputs_are_prepared_in_a_child_process_that_is_replaced_if_it_dies(h):
    rig = Rig(h)
    rig.setup(rig.now())
    first = rig.node.inputs.process_pid
    assert first not in (None, os.getpid())
    os.kill(first, signal.SIGKILL)
    assert rig.answer()[IN_GAMMA_FIELD] == 1.0          # still controlling, obstacle 1 in force
    moved = np.array([OBSTACLE, [5.0, 5.0, 0.1, 0.3]])
    rig.obs_pub.publish(obstacles_msg(moved))           # the next list: a new child
    h.spin_until(lambda: len(rig.node.controller.obstacles) == 2, what='the new list applied')
    h.spin_until(lambda: rig.node.inputs.idle, what='its checks, in the child')
    assert rig.node.inputs.process_pid != first and rig.node.refused['obstacles'] == 0
    assert rig.answer()[IN_GAMMA_FIELD] == 1.0
