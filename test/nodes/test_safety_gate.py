"""nodes.safety_gate: which stop reason (and which text) keeps the law from a pose."""

from __future__ import annotations

import pytest
from vfo_avoid_ros.control.stop_reason import StopReason
from vfo_avoid_ros.nodes.pose_intake import ReceivedPose
from vfo_avoid_ros.nodes.safety_gate import Refusal, safety_gate

TIMEOUT = 0.5


def _pose(stamp: float) -> ReceivedPose:
    return ReceivedPose(stamp, 0.1, 0.2, 0.3, 0.0)


class Problem:
    """A pose-problem text that counts how often it was asked."""

    def __init__(self, text: str) -> None:
        self.text, self.asked = text, 0

    def __call__(self) -> str:
        self.asked += 1
        return self.text


def test_a_fresh_pose_with_obstacles_passes_and_the_pose_problem_is_not_asked():
    problem = Problem('poses arrive but are refused: x')
    assert safety_gate(_pose(9.8), 10.0, TIMEOUT, True, problem) is None
    assert safety_gate(_pose(10.4), 10.0, TIMEOUT, True, problem) is None   # a bit ahead
    assert problem.asked == 0


@pytest.mark.parametrize('text', ['', 'poses arrive but are refused: frame'])
def test_no_pose_is_no_pose_with_the_pose_problem(text):
    assert safety_gate(None, 10.0, TIMEOUT, True, Problem(text)) == Refusal(
        StopReason.NO_POSE, text)


def test_no_obstacle_list_stops_before_the_age_is_judged():
    problem = Problem('refused')
    assert safety_gate(_pose(0.0), 10.0, TIMEOUT, False, problem) == Refusal(
        StopReason.NO_OBSTACLES)
    assert problem.asked == 0


def test_a_stale_pose_says_its_age_unless_poses_are_refused():
    refusal = safety_gate(_pose(9.0), 10.0, TIMEOUT, True, Problem(''))
    assert refusal.reason is StopReason.STALE_POSE
    assert refusal.detail.startswith('the pose is 1.000 s old (pose timeout 0.5 s')
    refusal = safety_gate(_pose(9.0), 10.0, TIMEOUT, True, Problem('poses arrive but no'))
    assert refusal == Refusal(StopReason.STALE_POSE, 'poses arrive but no')


def test_a_stamp_ahead_of_the_node_clock_by_more_than_the_timeout_is_a_future_pose():
    refusal = safety_gate(_pose(11.0), 10.0, TIMEOUT, True, Problem('refused'))
    assert refusal.reason is StopReason.FUTURE_POSE
    assert refusal.detail.startswith('the pose stamp is 1.000 s ahead of the node clock')
