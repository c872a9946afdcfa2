"""The controller's timer: the control tick ('timer' trigger) or the stale-pose watchdog.

'timer': one step per 1/control_rate on the node clock, each command sent
``command_phase`` after its tick was due (nodes.command_phase; not under use_sim_time).
'pose': a watchdog on the steady clock, armed one pose timeout after each pose (``arm``)
and then firing at control_rate while the pose is stale (``at_rate``).
"""

from __future__ import annotations

from typing import Callable, Optional

from rclpy.clock import Clock
from rclpy.node import Node
from rclpy.timer import Timer
from vfo_avoid_ros.nodes.command_phase import CommandPhase
from vfo_avoid_ros.nodes.timers import period_ns


class ControlTimer:
    """The control tick or the watchdog of one controller node, and its command phase."""

    def __init__(self, node: Node, on_each_pose: bool, steady: Clock,
                 callback: Callable[[], None], now_ns: Callable[[], int]) -> None:
        """``on_each_pose``: the 'pose' trigger (a watchdog); ``now_ns``: the node clock."""
        self._node, self._on_each_pose, self._steady = node, on_each_pose, steady
        self._callback, self._now_ns = callback, now_ns
        self.timer: Optional[Timer] = None
        self.command_phase: Optional[CommandPhase] = None   # the 'timer' trigger's
        self._control_ns = 0
        self._period_ns = 0   # the timer's period, kept here (no rcl call per step)

    def start(self, control_rate: float, phase: float) -> None:
        """(Re)start at ``control_rate`` [Hz]; ``phase``: command_phase [s] ('timer')."""
        if self.timer is not None:
            self._node.destroy_timer(self.timer)
        period = 1.0 / control_rate
        self._control_ns = period_ns(period)
        if self._on_each_pose:
            self.timer = self._node.create_timer(period, self._callback, clock=self._steady)
        else:
            self.timer = self._node.create_timer(period, self._callback)
            self.command_phase = CommandPhase(self.timer, self._now_ns, phase)
        self._period_ns = self.timer.timer_period_ns

    @property
    def period_ns(self) -> int:
        """Return the timer's period now [ns]."""
        return self.timer.timer_period_ns

    def _set_period(self, ns: int) -> None:
        if ns != self._period_ns:
            self.timer.timer_period_ns = ns
            self._period_ns = ns

    def at_rate(self) -> None:
        """Fire at control_rate from now on (the watchdog sending zeros)."""
        self._set_period(self._control_ns)

    def arm(self, seconds: float) -> None:
        """Make the watchdog fire ``seconds`` from now ('pose' trigger).

        One pose timeout after a pose, not one control period: poses from a 45 Hz camera
        come a little late about every other period, and a watchdog woken just before
        each of them would delay it.
        """
        self._set_period(period_ns(seconds))
        self.timer.reset()

    def tick(self, simulated_time: bool) -> None:
        """Note the tick whose callback starts (its command phase; not on simulated time)."""
        if self.command_phase is not None and not simulated_time:
            self.command_phase.tick()

    def wait_phase(self) -> None:
        """Wait for the tick's command phase (nothing noted: return at once)."""
        if self.command_phase is not None:
            self.command_phase.wait()
