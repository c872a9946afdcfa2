"""The controller's command outputs: the last guard, the publishers, the final stop.

``command_output`` chooses the command topics: ``wheel_velocities`` Float64MultiArray
[omega_R, omega_L] and/or ``cmd_vel`` TwistStamped (v = u2, w = u1 after the scaling);
each step's labelled row goes on ``controller_state``. All are reliable (nodes.qos).
Right before publishing, ``limit_command`` replaces a command that is not finite by zeros
and scales one above omega_wheel_max down; each such change is counted
(``guard_interventions``) and reported as an error: that guard must never be what keeps
the output clean.

``enabled`` switches the outputs silent (a lifecycle node's inactive state): nothing is
published then, not even the final zeros.
"""

from __future__ import annotations

import math
from typing import Callable, Optional, Tuple

from geometry_msgs.msg import TwistStamped
from rclpy.duration import Duration
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.controller import ControlOutput
from vfo_avoid_ros.control.wheels import scale_wheels, wheels_to_unicycle
from vfo_avoid_ros.conversion.messages import state_msg, twist_msg, wheels_msg
from vfo_avoid_ros.nodes import qos

#: throttle period of the guard's error [s]
THROTTLE = 1.0
#: how long stop() waits for its zero command to be acknowledged [s]
STOP_ACK = 0.5
#: the command topics each command_output publishes: (wheel_velocities, cmd_vel)
COMMAND_TOPICS = {'wheels': (True, False), 'twist': (False, True), 'both': (True, True)}


def limit_command(omega_r: float, omega_l: float, limit: float) -> Tuple[float, float]:
    """Apply the last guard before publishing: zeros if not finite, else eq. (38-39) again."""
    if not (math.isfinite(omega_r) and math.isfinite(omega_l)):
        return 0.0, 0.0
    omega_r, omega_l, _ = scale_wheels(omega_r, omega_l, limit)
    return omega_r, omega_l


class CommandOutputs:
    """The command and state publishers of the controller node, behind the last guard."""

    def __init__(self, node: Node, command_output: str, now_ns: Callable[[], int]) -> None:
        """``now_ns``: the node clock (stamps of cmd_vel)."""
        self._node = node
        self._now_ns = now_ns
        wheels, twist = COMMAND_TOPICS[command_output]
        self.wheels_pub = self.twist_pub = None
        if wheels:
            self.wheels_pub = node.create_publisher(
                Float64MultiArray, 'wheel_velocities', qos.RELIABLE,
                qos_overriding_options=qos.overridable(), event_callbacks=qos.no_events())
        if twist:
            self.twist_pub = node.create_publisher(
                TwistStamped, 'cmd_vel', qos.RELIABLE, qos_overriding_options=qos.overridable(),
                event_callbacks=qos.no_events())
        self.state_pub = node.create_publisher(
            Float64MultiArray, 'controller_state', qos.RELIABLE,
            qos_overriding_options=qos.overridable(), event_callbacks=qos.no_events())
        self.enabled = True
        self.guard_interventions = 0
        self.last: Optional[ControlOutput] = None   # the last output sent
        # one message per output, built at the first step and refilled at each next one
        # (rclpy serializes a message as it publishes it)
        self._wheels_out: Optional[Float64MultiArray] = None
        self._state_out: Optional[Float64MultiArray] = None

    def guard(self, out: ControlOutput, limit: float) -> Tuple[float, float]:
        """Return the wheel command to send for ``out`` (limit_command); count a change."""
        omega_r, omega_l = limit_command(out.omega_R, out.omega_L, limit)
        if (omega_r, omega_l) != (out.omega_R, out.omega_L):
            self.guard_interventions += 1
            self._node.get_logger().error(
                f'command ({out.omega_R!r}, {out.omega_L!r}) rad/s outside the limit '
                f'{limit:g}: sent ({omega_r:g}, {omega_l:g})', throttle_duration_sec=THROTTLE)
        return omega_r, omega_l

    def send(self, command: Tuple[float, float], out: ControlOutput, p: ControllerParams,
             frame_id: str) -> None:
        """Publish a guarded wheel command, then the state row of ``out``.

        ``p``: the wheel geometry of cmd_vel; ``frame_id``: cmd_vel's frame.
        """
        self.last = out
        if not self.enabled:
            return
        omega_r, omega_l = command
        if self.wheels_pub is not None:
            self._wheels_out = wheels_msg(omega_r, omega_l, self._wheels_out)
            self.wheels_pub.publish(self._wheels_out)
        if self.twist_pub is not None:
            w, v = wheels_to_unicycle(omega_r, omega_l, p.wheel_radius, p.wheel_base)
            self.twist_pub.publish(twist_msg(self._now_ns(), v, w, frame_id))
        self._state_out = state_msg(out.row, self._state_out)
        self.state_pub.publish(self._state_out)

    def stop(self, frame_id: str) -> None:
        """Publish an exact zero command and wait (briefly) until it is acknowledged."""
        if not self.enabled:
            return
        if self.wheels_pub is not None:
            self.wheels_pub.publish(wheels_msg(0.0, 0.0))
            self.wheels_pub.wait_for_all_acked(Duration(seconds=STOP_ACK))
        if self.twist_pub is not None:
            self.twist_pub.publish(twist_msg(self._now_ns(), 0.0, 0.0, frame_id))
            self.twist_pub.wait_for_all_acked(Duration(seconds=STOP_ACK))
