"""nodes.obstacle_intake: a list parsed in the controller's own thread, its tree built."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.apf import TREE_MIN
from vfo_avoid_ros.conversion.messages import InvalidMessageError, obstacles_msg
from vfo_avoid_ros.nodes.input_prep import parse_obstacles, Situation, Stages
from vfo_avoid_ros.nodes.obstacle_intake import ObstacleIntake

AT = Situation(ControllerParams(robot_radius=0.1), position=(0.0, 0.0), now_ns=5 * 10**9)


def _bytes(rows) -> bytes:
    return serialize_message(obstacles_msg(np.asarray(rows, dtype=float)))


def _field(n: int) -> np.ndarray:
    k = np.arange(n, dtype=float)
    return np.column_stack([k, -k, np.full(n, 0.05), np.full(n, 0.3)])


def test_a_long_list_is_parsed_with_its_tree_and_its_stages():
    sent = _bytes(_field(TREE_MIN))
    data, result, stages = ObstacleIntake.parse((sent, AT, Stages()))
    expected = _field(TREE_MIN) + [0.0, 0.0, 0.1, 0.1]   # r and R grown by robot_radius
    np.testing.assert_allclose(result.obstacles.as_array(), expected)
    assert result.obstacles._tree is not None   # no control step builds it
    assert list(stages.seconds) == ['queued', 'parsed', 'tree']
    assert result.received == 5.0 and data is sent


def test_a_short_list_needs_no_tree():
    _, result, _ = ObstacleIntake.parse((_bytes(_field(3)), AT, Stages()))
    assert result.obstacles._tree is None and result.obstacles.around(0.0, 0.0, 0.1) is None


def test_the_thread_hands_the_latest_list_over_and_refuses_a_bad_one(h):
    took, refused = [], []
    intake = ObstacleIntake(h.node, lambda kind, prepared: took.append((kind, prepared)),
                            lambda kind, err: refused.append((kind, err)))
    try:
        assert intake.thread_id not in (0, threading.get_native_id())
        intake.submit((_bytes(_field(2)), AT, Stages()))
        h.spin_until(lambda: took and intake.idle, what='the list')
        assert took[0][0] == 'obstacles' and len(took[0][1][1].obstacles) == 2
        intake.submit((_bytes([[0.0, 0.0, 0.3, 0.1]]), AT, Stages()))   # R < r
        h.spin_until(lambda: refused, what='the refusal')
        assert refused[0][0] == 'obstacles'
        assert isinstance(refused[0][1], InvalidMessageError) and len(took) == 1
    finally:
        intake.stop()


@pytest.mark.parametrize('now_ns', [None, 5 * 10**9])
def test_velocities_need_the_arrival_time(now_ns):
    rows = np.array([[1.0, 1.0, 0.05, 0.3, 0.2, 0.0]])
    msg = obstacles_msg(rows)
    at = Situation(ControllerParams(), now_ns=now_ns)
    result = parse_obstacles(serialize_message(msg), at)
    assert (result.velocity is None) == (now_ns is None)
