"""nodes.emulator_commands: commands to the plant, what is refused, every one answers."""

from __future__ import annotations

from types import SimpleNamespace

from geometry_msgs.msg import TwistStamped
import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.conversion.messages import time_msg
from vfo_avoid_ros.nodes.emulator_commands import CommandInput, stale_stamp
from vfo_avoid_ros.nodes.emulator_plant import EmulatorPlant

NOW_NS = 10 * 10**9


class Clock:
    """The clock driver's side of a command: its time and the answers it counted."""

    def __init__(self) -> None:
        self.answers = 0

    def now_ns(self) -> int:
        return NOW_NS

    def command_time(self) -> float:
        return 0.25

    def answered(self) -> None:
        self.answers += 1


def test_stale_stamp_refuses_only_past_a_positive_timeout():
    assert stale_stamp(600_000_000, 0.5) == 'stamp 0.600 s old (command_timeout 0.5 s)'
    assert stale_stamp(400_000_000, 0.5) is None
    assert stale_stamp(10**12, 0.0) is None


def _input(h, plant_name: str = 'mtv3'):
    plant, clock = EmulatorPlant(), Clock()
    params = SimpleNamespace(value=DriveParams(plant=plant_name, command_timeout=0.5))
    plant.start(params.value, 0, np.zeros((0, 4)))
    commands = CommandInput(h.node, plant, clock, params)
    return plant, clock, commands


def _send(h, commands: CommandInput, clock: Clock, msg_type, topic: str, msgs) -> None:
    pub = h.publisher(msg_type, topic)
    h.spin_until(lambda: commands.publishers() == 1, what='the command publisher')
    for msg in msgs:
        pub.publish(msg)
    h.spin_until(lambda: clock.answers == len(msgs), what='the commands')


def _wheels(*data: float) -> Float64MultiArray:
    return Float64MultiArray(data=list(data))


def _twist(stamp_ns: int, v: float, w: float) -> TwistStamped:
    msg = TwistStamped()
    msg.header.stamp = time_msg(stamp_ns)
    msg.twist.linear.x, msg.twist.angular.z = v, w
    return msg


def test_wheel_commands_enter_the_link_at_the_command_time(h):
    plant, clock, commands = _input(h)
    _send(h, commands, clock, Float64MultiArray, 'wheel_velocities',
          [_wheels(1.0, 2.0), _wheels(1.0, 2.0, 3.0), _wheels(float('nan'), 0.0)])
    assert (commands.received, commands.refused) == (3, 2)   # every one answered its pose
    assert plant.drive.link.sent == 1
    assert plant.drive.time == pytest.approx(0.25)


def test_an_old_cmd_vel_stamp_is_refused_by_the_mtv3_input(h):
    plant, clock, commands = _input(h)
    _send(h, commands, clock, TwistStamped, 'cmd_vel',
          [_twist(NOW_NS - 600_000_000, 0.2, 0.0), _twist(NOW_NS - 100_000_000, 0.2, 0.0)])
    assert (commands.received, commands.refused) == (2, 1)
    assert plant.drive.link.sent == 1


def test_the_diff_drive_plant_judges_the_stamp_itself(h):
    plant, clock, commands = _input(h, 'diff_drive')
    _send(h, commands, clock, TwistStamped, 'cmd_vel', [_twist(NOW_NS - 600_000_000, 0.2, 0.0)])
    assert (commands.received, commands.refused) == (1, 0)
    assert plant.drive.time == pytest.approx(0.25)
