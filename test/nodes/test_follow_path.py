"""The controller's FollowPath action server end to end, with an rclpy ActionClient.

The controller and the drive emulator run in lockstep simulated time (the emulator owns
/clock); the tests skip where nav2_msgs is missing.
"""

from __future__ import annotations

import math
from typing import Any, List

from action_msgs.msg import GoalStatus
from nodes_harness import NO_LOCKSTEP_TIMEOUT
import numpy as np
import pytest
from rclpy.action import ActionClient
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.conversion.messages import obstacles_msg, path_msg
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.controller import ControllerNode
from vfo_avoid_ros.nodes.drive_emulator import EmulatorNode
from vfo_avoid_ros.nodes.follow_path import Ending

action = pytest.importorskip(
    'nav2_msgs.action', reason='nav2_msgs is not installed (apt ros-jazzy-nav2-msgs, or the '
    'wheel in ../shared/wheels): the FollowPath server does not exist without it')
FollowPath = action.FollowPath

#: far from every path of these tests [x, y, r, R]
FAR = [5.0, 5.0, 0.05, 0.3]
#: a goal's Path starts this long after it is sent [ns of simulated time]
LEAD = 2_000_000_000


class Rig:
    """The controller, the emulator (lockstep), an obstacle list and a FollowPath client."""

    def __init__(self, h: Any, obstacle: List[float] = FAR, **params: Any) -> None:
        self.h = h
        params.setdefault('path_speed', 0.1)
        # as config/robot.yaml: without the rest hold the paper's law turns at the final
        # point (the MTV3 drive's 22 ms delay takes the robot ~3 mm past it, and the law
        # turns to face that error: 0.2 to 1.3 rad off at rest), and a goal ends with
        # NO_VALID_CONTROL; with it the robot turns on the spot to the final heading and the
        # goal succeeds within the default goal_tolerance_xy / goal_tolerance_yaw
        params.setdefault('rest_hold', True)
        self.controller = h.add(ControllerNode, use_sim_time=True, trigger='pose', **params)
        h.node.create_publisher(Float64MultiArray, 'obstacles', qos.LATCHED).publish(
            obstacles_msg(np.array([obstacle])))
        self.wheels = h.collect(Float64MultiArray, 'wheel_velocities')
        self.emulator = h.add(EmulatorNode, clock_mode='lockstep', frame_loss=0.0,
                              lockstep_timeout=NO_LOCKSTEP_TIMEOUT,
                              initial_pose=[0.0, 0.0, 0.0])
        self.client = ActionClient(h.node, FollowPath, 'follow_path')
        h.spin_until(lambda: self.client.server_is_ready()
                     and self.controller.inputs.obstacles_received
                     and self.controller.intake.latest is not None,
                     what='the FollowPath server, the obstacles and a pose')
        self.feedback: List[Any] = []

    def send(self, x: List[float], y: List[float]) -> Any:
        """Send an untimed Path (every pose stamp zero); return the goal's handle.

        Its header stamp, where it starts, is LEAD ahead: lockstep time runs on while the
        Path is prepared (wall-clock time), and a Path that started long before it came in
        force would be tracked from a point far along it.
        """
        start = self.controller.get_clock().now().nanoseconds + LEAD
        goal = FollowPath.Goal(path=path_msg([0] * len(x), x, y, [0.0] * len(x), 'map',
                                             header_ns=start))
        sent = self.client.send_goal_async(
            goal, feedback_callback=lambda msg: self.feedback.append(msg.feedback))
        self.h.spin_until(sent.done, what='the goal response')
        handle = sent.result()
        assert handle.accepted
        return handle

    def result(self, handle: Any) -> Any:
        """Spin until the goal's result; return (status, FollowPath.Result)."""
        future = handle.get_result_async()
        self.h.spin_until(future.done, timeout=60.0, what='the result')
        return future.result().status, future.result().result

    def moving(self) -> bool:
        return bool(self.feedback) and self.feedback[-1].speed > 0.05

    def position(self) -> tuple:
        pose = self.controller.intake.latest
        return pose.x, pose.y


def test_a_short_untimed_path_succeeds_with_feedback(h):
    rig = Rig(h)
    # the feedback timer runs only while a goal is followed (an idle one would wake the
    # control thread's executor at the feedback rate for nothing)
    assert not rig.controller.follow_path.feedback_running
    handle = rig.send([0.0, 0.1, 0.2, 0.3], [0.0] * 4)
    h.spin_until(lambda: rig.feedback, what='feedback')
    assert rig.controller.follow_path.feedback_running
    status, result = rig.result(handle)
    assert status == GoalStatus.STATUS_SUCCEEDED
    assert result.error_code == FollowPath.Result.NONE, result.error_msg
    x, y = rig.position()
    assert math.hypot(x - 0.3, y) <= 0.01
    # the true heading at rest is the path's final heading (0) within goal_tolerance_yaw
    assert abs(rig.emulator.drive.pose[2]) <= rig.controller.params.value.goal_tolerance_yaw
    # feedback at 10 Hz of simulated time over a run of about 3.5 s: along the path, the
    # distance shrinks from 0.3 m to the goal; the speed (of the commands) rises from rest
    # above path_speed's 0.1 m/s at times (the law catches up with the reference)
    assert len(rig.feedback) >= 20
    distances = [f.distance_to_goal for f in rig.feedback]
    assert distances[0] == pytest.approx(0.3, abs=0.02) and distances[-1] < 0.02
    assert np.all(np.diff(distances) < 0.005)
    speeds = [f.speed for f in rig.feedback]
    assert 0.08 < max(speeds) < 0.3 and abs(speeds[0]) < 0.05
    assert rig.controller.follow_path.finished[Ending.SUCCEEDED] == 1
    assert not rig.controller.follow_path.feedback_running


