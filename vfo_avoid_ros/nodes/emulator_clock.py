"""The drive emulator's clock modes: what time it is and when the plant moves on.

``ClockDriver`` runs one ``clock_mode`` (nodes.drive_emulator explains the three): the
timer that makes the vision events, the emulator's /clock when it owns the time, the
time a command enters the link at, and in ``lockstep`` the wait for the commands that
answer the released poses (or ``lockstep_timeout`` wall-clock seconds).
"""

from __future__ import annotations

from enum import Enum
from typing import Callable, Optional, Tuple

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from vfo_avoid_ros.config.nodes import EmulatorNodeParams
from vfo_avoid_ros.conversion.messages import seconds_to_ns, time_msg
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.emulator_plant import EmulatorPlant

#: a vision tick this close before a capture slot takes the slot's time [s]
SNAP = 1e-6
#: lockstep: vision events without a released pose handled in one go
MAX_SILENT_EVENTS = 1000
#: wall-clock period of the lockstep start-up check and of the paced-mode timer cap [s]
POLL_PERIOD = 0.02
THROTTLE = 1.0


class ClockMode(str, Enum):
    """The values of ``clock_mode``."""

    SYSTEM = 'system'
    PACED = 'paced'
    LOCKSTEP = 'lockstep'


def paced_time(anchor: Tuple[float, int], wall_ns: int, rtf: float) -> float:
    """Return the simulated time [s] at ``wall_ns`` from ``anchor`` (sim s, wall ns) at ``rtf``."""
    sim0, wall0 = anchor
    return sim0 + (wall_ns - wall0) * 1e-9 * rtf


def snapped(t: float, slot: float) -> float:
    """Return the capture ``slot`` if ``t`` is within SNAP before it, else ``t``."""
    return slot if slot - SNAP <= t < slot else t


class ClockDriver:
    """One clock mode of the emulator: its timers, its /clock and the lockstep wait."""

    def __init__(self, node: Node, plant: EmulatorPlant, settings: EmulatorNodeParams,
                 event: Callable[[float], int],
                 start: Callable[[int, Optional[tuple]], None]) -> None:
        """Drive ``plant`` in the mode of ``settings``.

        ``event(t)``: run the vision event at drive time t, return the poses released;
        ``start(epoch_ns, pose)``: (re)start the plant at drive time 0 = epoch_ns.
        """
        self.mode = ClockMode(settings.clock_mode)
        self._node, self._plant, self._event, self._start = node, plant, event, start
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._rtf = settings.real_time_factor
        self._anchor = (0.0, 0)
        self._awaiting = 0
        self.lockstep_timeouts = 0
        self._clock_pub = None
        if self.mode is not ClockMode.SYSTEM and settings.publish_clock:
            self._clock_pub = node.create_publisher(ClockMsg, '/clock', qos.CLOCK)

    def begin(self, vision_rate: float, lockstep_timeout: float,
              ready: Callable[[], bool]) -> None:
        """Make the mode's timers.

        ``ready()``: lockstep may start (someone listens and someone commands).
        """
        node, period = self._node, 1.0 / vision_rate
        if self.mode is ClockMode.SYSTEM:
            node.create_timer(period, self._on_system_tick)
        elif self.mode is ClockMode.PACED:
            self._start(0, None)
            self._anchor = (0.0, self._steady.now().nanoseconds)
            node.create_timer(min(POLL_PERIOD, period / self._rtf), self._on_paced_tick,
                              clock=self._steady)
        else:
            self._ready = ready
            self._timeout = node.create_timer(lockstep_timeout, self._on_lockstep_timeout,
                                              clock=self._steady)
            self._timeout.cancel()
            self._startup = node.create_timer(POLL_PERIOD, self._on_lockstep_startup,
                                              clock=self._steady)
        self._lockstep_timeout = lockstep_timeout

    # -- time ---------------------------------------------------------------------------
    def publish(self, clock_ns: int) -> None:
        """Publish /clock = ``clock_ns`` if the emulator owns it."""
        if self._clock_pub is not None:
            self._clock_pub.publish(ClockMsg(clock=time_msg(clock_ns)))

    def set_real_time_factor(self, rtf: float) -> None:
        """Go on at ``rtf`` from the simulated time now (paced mode)."""
        if self.mode is ClockMode.PACED:
            wall = self._steady.now().nanoseconds
            self._anchor = (paced_time(self._anchor, wall, self._rtf), wall)
        self._rtf = rtf

    def command_time(self) -> float:
        """Drive time [s] a command arriving now enters the link at."""
        if self.mode is ClockMode.SYSTEM:
            return self._plant.drive_time(self._node.get_clock().now().nanoseconds)
        if self.mode is ClockMode.PACED:
            return self._paced_now()
        return self._plant.drive.time

    def now_ns(self) -> int:
        """Return the emulator's time now as clock nanoseconds (the stamps' time base)."""
        if not self._plant.started:
            return self._node.get_clock().now().nanoseconds
        return self._plant.clock_ns(max(self.command_time(), self._plant.drive.time))

    def answered(self) -> None:
        """Count a command (or a refused one) as the answer to a released pose."""
        if self.mode is ClockMode.LOCKSTEP and self._awaiting > 0:
            self._awaiting -= 1
            if self._awaiting == 0:
                self._timeout.cancel()
                self._advance()

    # -- system mode --------------------------------------------------------------------
    def _on_system_tick(self) -> None:
        plant = self._plant
        now_ns = self._node.get_clock().now().nanoseconds
        if not plant.started:
            self._start(now_ns, None)
        t = plant.drive_time(now_ns)
        if t < plant.drive.time - SNAP:
            self._node.get_logger().warning(
                f'the clock jumped back by {plant.drive.time - t:.3f} s: drive and camera '
                'restart from the current pose')
            self._start(now_ns, plant.drive.pose)
            t = 0.0
        self._event(snapped(t, plant.vision.next_event_time()))

    # -- paced mode ---------------------------------------------------------------------
    def _paced_now(self) -> float:
        return paced_time(self._anchor, self._steady.now().nanoseconds, self._rtf)

    def _on_paced_tick(self) -> None:
        target, vision = self._paced_now(), self._plant.vision
        while vision.next_event_time() <= target:
            self._event(vision.next_event_time())
        self._plant.drive.advance_to(target)
        self.publish(seconds_to_ns(target))

    # -- lockstep mode ------------------------------------------------------------------
    def _on_lockstep_startup(self) -> None:
        """Start once someone listens to the pose and someone publishes commands."""
        if self._ready():
            self._node.destroy_timer(self._startup)
            self._start(0, None)
            self._node.get_logger().info('lockstep: controller found, simulated time starts')
            self._advance()

    def _advance(self) -> None:
        """Run vision events until one releases a pose, then wait for its command."""
        for _ in range(MAX_SILENT_EVENTS):
            released = self._event(self._plant.vision.next_event_time())
            if released:
                self._awaiting = released
                break
        self._timeout.reset()

    def _on_lockstep_timeout(self) -> None:
        self._timeout.cancel()
        if self._awaiting:
            self.lockstep_timeouts += 1
            self._node.get_logger().warning(
                f'lockstep: no command for the pose at t = {self._plant.drive.time:.3f} s '
                f'within {self._lockstep_timeout:g} s: advancing without it',
                throttle_duration_sec=THROTTLE)
        self._awaiting = 0
        self._advance()
