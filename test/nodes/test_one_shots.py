"""nodes.timers.one_shots: a node's one-shot deadlines on one shared timer."""

from __future__ import annotations

import time

from rclpy.clock import Clock, ClockType
from vfo_avoid_ros.nodes.after_step import AfterStep
from vfo_avoid_ros.nodes.command_spacing import CommandSpacing
from vfo_avoid_ros.nodes.markers import ObstacleMarkers
from vfo_avoid_ros.nodes.timers import one_shots, OneShots

STEADY = Clock(clock_type=ClockType.STEADY_TIME)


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


def test_the_controllers_one_shots_share_one_timer(h):
    before = len(list(h.node.timers))
    spacing = CommandSpacing(h.node, STEADY, lambda: None)
    AfterStep(h.node, STEADY, lambda: 1.0, lambda kind, prepared: None)
    ObstacleMarkers(h.node, STEADY, lambda: 2.0, lambda: None)
    assert len(list(h.node.timers)) == before + 2   # the shared one-shot, the markers' check
    assert one_shots(h.node, STEADY).timer in h.node.timers
    ran = []
    spacing._run = lambda: ran.append('step')
    spacing.defer(0.01)
    h.spin_until(lambda: ran, what='the step put off')
    assert ran == ['step'] and not spacing.pending


def test_a_destroyed_shared_timer_is_made_anew(h):
    shots = one_shots(h.node, STEADY)
    assert one_shots(h.node, STEADY) is shots
    h.node.destroy_timer(shots.timer)
    assert one_shots(h.node, STEADY) is not shots


def test_each_clock_type_has_its_own_shared_timer(h):
    from rclpy.clock import Clock, ClockType

    steady = one_shots(h.node, STEADY)
    ros = one_shots(h.node, Clock(clock_type=ClockType.ROS_TIME))
    assert ros is not steady
    assert one_shots(h.node, STEADY) is steady   # not replaced by the other clock's
    assert one_shots(h.node, Clock(clock_type=ClockType.ROS_TIME)) is ros