@pytest.mark.parametrize('x, y, why', [
    ([0.0, 0.1, math.nan], [0.0, 0.0, 0.0], 'path pose 2'),
    ([0.0, 0.3, 0.1], [0.0, 0.0, 0.0], 'cusp'),
], ids=['nan', 'cusp'])
def test_a_refused_path_is_invalid_path_and_the_robot_stays(h, x, y, why):
    rig = Rig(h)
    status, result = rig.result(rig.send(x, y))
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == FollowPath.Result.INVALID_PATH
    assert why in result.error_msg
    assert rig.controller.inputs.reference is None
    assert all(m.data.tolist() == [0.0, 0.0] for m in rig.wheels)


def test_a_new_goal_preempts_the_one_being_followed(h):
    rig = Rig(h)
    first = rig.send([0.0, 0.5, 1.0], [0.0] * 3)
    # the first goal is followed (feedback comes), the robot just leaving its start
    h.spin_until(lambda: len(rig.feedback) >= 2, what='feedback on the first goal')
    x, y = rig.position()
    second = rig.send([x, x + 0.1, x + 0.2], [y] * 3)
    status, result = rig.result(first)
    assert status == GoalStatus.STATUS_ABORTED
    assert 'preempted' in result.error_msg
    assert rig.controller.follow_path.feedback_running   # the second goal's
    status, result = rig.result(second)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.error_msg
    assert not rig.controller.follow_path.feedback_running
    x_end, y_end = rig.position()
    assert math.hypot(x_end - (x + 0.2), y_end - y) <= 0.01


def test_cancel_sends_zeros_at_once_and_stops_tracking(h):
    rig = Rig(h)
    handle = rig.send([0.0, 0.5, 1.0], [0.0] * 3)
    h.spin_until(rig.moving, what='the robot moving')
    cancel = handle.cancel_goal_async()
    h.spin_until(cancel.done, what='the cancel response')
    assert len(cancel.result().goals_canceling) == 1
    # the zero command was published (and acknowledged) in the cancel callback, before
    # the response: the last command received is zeros
    h.spin_for(0.05)
    after = len(rig.wheels)
    assert rig.wheels[-1].data.tolist() == [0.0, 0.0]
    status, _ = rig.result(handle)
    assert status == GoalStatus.STATUS_CANCELED
    # and tracking stopped: the law sends zeros (no reference) from then on
    h.spin_until(lambda: len(rig.wheels) > after + 20, what='commands after the cancel')
    assert all(m.data.tolist() == [0.0, 0.0] for m in rig.wheels[after:])
    assert rig.controller.inputs.reference is None


def test_an_obstacle_on_the_goal_fails_to_make_progress(h):
    """The robot rests at the rim of the obstacle's zone; the reference waits inside it."""
    rig = Rig(h, obstacle=[0.4, 0.0, 0.05, 0.15], progress_timeout=2.0,
              progress_distance=0.05,
              rest_hold=False)   # the paper's law rests at the rim: the deadlock to report
    status, result = rig.result(rig.send([0.0, 0.2, 0.4], [0.0] * 3))
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == FollowPath.Result.FAILED_TO_MAKE_PROGRESS
    assert 'no progress' in result.error_msg
    x, _ = rig.position()
    assert x < 0.4 - 0.05   # outside the obstacle, short of the goal
    assert rig.controller.inputs.reference is None   # it stopped


def test_an_empty_server_name_disables_the_server(h):
    assert h.add(ControllerNode, follow_path_action='').follow_path is None


def test_the_server_name_is_a_parameter(h):
    renamed = h.add(ControllerNode, follow_path_action='fp')
    client = ActionClient(h.node, FollowPath, 'fp')
    h.spin_until(client.server_is_ready, what='the renamed server')
    assert renamed.follow_path is not None


def test_goals_are_served_under_a_multithreaded_executor(h):
    """The server's callbacks and its timer share the node's default (exclusive) group."""
    h.executor.remove_node(h.node)
    h.executor.shutdown()
    h.executor = MultiThreadedExecutor(num_threads=4, context=h.context)
    h.executor.add_node(h.node)
    rig = Rig(h)
    status, result = rig.result(rig.send([0.0, 0.1, 0.2], [0.0] * 3))
    assert status == GoalStatus.STATUS_SUCCEEDED, result.error_msg
    assert rig.feedback


def test_no_command_from_the_law_for_the_time_limit_exceeds_patience(h):
    """The camera freezes (the emulator repeats its last pose): stale poses, zeros."""
    rig = Rig(h, follow_path_time_limit=1.0)
    handle = rig.send([0.0, 0.5, 1.0], [0.0] * 3)
    h.spin_until(rig.moving, what='the robot moving')
    rig.emulator.set_parameters([Parameter('pose_freeze', value=True)])
    status, result = rig.result(handle)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == FollowPath.Result.PATIENCE_EXCEEDED
    assert 'no command' in result.error_msg


def test_a_goal_not_done_by_the_time_limit_after_the_paths_end_times_out(h):
    """The deadlock of the obstacle on the goal, the progress monitor patient."""
    rig = Rig(h, obstacle=[0.4, 0.0, 0.05, 0.15], progress_timeout=1000.0,
              follow_path_time_limit=1.0,
              rest_hold=False)   # the paper's law rests at the rim: the deadlock to report
    status, result = rig.result(rig.send([0.0, 0.2, 0.4], [0.0] * 3))
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == FollowPath.Result.CONTROLLER_TIMED_OUT
    assert "past the path's scheduled end" in result.error_msg
