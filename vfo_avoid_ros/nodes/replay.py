"""Replay a bag onto the ROS graph, and re-run a fresh controller on a recorded run.

``play`` publishes every recorded message (the serialized bytes as stored) on its topic
with the recorded timing, as ``ros2 bag play`` does: latched topics as transient local,
/clock best effort, the rest reliable with a deep history (REPLAY_DEPTH), so that a
subscriber that falls behind on a busy machine (no CPU for its DDS threads, a slow
callback) loses nothing: the player keeps each message until every subscriber has
acknowledged it, and waits for those acknowledgements before it goes away. A late
message is published late, never dropped; none is published before its time.

``rerun_controller`` feeds the recorded reference, obstacles, /clock and poses to a new
``vfo_controller`` node (trigger ``pose``, simulated time), one pose at a time, and
compares each answer with the wheel_velocities recorded after that pose. A bag recorded
in lockstep simulated time reproduces exactly.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import math
from pathlib import Path
import time
from typing import Any, Deque, Dict, Iterator, List, Mapping, NamedTuple, Optional, Tuple

from mcap.reader import make_reader
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.bag.reader import (
    BagError,
    bounded,
    damaged,
    leaf_name,
    mcap_files,
    READ_ERRORS,
    verify_checksums,
)
from vfo_avoid_ros.config.topics import LATCHED_TOPICS
from vfo_avoid_ros.conversion.message_types import message_class
from vfo_avoid_ros.nodes import qos

#: messages per replayed topic the player keeps for a subscriber that has not yet
#: acknowledged them (more than 20 s of a 45 Hz topic)
REPLAY_DEPTH = 1000
#: replayed (not latched, not /clock) topics: reliable, and a history deep enough that a
#: subscriber that lags behind (a busy machine) gets every message
REPLAYED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=REPLAY_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


class RawMessage(NamedTuple):
    """One stored message: topic, type, receive time [ns] and its CDR bytes."""

    topic: str
    msgtype: str
    log_time: int
    data: bytes


def raw_messages(bag: Path) -> Iterator[RawMessage]:
    """Yield the bag's messages in receive-time order, undecoded.

    The bag is refused (BagError) before the first message when a chunk's or the data
    section's CRC does not match, the file is cut or a channel has no schema: a damaged
    bag is never replayed in part (``vfo_avoid recover`` makes a valid bag of its
    intact chunks).
    """
    verify_checksums(bag)
    for path in mcap_files(bag):
        try:
            with bounded(path) as stream:
                reader = make_reader(stream, validate_crcs=True)
                for schema, channel, message in reader.iter_messages(log_time_order=True):
                    if schema is None:
                        raise BagError(f'{path}: {channel.topic} has no schema')
                    yield RawMessage(channel.topic, schema.name, message.log_time,
                                     bytes(message.data))
        except BagError:
            raise
        except READ_ERRORS as err:
            raise damaged(path, err) from None


def _profile(topic: str):
    if topic == '/clock':
        return qos.CLOCK
    return qos.LATCHED if leaf_name(topic) in LATCHED_TOPICS else REPLAYED


class BagPlayer(Node):
    """Publishes raw messages on publishers made on first use."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('bag_player', start_parameter_services=False, **kwargs)
        self._by_topic: Dict[str, Any] = {}

    def publisher_for(self, topic: str, msgtype: str) -> Any:
        pub = self._by_topic.get(topic)
        if pub is None:
            pub = self.create_publisher(message_class(msgtype), topic, _profile(topic))
            self._by_topic[topic] = pub
        return pub

    def publish_raw(self, msg: RawMessage) -> None:
        self.publisher_for(msg.topic, msg.msgtype).publish(msg.data)

    def wait_for_subscribers(self, timeout: float) -> None:
        """Give discovery up to ``timeout`` s to match every publisher with a subscriber."""
        end = time.monotonic() + timeout
        while time.monotonic() < end and any(
                p.get_subscription_count() == 0 for p in self._by_topic.values()):
            time.sleep(0.01)

    def wait_for_acknowledgements(self, timeout: float) -> bool:
        """Wait up to ``timeout`` s until every subscriber acknowledged every message."""
        end = time.monotonic() + timeout
        acked = True
        for pub in self._by_topic.values():
            left = max(0.0, end - time.monotonic())
            acked = pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))) and acked
        return acked


def play(bag: Path, rate: float = 1.0, context: Optional[Context] = None,
         topics: Optional[List[str]] = None, wait_for_subscribers: float = 1.0,
         wait_for_acknowledgements: float = 10.0) -> int:
    """Publish the bag with its recorded timing scaled by 1 / rate; return the count.

    All publishers are made first; playback starts once each has a subscriber, or after
    ``wait_for_subscribers`` seconds, so that the first messages are not lost to discovery.
    Message k is published ``(t_k - t_0) / rate`` after the first one, or later when the
    machine is busy (never skipped). After the last one the player waits until the
    subscribers acknowledged everything (at most ``wait_for_acknowledgements`` seconds,
    for a subscriber that stopped), so that a lagging one still gets the end of the bag.
    """
    if rate <= 0.0 or not math.isfinite(rate):
        raise ValueError('rate must be a positive number')
    own = context is None
    if own:
        context = Context()
        rclpy.init(context=context)
    player = BagPlayer(context=context)
    count = 0

    def wanted(msg: RawMessage) -> bool:
        return not topics or msg.topic in topics or leaf_name(msg.topic) in topics

    try:
        for msg in raw_messages(bag):
            if wanted(msg):
                player.publisher_for(msg.topic, msg.msgtype)
        player.wait_for_subscribers(wait_for_subscribers)
        start_wall = 0.0
        first: Optional[int] = None
        for msg in raw_messages(bag):
            if not wanted(msg):
                continue
            if first is None:  # the timing is counted from the first publication
                first, start_wall = msg.log_time, time.monotonic()
            delay = start_wall + (msg.log_time - first) * 1e-9 / rate - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
            player.publish_raw(msg)
            count += 1
        if not player.wait_for_acknowledgements(wait_for_acknowledgements):
            player.get_logger().warning(
                f'a subscriber did not acknowledge every message within '
                f'{wait_for_acknowledgements:g} s')
    finally:
        player.destroy_node()
        if own:
            rclpy.try_shutdown(context=context)
    return count


