"""The drive emulator node: clock modes, the plant drive and camera on topics, bad commands."""

from __future__ import annotations

import math

from geometry_msgs.msg import PoseStamped
from nodes_harness import Harness, NO_LOCKSTEP_TIMEOUT
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.conversion.messages import pose_from_msg, stamp_ns, wheels_msg
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.drive_emulator import EmulatorNode, JOINT_NAMES
from vfo_avoid_ros.plant.drive import Mtv3Drive
from vfo_avoid_ros.plant.vision import VisionSensor

DRIVE = {'frame_loss': 0.2, 'seed': 3, 'initial_pose': [0.1, -0.2, 0.5], 'pose_latency': 0.01}


def command(k: int) -> tuple:
    """Return a varied command sequence for pose k [rad/s]."""
    return 6.0 * math.sin(0.11 * k), 5.0 * math.cos(0.07 * k) - 1.0


def offline(params: DriveParams, n: int) -> list:
    """Return the first n pose measurements of plant drive + camera answered by command(k)."""
    drive, vision = Mtv3Drive(params), VisionSensor(params)
    out = []
    while len(out) < n:
        t = vision.next_event_time()
        drive.advance_to(t)
        for m in vision.poll(t, drive.pose):
            drive.send_command(t, *command(len(out)))
            out.append(m)
    return out


class Responder:
    """Answers every pose with command(k), like a controller with trigger 'pose'."""

    def __init__(self, h: Harness, answer=None, silent: bool = False) -> None:
        self.poses: list = []
        self.answer = None if silent else answer or (lambda k: wheels_msg(*command(k)))
        self.wheels = h.publisher(Float64MultiArray, 'wheel_velocities')
        self.clocks = h.collect(Clock, '/clock', qos.CLOCK)
        self.joints = h.collect(JointState, 'joint_states')
        # every pose is asserted on: reliable and KEEP_ALL (the harness's default), as a
        # best-effort depth-10 queue drops poses that a paced burst brings to a busy CPU
        h.collect(PoseStamped, 'pose', callback=self._on_pose)

    def _on_pose(self, msg: PoseStamped) -> None:
        self.poses.append(msg)
        if self.answer is not None:
            self.wheels.publish(self.answer(len(self.poses) - 1))


def test_lockstep_reproduces_the_core_drive_and_camera(h):
    n = 90
    bot = Responder(h)
    node = h.add(EmulatorNode, clock_mode='lockstep', lockstep_timeout=NO_LOCKSTEP_TIMEOUT,
                 **DRIVE)
    h.spin_until(lambda: len(bot.poses) >= n, what=f'{n} poses')
    expected = offline(DriveParams(**{**DRIVE, 'initial_pose': (0.1, -0.2, 0.5)}), n)
    for msg, m in zip(bot.poses[:n], expected, strict=True):
        stamp, x, y, theta = pose_from_msg(msg)
        assert stamp_ns(msg.header.stamp) == round(m.stamp * 1e9)
        assert (x, y) == (m.x, m.y)
        assert theta == pytest.approx(m.theta, abs=1e-12)
    assert node.lockstep_timeouts == 0
    assert node.drive.link.lost > 0  # frame_loss 0.2: the losses are the core's too
    # /clock (best effort, depth 1: some ticks are superseded) never runs backwards, and a
    # pose is released at its stamp + latency
    ticks = [stamp_ns(c.clock) for c in bot.clocks]
    assert ticks == sorted(ticks) and ticks[0] <= 10_000_000
    assert bot.joints[-1].name == list(JOINT_NAMES)
    assert len(bot.joints[-1].position) == 2 and len(bot.joints[-1].velocity) == 2


def test_lockstep_waits_for_the_command_or_the_timeout(h):
    bot = Responder(h, silent=True)
    node = h.add(EmulatorNode, clock_mode='lockstep', lockstep_timeout=0.1)
    h.spin_until(lambda: len(bot.poses) >= 4, what='poses after timeouts')
    # unanswered: every pose after the first came from a timeout
    assert node.poses_published == node.lockstep_timeouts + 1
    # an answer releases the next pose, and nothing else does: on an emulator whose
    # timeout no busy machine reaches (with 0.1 s, a slow answer could race the timer)
    other = Harness(h.context)
    try:
        bot = Responder(other, silent=True)
        node = other.add(EmulatorNode, clock_mode='lockstep', lockstep_timeout=NO_LOCKSTEP_TIMEOUT)
        other.spin_until(lambda: bot.poses and other.matched(bot.wheels), what='the first pose')
        other.spin_for(0.2)
        assert len(bot.poses) == node.poses_published == 1  # waiting for its command
        bot.wheels.publish(wheels_msg(1.0, 1.0))
        other.spin_until(lambda: len(bot.poses) > 1, what='the answered step')
        assert node.lockstep_timeouts == 0
        assert node.drive.link.sent == 1
    finally:
        other.close()


