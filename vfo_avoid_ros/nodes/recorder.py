"""``recorder`` node: record topics as raw CDR into a crash-safe rosbag2 MCAP bag.

Parameters
----------
output : str
    Bag folder to create (default ``rosbag2_<date>-<time>`` in the working directory).
topics : string array
    Topic names; relative names resolve in the node's namespace.  Defaults to every
    topic of this package plus ``/clock``.  Types of the package topics are known;
    other topics are subscribed once they appear in the ROS graph.
compression : str
    ``'none'`` or ``'zstd'`` (MCAP chunk compression).
flush_period : float
    Seconds after which a received message is on disk (chunk closed, file fsync'ed).

SIGINT and SIGTERM shut the context down; the spin loop ends and the bag is
closed (summary + metadata.yaml) before the process exits.  After SIGKILL or a
power loss at most ``flush_period`` of messages is missing from the MCAP file;
``vfo_avoid_ros.bag.recover.recover_bag`` turns it into a valid bag.
"""

from __future__ import annotations

from collections.abc import Sequence
import signal
import time
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from vfo_avoid_ros.bag.writer import BagWriter
from vfo_avoid_ros.config.nodes import RECORDER_NODE, RecorderParams
from vfo_avoid_ros.config.topics import BEST_EFFORT_TOPICS, LATCHED_TOPICS, PACKAGE_TOPICS
from vfo_avoid_ros.conversion.message_types import message_class
from vfo_avoid_ros.nodes.params import ParameterSet

#: the recorder's subscriptions keep every message DDS received until the recorder took
#: it (KEEP_ALL, reliable where the publisher offers it): a recorder that lags by seconds
#: (a slow disk, a busy machine) loses nothing, its queue grows meanwhile. The DDS threads
#: receive and acknowledge while the executor is busy, so the publishers' own histories
#: (nodes.qos.RELIABLE, depth 100) are freed at once.
HISTORY = HistoryPolicy.KEEP_ALL
DISCOVERY_PERIOD = 0.5


def _qos_time(duration: Duration) -> QosTime:
    sec, nsec = divmod(duration.nanoseconds, 10**9)
    return QosTime(sec, nsec)


def _enum(enum: Any, name: str) -> Any:
    return enum.__members__.get(name, enum.UNKNOWN)


def to_bag_qos(profile: QoSProfile) -> Qos:
    """Convert an rclpy QoS profile into the rosbags QoS record stored in the bag."""
    return Qos(
        _enum(QosHistory, profile.history.name),
        profile.depth,
        _enum(QosReliability, profile.reliability.name),
        _enum(QosDurability, profile.durability.name),
        _qos_time(profile.deadline),
        _qos_time(profile.lifespan),
        _enum(QosLiveliness, profile.liveliness.name),
        _qos_time(profile.liveliness_lease_duration),
        profile.avoid_ros_namespace_conventions,
    )


