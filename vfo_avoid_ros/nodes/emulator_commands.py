"""The drive emulator's command input: ``wheel_velocities`` and ``cmd_vel`` to the plant.

``CommandInput`` subscribes to both (whichever arrives), refuses malformed commands
(other lengths, NaN/inf) and, for the ``mtv3`` plant, a cmd_vel stamp older than
``command_timeout``; the ``diff_drive`` plant judges the stamp's age itself at every
update, as diff_drive_controller does. Each command enters the link at the clock
driver's command time; every command, refused or not, answers its pose (lockstep).
"""

from __future__ import annotations

from typing import Optional

from geometry_msgs.msg import TwistStamped
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.control.wheels import unicycle_to_wheels
from vfo_avoid_ros.conversion.messages import (
    InvalidMessageError,
    seconds_to_ns,
    twist_from_msg,
    wheels_from_msg,
)
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.emulator_clock import ClockDriver
from vfo_avoid_ros.nodes.emulator_plant import EmulatorPlant
from vfo_avoid_ros.nodes.params import ParameterSet
from vfo_avoid_ros.plant.diff_drive import DiffDrive

THROTTLE = 1.0


def stale_stamp(age_ns: int, timeout: float) -> Optional[str]:
    """Return why a cmd_vel stamp ``age_ns`` old is refused (None: it is not).

    A ``command_timeout`` of 0 accepts every age.
    """
    if timeout > 0.0 and age_ns > seconds_to_ns(timeout):
        return f'stamp {age_ns * 1e-9:.3f} s old (command_timeout {timeout:g} s)'
    return None


class CommandInput:
    """The wheel_velocities and cmd_vel subscriptions and what they did."""

    def __init__(self, node: Node, plant: EmulatorPlant, clock: ClockDriver,
                 params: ParameterSet) -> None:
        """``params``: the node's DriveParams (command_timeout, the wheels' geometry)."""
        self._node, self._plant, self._clock, self._params = node, plant, clock, params
        self.received = 0
        self.refused = 0
        self._wheels_sub = node.create_subscription(
            Float64MultiArray, 'wheel_velocities', self._on_wheels, qos.RELIABLE,
            qos_overriding_options=qos.overridable())
        self._twist_sub = node.create_subscription(
            TwistStamped, 'cmd_vel', self._on_twist, qos.RELIABLE,
            qos_overriding_options=qos.overridable())

    def publishers(self) -> int:
        """Return how many publishers send commands."""
        return self._wheels_sub.get_publisher_count() + self._twist_sub.get_publisher_count()

    def _on_wheels(self, msg: Float64MultiArray) -> None:
        self.received += 1
        try:
            omega_r, omega_l = wheels_from_msg(msg)
        except InvalidMessageError as err:
            self._refuse('wheel_velocities', str(err))
        else:
            self._wheels(omega_r, omega_l)
        self._clock.answered()

    def _on_twist(self, msg: TwistStamped) -> None:
        self.received += 1
        try:
            stamp, v, w = twist_from_msg(msg)
        except InvalidMessageError as err:
            self._refuse('cmd_vel', str(err))
        else:
            p: DriveParams = self._params.value
            if isinstance(self._plant.drive, DiffDrive):
                self._twist(stamp, v, w)
            else:
                reason = stale_stamp(self._clock.now_ns() - stamp, p.command_timeout)
                if reason is not None:
                    self._refuse('cmd_vel', reason)
                else:
                    self._wheels(*unicycle_to_wheels(w, v, p.wheel_radius, p.wheel_base))
        self._clock.answered()

    def _refuse(self, topic: str, reason: str) -> None:
        self.refused += 1
        self._node.get_logger().warning(f'{topic} refused: {reason}',
                                        throttle_duration_sec=THROTTLE)

    def _entry_time(self) -> float:
        """Drive time the command enters the link at (the drive advanced to it)."""
        drive = self._plant.drive
        t = max(self._clock.command_time(), drive.time)
        drive.advance_to(t)
        return t

    def _twist(self, stamp_ns: int, v: float, w: float) -> None:
        """Send (v, w) to the diff-drive plant with its stamp in drive time.

        A zero stamp is taken as now, as diff_drive_controller does.
        """
        if stamp_ns == 0:
            stamp_ns = self._clock.now_ns()
        t = self._entry_time()
        self._plant.drive.send_twist(t, v, w, self._plant.drive_time(stamp_ns))

    def _wheels(self, omega_r: float, omega_l: float) -> None:
        if self._plant.started:
            self._plant.drive.send_command(self._entry_time(), omega_r, omega_l)