@pytest.mark.parametrize('data', [[math.nan, 1.0], [1.0, math.inf], [1.0, 2.0, 3.0], [1.0]],
                         ids=['nan', 'inf', 'three', 'one'])
def test_bad_commands_are_refused(h, data):
    bot = Responder(h, answer=lambda k: Float64MultiArray(data=data))
    node = h.add(EmulatorNode, clock_mode='lockstep', lockstep_timeout=NO_LOCKSTEP_TIMEOUT)
    h.spin_until(lambda: len(bot.poses) >= 10, what='poses')
    assert node.commands_refused >= 9
    assert node.drive.link.sent == 0
    assert node.drive.setpoint == (0.0, 0.0)
    assert node.lockstep_timeouts == 0  # a refused command still answers its pose


def test_pose_freeze_republishes_the_last_pose(h):
    bot = Responder(h)
    node = h.add(EmulatorNode, clock_mode='lockstep')
    h.spin_until(lambda: len(bot.poses) >= 5, what='poses')
    assert node.set_parameters([Parameter('pose_freeze', value=True)])[0].successful
    frozen_at = len(bot.poses)
    h.spin_until(lambda: len(bot.poses) >= frozen_at + 5, what='frozen poses')
    last = bot.poses[frozen_at - 1]
    for msg in bot.poses[frozen_at:]:
        assert msg.header.stamp == last.header.stamp and msg.pose == last.pose
    assert node.set_parameters([Parameter('pose_freeze', value=False)])[0].successful
    count = len(bot.poses)
    h.spin_until(lambda: len(bot.poses) > count + 1, what='live poses')
    assert stamp_ns(bot.poses[-1].header.stamp) > stamp_ns(last.header.stamp)


def test_paced_mode_owns_the_clock(h):
    bot = Responder(h)
    h.add(EmulatorNode, clock_mode='paced', real_time_factor=5.0)
    h.spin_until(lambda: len(bot.poses) >= 20, what='paced poses')
    stamps = [stamp_ns(p.header.stamp) for p in bot.poses[:20]]
    assert stamps == [round(k * 1e9 / 45.0) for k in range(20)]
    ticks = [stamp_ns(c.clock) for c in bot.clocks]
    assert ticks == sorted(ticks)


def test_system_mode_drives_the_wheels(h):
    bot = Responder(h, silent=True)
    node = h.add(EmulatorNode, frame_loss=0.0)
    assert node.mode == 'system'
    h.spin_until(lambda: node.drive is not None and h.matched(bot.wheels), what='start')
    bot.wheels.publish(wheels_msg(5.0, 5.0))
    h.spin_until(lambda: bot.joints and
                 np.allclose(bot.joints[-1].velocity, [5.0, 5.0], atol=0.02),
                 what='wheel speeds reaching the command')
    h.spin_until(lambda: len(bot.poses) >= 3, what='poses')
    stamps = [stamp_ns(p.header.stamp) for p in bot.poses]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
    assert pose_from_msg(bot.poses[-1])[1] > 0.0  # driving forward along x
    assert not bot.clocks  # the system clock is not ours to publish


def test_parameters_live_and_read_only(h):
    node = h.add(EmulatorNode, clock_mode='lockstep')
    node.drive = Mtv3Drive(node.params.value)  # as if started
    node.vision = VisionSensor(node.params.value)
    result = node.set_parameters([Parameter('frame_loss', value=2.0)])[0]
    assert not result.successful
    assert not node.set_parameters([Parameter('drive_rate', value=100.0)])[0].successful
    assert not node.set_parameters([Parameter('clock_mode', value='paced')])[0].successful
    assert not node.set_parameters([Parameter('real_time_factor', value=0.0)])[0].successful
    assert node.set_parameters([Parameter('frame_loss', value=0.5)])[0].successful
    assert node.set_parameters([Parameter('transport_delay', value=0)])[0].successful
    assert node.drive.link.loss == 0.5 and node.drive.link.delay == 0.0
    assert node.params.value.frame_loss == 0.5
    d = node.describe_parameter('initial_pose')
    assert d.read_only and 'exactly 3 values' in d.additional_constraints