def adapted_qos(default: QoSProfile, offered: Sequence[QoSProfile]) -> QoSProfile:
    """Return a subscription profile compatible with every offered one (``default`` if none)."""
    if not offered:
        return default
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return QoSProfile(
        history=HISTORY,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def incompatible(subscription: QoSProfile, publisher: QoSProfile) -> bool:
    """Tell whether DDS will not match this subscription with this publisher."""
    return ((subscription.reliability == ReliabilityPolicy.RELIABLE
             and publisher.reliability == ReliabilityPolicy.BEST_EFFORT)
            or (subscription.durability == DurabilityPolicy.TRANSIENT_LOCAL
                and publisher.durability == DurabilityPolicy.VOLATILE))


def default_output() -> str:
    """rosbag2's default bag name for now."""
    return time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


class Recorder(Node):
    """Subscribe raw to the configured topics and write every message to a bag."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(RECORDER_NODE, **kwargs)
        self.params = ParameterSet(self, RecorderParams)
        p = self.params.value
        output, names = p.output or default_output(), p.topics
        compression, flush_period = p.compression, p.flush_period
        self._known = {self.resolve_topic_name(k): v for k, v in PACKAGE_TOPICS.items()}
        self._latched = {self.resolve_topic_name(k) for k in LATCHED_TOPICS}
        self._best_effort = {self.resolve_topic_name(k) for k in BEST_EFFORT_TOPICS}
        self._writer = BagWriter(output, compression=compression, flush_period=flush_period)
        self._writer.open()
        self._subscriptions_by_topic: dict[str, Any] = {}
        self._subscription_qos: dict[str, tuple[QoSProfile, str]] = {}
        self._pending: set[str] = set()
        for name in dict.fromkeys(self.resolve_topic_name(n) for n in names):
            if name in self._known:
                self._subscribe(name, self._known[name])
            else:
                self._pending.add(name)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(flush_period, self._writer.flush, clock=steady)
        self._discovery = self.create_timer(DISCOVERY_PERIOD, self._discover, clock=steady)
        self._discover()
        self.get_logger().info(
            f'recording {sorted(self._subscriptions_by_topic)} to {self._writer.path}'
            + (f', waiting for {sorted(self._pending)}' if self._pending else '')
        )

    @property
    def writer(self) -> BagWriter:
        """The bag being written."""
        return self._writer

    @property
    def subscribed_topics(self) -> list[str]:
        """Fully qualified names of the topics subscribed so far."""
        return sorted(self._subscriptions_by_topic)

    def _default_qos(self, topic: str) -> QoSProfile:
        if topic in self._latched:
            return QoSProfile(
                history=HISTORY,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL,
            )
        reliability = ReliabilityPolicy.RELIABLE
        if topic in self._best_effort:
            reliability = ReliabilityPolicy.BEST_EFFORT
        return QoSProfile(
            history=HISTORY, reliability=reliability, durability=DurabilityPolicy.VOLATILE
        )

    def _offered(self, topic: str) -> list[QoSProfile]:
        return [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]

    def _subscribe(self, topic: str, msgtype: str) -> None:
        qos = adapted_qos(self._default_qos(topic), self._offered(topic))

        def callback(data: bytes, info: dict) -> None:
            self._on_message(topic, msgtype, data, info)

        self._subscriptions_by_topic[topic] = self.create_subscription(
            message_class(msgtype), topic, callback, qos, raw=True
        )
        self._subscription_qos[topic] = (qos, msgtype)

    def _adapt(self) -> None:
        """Resubscribe where a publisher appeared that the subscription cannot match.

        A reliable subscription does not hear a best-effort publisher (a robot's pose),
        nor a transient-local one a volatile publisher (``ros2 topic pub``): as
        ``ros2 bag record`` does, the subscription follows the publishers it finds.
        """
        for topic, (qos, msgtype) in list(self._subscription_qos.items()):
            if any(incompatible(qos, offered) for offered in self._offered(topic)):
                self.destroy_subscription(self._subscriptions_by_topic.pop(topic))
                self._subscribe(topic, msgtype)
                self.get_logger().info(f'{topic}: subscription QoS adapted to its publishers')

    def _discover(self) -> None:
        self._adapt()
        if not self._pending:
            return
        for topic, types in self.get_topic_names_and_types():
            if topic not in self._pending:
                continue
            self._pending.discard(topic)
            msgtype = types[0]
            if len(types) > 1:
                self.get_logger().warning(f'{topic} has several types {types}; using {msgtype}')
            if not self._writer.knows_type(msgtype):
                self.get_logger().error(f'cannot record {topic}: unknown type {msgtype}')
                continue
            self._subscribe(topic, msgtype)
            self.get_logger().info(f'discovered {topic} [{msgtype}]')

    def _on_message(self, topic: str, msgtype: str, data: bytes, info: dict) -> None:
        if self._writer.closed:
            return
        if not self._writer.has_topic(topic):
            offered = [to_bag_qos(p) for p in self._offered(topic)]
            self._writer.add_topic(topic, msgtype, offered_qos=offered)
        stamp = self.get_clock().now().nanoseconds
        self._writer.write(topic, data, stamp, publish_time=info.get('source_timestamp', stamp))

    def close(self) -> None:
        """Close the bag (idempotent)."""
        self._writer.close()

    def destroy_node(self) -> None:
        """Close the bag, then destroy the node."""
        self.close()
        super().destroy_node()


def _sigint_after_rclpy(signum: int, frame: object) -> None:
    """Python-level SIGINT handler; rclpy's own handler has already shut the context down."""


def spin_until_shutdown(node: Node, executor: Executor | None = None) -> None:
    """Spin ``node`` (on ``executor``, default rclpy's) until its context is shut down.

    The shutdown can land while a callback talks to rcl (the discovery timer asking for
    a topic's publishers): that call then fails with "context is invalid". Such an error,
    raised once the context is no longer ok, is the shutdown and ends the spin like
    ExternalShutdownException; any error while the context is ok is raised.
    """
    try:
        rclpy.spin(node, executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:  # noqa: B902 - re-raised unless it is the shutdown racing a callback
        if node.context.ok():
            raise


def main(args: list[str] | None = None) -> None:
    """Console entry point.

    SIGINT gets a no-op Python handler *before* ``rclpy.init`` so that rclpy's handler
    (which chains to it) only shuts the context down: the default KeyboardInterrupt
    could fire in the middle of an MCAP write and corrupt the chunk being built.
    Both SIGINT and SIGTERM therefore end the spin (:func:`spin_until_shutdown`), and
    the bag is closed.
    """
    signal.signal(signal.SIGINT, _sigint_after_rclpy)
    rclpy.init(args=args)
    node = None
    try:
        node = Recorder()
        spin_until_shutdown(node)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