@dataclass
class RerunReport:
    """How a fresh controller's commands compare with the recorded ones."""

    compared: int
    unanswered: int
    max_abs_difference: float

    def summary(self) -> str:
        return (f'compared {self.compared} commands ({self.unanswered} poses unanswered); '
                f'largest difference from the recorded wheel_velocities: '
                f'{self.max_abs_difference:.3g} rad/s')


def pose_command_pairs(messages: List[RawMessage]) -> List[Tuple[RawMessage, RawMessage,
                                                                 Optional[RawMessage]]]:
    """(pose, recorded command after it, latest /clock before it) in recorded order.

    Poses wait in arrival order for their command, so frames released together (pose
    latency) still pair with the commands that answered them.
    """
    pairs = []
    clock = None
    pending: Deque[Tuple[RawMessage, Optional[RawMessage]]] = deque()
    for m in messages:
        leaf = leaf_name(m.topic)
        if m.topic == '/clock':
            clock = m
        elif leaf == 'pose':
            pending.append((m, clock))
        elif leaf == 'wheel_velocities' and pending:
            pose, at = pending.popleft()
            pairs.append((pose, m, at))
    return pairs


class _Feeder(Node):
    """Publishes the recorded inputs and keeps the controller's answers."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('rerun_feeder', start_parameter_services=False, **kwargs)
        self.player = BagPlayer(context=kwargs['context'], namespace=kwargs.get('namespace', ''))
        self.answers: List[Tuple[float, float]] = []
        self.create_subscription(Float64MultiArray, 'wheel_velocities', self._on_command,
                                 qos.RELIABLE)

    def _on_command(self, msg: Float64MultiArray) -> None:
        self.answers.append(tuple(msg.data))


def _spin_until(executor: SingleThreadedExecutor, done, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while not done():
        if time.monotonic() > end:
            return False
        executor.spin_once(timeout_sec=0.05)
    return True


def rerun_controller(bag: Path, controller_params: Mapping[str, Any],
                     context: Optional[Context] = None, timeout: float = 10.0) -> RerunReport:
    """Re-run a new controller node on the bag's inputs and compare its commands.

    ``timeout`` is the wall-clock limit [s] for each step (the clock, then the answer to
    the pose); a busy machine is slow, only a lost message or a hang should reach it.
    The controller answers each pose with one command, so the k-th answer is compared
    with the k-th recorded command: an answer that came after its timeout does not
    shift the later comparisons.
    """
    from vfo_avoid_ros.nodes.controller import ControllerNode
    from vfo_avoid_ros.nodes.params import parameter_overrides

    messages = list(raw_messages(bag))
    pairs = pose_command_pairs(messages)
    own = context is None
    if own:
        context = Context()
        rclpy.init(context=context)
    params = dict(controller_params, use_sim_time=True, trigger='pose')
    executor = SingleThreadedExecutor(context=context)
    feeder = _Feeder(context=context)
    controller = ControllerNode(context=context,
                                parameter_overrides=parameter_overrides(params))
    for node in (feeder, feeder.player, controller):
        executor.add_node(node)
    worst, unanswered = 0.0, 0
    try:
        for m in messages:
            if leaf_name(m.topic) in ('reference', 'obstacles'):
                feeder.player.publish_raw(m)
        if not _spin_until(executor, lambda: controller.ready, max(timeout, 30.0)):
            raise RuntimeError('the controller did not accept the recorded reference and '
                               'obstacles')
        clock_class = message_class('rosgraph_msgs/msg/Clock')
        theirs = [deserialize_message(recorded.data, Float64MultiArray).data
                  for _, recorded, _ in pairs]
        for k, (pose, _, clock) in enumerate(pairs):
            if clock is None:  # no /clock recorded: time the controller by the pose stamp
                stamp = deserialize_message(pose.data, message_class(pose.msgtype)).header.stamp
                clock = RawMessage('/clock', 'rosgraph_msgs/msg/Clock', 0,
                                   serialize_message(Clock(clock=stamp)))
            t = deserialize_message(clock.data, clock_class).clock
            target = t.sec * 10**9 + t.nanosec
            feeder.player.publish_raw(clock)
            _spin_until(executor, lambda target=target:
                        controller.get_clock().now().nanoseconds >= target, timeout)
            feeder.player.publish_raw(pose)
            _spin_until(executor, lambda k=k: len(feeder.answers) > k, timeout)
        # late answers still count; the k-th answer belongs to the k-th pose
        _spin_until(executor, lambda: len(feeder.answers) >= len(pairs), timeout)
        for ours, recorded in zip(feeder.answers, theirs):
            difference = np.abs(np.asarray(ours, dtype=float) - np.asarray(recorded))
            worst = max(worst, float(np.max(difference)))
        unanswered = max(0, len(pairs) - len(feeder.answers))
    finally:
        for node in (controller, feeder.player, feeder):
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        if own:
            rclpy.try_shutdown(context=context)
    return RerunReport(len(pairs) - unanswered, unanswered, worst)
