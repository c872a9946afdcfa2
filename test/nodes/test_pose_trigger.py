"""nodes.pose_trigger: which pose a step runs on, for the 'pose' and the 'timer' trigger."""

from __future__ import annotations

import math
import time

from geometry_msgs.msg import PoseStamped
import pytest
from rclpy.clock import Clock, ClockType
from vfo_avoid_ros.config.nodes import ControllerNodeParams
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.conversion.messages import pose_msg, stamp_seconds
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.command_spacing import CommandSpacing
from vfo_avoid_ros.nodes.loop_stats import LoopStatistics
from vfo_avoid_ros.nodes.pose_intake import POSE_TOPICS, PoseIntake
from vfo_avoid_ros.nodes.pose_trigger import PoseTrigger
from vfo_avoid_ros.nodes.timers import OneShots, period_ns

#: long enough that the watchdog never fires by itself in these tests [s]
LONG = 600.0


class Rig:
    """A PoseTrigger on the harness node; the steps and refusals it asks for are kept."""

    def __init__(self, h, on_each_pose: bool) -> None:
        self.h = h
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.intake, self.stats = PoseIntake(POSE_TOPICS['pose'][2]), LoopStatistics()
        self.steps, self.refusals = [], []
        self.timeout = LONG
        self.spacing = CommandSpacing(OneShots(h.node, steady),
                                      lambda: self.trigger.deferred_step())
        self.trigger = PoseTrigger(
            h.node, on_each_pose, 'pose', PoseStamped, steady, self.intake, self.stats,
            self.spacing, self.steps.append,
            lambda stamp, detail: self.refusals.append((stamp, detail)),
            params=ControllerParams, node_params=ControllerNodeParams,
            reference_frame=lambda: 'map', pose_timeout=lambda: self.timeout,
            now_ns=self.now_ns)
        self.trigger.control_timer.start(45.0, 0.0)
        self.pub = h.publisher(PoseStamped, 'pose', qos.SENSOR)
        h.spin_until(lambda: h.matched(self.pub), what='the pose subscription')

    def now_ns(self) -> int:
        return self.h.node.get_clock().now().nanoseconds

    def pose(self, x: float, frame: str = 'map', ago: float = 0.0) -> PoseStamped:
        return pose_msg(self.now_ns() - int(ago * 1e9), x, 0.0, 0.0, frame)


def test_pose_trigger_steps_on_each_pose_then_arms_the_watchdog_a_timeout_on(h):
    rig = Rig(h, on_each_pose=True)
    rig.pub.publish(rig.pose(0.25))
    h.spin_until(lambda: rig.steps, what='a step')
    assert [p.x for p in rig.steps] == [0.25] and rig.intake.latest is rig.steps[0]
    assert rig.trigger.control_timer.period_ns == period_ns(LONG)


def test_a_refused_pose_is_answered_with_its_stamp_and_the_reason(h):
    rig = Rig(h, on_each_pose=True)
    msg = rig.pose(0.25, frame='odom')   # the Path is in 'map'
    rig.pub.publish(msg)
    h.spin_until(lambda: rig.refusals, what='a refusal')
    (stamp, detail), = rig.refusals
    assert stamp == stamp_seconds(msg.header.stamp)
    assert "'odom'" in detail and rig.steps == [] and rig.intake.refused == 1


def test_the_newest_good_pose_is_taken_and_the_older_are_dropped(h):
    rig = Rig(h, on_each_pose=False)
    now = time.monotonic()
    messages = [(rig.pose(0.1), now), (rig.pose(0.2), now), (rig.pose(math.nan), now)]
    pose = rig.trigger.take_newest(messages)
    assert pose.x == 0.2                                # the newest is refused
    assert rig.stats.dropped_poses == 1 and rig.intake.refused == 1


def test_the_tick_takes_the_poses_waiting_and_steps_on_the_newest(h):
    rig = Rig(h, on_each_pose=False)
    for x in (0.1, 0.2, 0.3):
        rig.pub.publish(rig.pose(x))

    def tick() -> bool:
        rig.trigger.on_tick()
        return rig.intake.latest is not None and rig.intake.latest.x == 0.3
    h.spin_until(tick, what='the last pose taken by a tick')
    taken = sorted({p.x for p in rig.steps if p is not None})
    assert taken[-1] == 0.3 and rig.stats.dropped_poses == 3 - len(taken)


def test_a_pose_too_soon_after_a_command_is_put_off_and_stepped_on_later(h):
    rig = Rig(h, on_each_pose=True)
    rig.spacing.sent(rig.now_ns() * 1e-9)               # a command was just sent
    rig.trigger.on_pose(rig.pose(0.4), {'received_timestamp': time.time_ns()})
    assert rig.steps == [] and rig.spacing.deferred == 1
    h.spin_until(lambda: rig.steps, what='the step put off')
    assert [p.x for p in rig.steps] == [0.4]


def test_the_watchdog_steps_only_on_a_stale_pose(h):
    rig = Rig(h, on_each_pose=True)
    rig.timeout = 0.5
    rig.intake.take(rig.pose(0.1), time.monotonic(), '', 'map')
    rig.trigger.watchdog()
    assert rig.steps == [] and rig.intake.stale_since is None   # fresh
    rig.intake.take(rig.pose(0.1, ago=2.0), time.monotonic() - 2.0, '', 'map')
    rig.trigger.watchdog()
    assert len(rig.steps) == 1 and rig.stats.watchdog_steps == 1
    assert rig.intake.stale_since is not None
    assert rig.trigger.control_timer.period_ns == period_ns(1.0 / 45.0)   # at rate


def test_the_poses_a_step_took_are_counted_once_its_command_is_out(h):
    rig = Rig(h, on_each_pose=True)
    counted_during_step = []
    rig.trigger._control = lambda pose: counted_during_step.append(
        rig.stats.rates(time.monotonic(), 1.0)['pose_rate_hz'])
    rig.trigger.on_pose(rig.pose(0.4), {'received_timestamp': time.time_ns()})
    assert counted_during_step == [0.0]
    assert rig.stats.rates(time.monotonic(), 1.0)['pose_rate_hz'] == 1.0


def test_a_refused_pose_is_counted_as_arrived(h):
    rig = Rig(h, on_each_pose=True)
    rig.trigger.on_pose(rig.pose(0.4, frame='odom'), {'received_timestamp': time.time_ns()})
    assert len(rig.refusals) == 1
    assert rig.stats.rates(time.monotonic(), 1.0)['pose_rate_hz'] == 1.0


class StepError(Exception):
    """What the failing step of the test below raises."""


@pytest.mark.parametrize('start', ['on_pose', 'deferred_step', 'on_tick'])
def test_the_poses_taken_are_noted_also_when_the_step_raises(h, start):
    rig = Rig(h, on_each_pose=start != 'on_tick')
    noted = []
    rig.stats.poses_dropped = lambda at, count: noted.append(count)

    def fail(pose) -> None:
        raise StepError()
    rig.trigger._control = fail
    with pytest.raises(StepError):
        if start == 'on_pose':
            rig.trigger.on_pose(rig.pose(0.4), {'received_timestamp': time.time_ns()})
        else:
            getattr(rig.trigger, start)()
    assert noted == [0]
    if start == 'on_pose':   # its pose was counted as arrived
        assert rig.stats.rates(time.monotonic(), 1.0)['pose_rate_hz'] == 1.0
