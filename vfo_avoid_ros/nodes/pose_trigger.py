"""What starts a control step: a pose ('pose' trigger) or the tick ('timer'); the newest pose.

'pose': each pose message runs a step on the newest good pose waiting (it and those queued
behind it), unless the last command was under half a period ago (nodes.command_spacing:
then it runs once the spacing is over, on the newest pose then); a refused pose is still
answered, with zeros; after each step the watchdog (nodes.control_timer) is armed one
pose timeout on, and while the pose is stale it sends zeros at control_rate.
'timer': each tick takes the poses that came since the last one (nodes.polled: they do not
wake the executor) and steps on the newest; a tick too close to the last command is
skipped. Older poses are dropped and counted (nodes.loop_stats), once the step is done:
the command waits for no statistics. The poses are taken serialized and read by the
intake (nodes.pose_intake: no message objects). The pose travels as an argument:
``control(pose)`` is the node's step.
"""

from __future__ import annotations

from contextlib import contextmanager
import time
from typing import Any, Callable, Iterator, List, NamedTuple, Optional, Tuple

from rclpy.clock import Clock
from rclpy.node import Node
from vfo_avoid_ros.config.nodes import ControllerNodeParams
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.conversion.messages import InvalidMessageError
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.command_spacing import CommandSpacing
from vfo_avoid_ros.nodes.control_timer import ControlTimer
from vfo_avoid_ros.nodes.log_throttle import reason_of, ReasonThrottle, ThrottledLog
from vfo_avoid_ros.nodes.loop_stats import LoopStatistics
from vfo_avoid_ros.nodes.polled import monotonic_of, PolledGroup, take_all
from vfo_avoid_ros.nodes.pose_intake import PoseIntake, ReceivedPose, stale

Control = Callable[[Optional[ReceivedPose]], None]


class Taken(NamedTuple):
    """The poses one step took: the newest good one, all (message, arrival), the dropped."""

    pose: Optional[ReceivedPose]
    messages: List[Tuple[Any, float]]
    dropped: int


