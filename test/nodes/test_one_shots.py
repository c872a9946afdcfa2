"""nodes.timers.OneShots: a node's one-shot deadlines on one shared timer."""

from __future__ import annotations

import time

from rclpy.clock import Clock, ClockType
from vfo_avoid_ros.nodes.after_step import AfterStep
from vfo_avoid_ros.nodes.command_spacing import CommandSpacing
from vfo_avoid_ros.nodes.controller import ControllerNode
from vfo_avoid_ros.nodes.markers import ObstacleMarkers
from vfo_avoid_ros.nodes.timers import OneShots

STEADY = Clock(clock_type=ClockType.STEADY_TIME)


def one_shot_timers(node):
    """Return the timers of ``node`` that belong to a OneShots."""
    return [t for t in node.timers if isinstance(getattr(t.callback, '__self__', None), OneShots)]


def test_each_callback_runs_once_in_deadline_order_and_a_cancelled_one_never(h):
    shots = OneShots(h.node, STEADY)
    ran = []
    first, second, never = (lambda: ran.append('first')), (lambda: ran.append('second')), \
        (lambda: ran.append('never'))
    shots.arm(second, 0.06)
    shots.arm(first, 0.02)
    shots.arm(never, 0.04)
    shots.cancel(never)
    assert shots.armed(first) and not shots.armed(never)
    h.spin_until(lambda: len(ran) == 2, what='both callbacks')
    h.spin_for(0.1)
    assert ran == ['first', 'second'] and shots.timer.is_canceled()


def test_arming_again_moves_the_deadline_and_a_callback_may_arm_itself(h):
    shots = OneShots(h.node, STEADY)
    ran = []

    def again() -> None:
        ran.append(time.monotonic())
        if len(ran) < 2:
            shots.arm(again, 0.01)
    start = time.monotonic()
    shots.arm(again, 10.0)
    shots.arm(again, 0.01)   # moved: not 10 s
    h.spin_until(lambda: len(ran) == 2, what='the callback twice')
    assert ran[0] - start < 5.0 and not shots.armed(again)


def test_the_users_handed_one_one_shots_share_its_timer(h):
    before = len(list(h.node.timers))
    shots = OneShots(h.node, STEADY)
    spacing = CommandSpacing(shots, lambda: None)
    AfterStep(shots, lambda: 1.0, lambda kind, prepared: None)
    ObstacleMarkers(h.node, shots, lambda: 2.0, lambda: None)
    assert len(list(h.node.timers)) == before + 2   # the shared one-shot, the markers' check
    assert one_shot_timers(h.node) == [shots.timer]
    ran = []
    spacing._run = lambda: ran.append('step')
    spacing.defer(0.01)
    h.spin_until(lambda: ran, what='the step put off')
    assert ran == ['step'] and not spacing.pending


def test_the_controller_node_makes_one_steady_one_shots_for_all_its_users(h):
    node = h.add(ControllerNode, trigger='pose')
    assert one_shot_timers(node) == [node.shots.timer]
    assert node.shots.clock.clock_type == ClockType.STEADY_TIME


def test_a_one_shots_timer_runs_on_the_clock_it_was_given(h):
    ros = OneShots(h.node, Clock(clock_type=ClockType.ROS_TIME))
    steady = OneShots(h.node, STEADY)
    assert ros.timer is not steady.timer
    assert ros.timer.clock.clock_type == ClockType.ROS_TIME
    assert steady.timer.clock.clock_type == ClockType.STEADY_TIME