class PoseTrigger:
    """The pose subscription and the control timer of one controller node.

    ``subscription``; ``control_timer`` (nodes.control_timer: the node starts it).
    """

    def __init__(self, node: Node, on_each_pose: bool, topic: str, msg_type: type,
                 steady: Clock, intake: PoseIntake, stats: LoopStatistics,
                 spacing: CommandSpacing, control: Control,
                 refused: Callable[[float, str], None], *,
                 params: Callable[[], ControllerParams],
                 node_params: Callable[[], ControllerNodeParams],
                 reference_frame: Callable[[], str], pose_timeout: Callable[[], float],
                 now_ns: Callable[[], int]) -> None:
        """Subscribe to ``topic``; ``on_each_pose``: the 'pose' trigger, else 'timer'.

        ``control``: run a step on a pose (None: none yet); ``refused``: answer a refused
        pose stamped at a time [s] with zeros, saying why; ``reference_frame``: the Path's;
        ``pose_timeout``: the one in force [s]; ``now_ns``: the node clock.
        """
        self._node, self._on_each_pose, self._topic = node, on_each_pose, topic
        self._intake, self._stats, self._spacing = intake, stats, spacing
        self._control, self._refused = control, refused
        self._params, self._node_params = params, node_params
        self._reference_frame, self._pose_timeout = reference_frame, pose_timeout
        self._now_ns = now_ns
        self._log = ThrottledLog(node.get_logger(), ReasonThrottle(node_params().log_period))
        # 'timer': the tick takes the poses (no executor wake per pose, nodes.polled);
        # serialized: the intake reads the pose straight from the bytes (no message objects)
        self.subscription = node.create_subscription(
            msg_type, topic, self.on_pose, qos.SENSOR,
            callback_group=None if on_each_pose else PolledGroup(),
            qos_overriding_options=qos.overridable(),
            event_callbacks=qos.no_events(subscription=True), raw=True)
        self.control_timer = ControlTimer(node, on_each_pose, steady,
                                          self.watchdog if on_each_pose else self.on_tick,
                                          now_ns)

    def _now(self) -> float:
        return self._now_ns() * 1e-9

    def _log_refused(self, msg: Any, err: InvalidMessageError) -> None:
        if not self._on_each_pose:   # 'pose': its zeros and the stop log say why
            self._log.error(reason_of(str(err)), f'{self._topic} refused: {err}')

    def take_newest(self, first: List[Tuple[Any, float]]) -> Optional[ReceivedPose]:
        """Take ``first`` and every pose waiting on the subscription; return the newest good.

        The older ones are dropped and counted (newest pose only: never stepped one after
        another); None: no good pose among them.
        """
        with self._taking(first) as taken:
            return taken.pose

    def _take(self, first: List[Tuple[Any, float]]) -> Taken:
        """Take the newest good pose of ``first`` and those waiting; note nothing yet."""
        messages = first + [(msg, monotonic_of(ns)) for msg, ns in take_all(self.subscription)]
        n = self._node_params()
        pose, dropped = self._intake.take_newest(messages, n.expected_frame,
                                                 self._reference_frame(), self._log_refused,
                                                 n.expected_child_frame, n.obstacles_frame)
        return Taken(pose, messages, dropped)

    @contextmanager
    def _taking(self, first: List[Tuple[Any, float]]) -> Iterator[Taken]:
        """Take as ``_take``; note the poses once the block is over, also if it raises."""
        taken = self._take(first)
        try:
            yield taken
        finally:
            self._note(taken)

    def _note(self, taken: Taken) -> None:
        """Note the poses taken and those dropped in the loop statistics."""
        for _, arrived in taken.messages:
            self._stats.pose_arrived(arrived)
        self._stats.poses_dropped(time.monotonic(), taken.dropped)

    def on_pose(self, msg: Any, info: Any) -> None:
        """'pose' trigger: take this pose and those queued behind it; step on the newest.

        The statistics are noted once the pose is answered: nothing but the answer waits
        for them.
        """
        arrived = monotonic_of(int(info.get('received_timestamp', 0)))
        with self._taking([(msg, arrived)]) as taken:
            self._answer(msg, taken.pose)

    def _answer(self, msg: Any, pose: Optional[ReceivedPose]) -> None:
        """Step on ``pose``, put it off for the spacing, or refuse ``msg`` (None: no pose)."""
        if pose is None:   # refused: still answer, with zeros; the stop log says why
            refusal = self._intake.last_refusal
            self._refused(self._intake.stamp_of(msg),
                          'pose refused' if refusal is None else refusal[1])
            return
        wait = self._spacing_wait()
        if wait > 0.0:   # too soon after the last command: the newest pose then
            self._spacing.defer(wait)
            return
        self._pose_step(pose)

    def _spacing_wait(self) -> float:
        """Return how long the next command must wait for the command spacing.

        Never under simulated time: a simulation (in lockstep above all) paces the
        commands itself.
        """
        if self._node.get_clock().ros_time_is_active:
            return 0.0
        return self._spacing.wait(self._now(), self._params().control_rate)

    def deferred_step(self) -> None:
        """'pose' trigger: the step put off by the spacing, on the newest pose."""
        with self._taking([]) as taken:
            self._pose_step(taken.pose or self._intake.latest)

    def _pose_step(self, pose: ReceivedPose) -> None:
        self._control(pose)
        # after the command: nothing to wait for before it
        self.control_timer.arm(self._pose_timeout())

    def on_tick(self) -> None:
        """'timer' trigger: take the poses that came since the last tick; step on the newest."""
        self.control_timer.tick(self._node.get_clock().ros_time_is_active)
        with self._taking([]):
            if self._spacing_wait() > 0.0:
                self._spacing.skip()   # a late tick's command was just sent: skip this one
                return
            self._control(self._intake.latest)

    def watchdog(self) -> None:
        """Send zeros at control_rate while the pose is stale ('pose' trigger; steady clock)."""
        self.control_timer.at_rate()
        pose, now_wall = self._intake.latest, time.monotonic()
        if stale(pose, self._now(), now_wall, self._pose_timeout()):
            self._intake.note_stale(now_wall)
            self._stats.watchdog_step()
            self._control(pose)
