"""A test-side node and executor for the node tests: publish, collect, spin until."""

from __future__ import annotations

import itertools
import time
from typing import Any, Callable, List, Optional

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from vfo_avoid_ros.nodes import qos

_NAMESPACES = itertools.count()
#: what ``collect`` subscribes with unless told: reliable and KEEP_ALL, so that a test
#: that counts messages loses none while its thread waits for a busy CPU
EVERY_MESSAGE = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.VOLATILE)
#: wall-clock limit [s] of ``spin_until``: a busy machine is slow, only a hang gets there
HANG = 30.0
#: the emulator's lockstep_timeout where a test counts on none: no busy machine reaches
#: it (a lost pose or command fails a test's own wall-clock limit first)
NO_LOCKSTEP_TIMEOUT = 3600.0


def unique_namespace() -> str:
    """Return a namespace no other test of this process uses."""
    return f'/t{next(_NAMESPACES)}'


class Harness:
    """One helper node plus an executor that also spins the nodes under test."""

    def __init__(self, context: Context) -> None:
        self.context = context
        self.namespace = unique_namespace()
        self.node = rclpy.create_node('harness', namespace=self.namespace, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self._nodes: List[Node] = [self.node]

    def add(self, factory: Callable[..., Node], **params: Any) -> Node:
        """Create a node under test in the harness namespace with parameter overrides."""
        node = factory(context=self.context, namespace=self.namespace,
                       parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
        self._nodes.append(node)
        self.executor.add_node(node)
        return node

    def add_node(self, node: Node) -> Node:
        """Spin (and destroy at the end) a node made by the test."""
        self._nodes.append(node)
        self.executor.add_node(node)
        return node

    def remove(self, node: Node) -> None:
        """Destroy a node before the end of the test."""
        self.executor.remove_node(node)
        self._nodes.remove(node)
        node.destroy_node()

    def publisher(self, msg_type: Any, topic: str, profile=qos.RELIABLE) -> Any:
        return self.node.create_publisher(msg_type, topic, profile)

    def collect(self, msg_type: Any, topic: str, profile=EVERY_MESSAGE,
                callback: Optional[Callable[[Any], None]] = None) -> List[Any]:
        """Subscribe and keep every message in the returned list."""
        received: List[Any] = []

        def on_message(msg: Any) -> None:
            received.append(msg)
            if callback is not None:
                callback(msg)

        self.node.create_subscription(msg_type, topic, on_message, profile)
        return received

    def spin_until(self, done: Callable[[], bool], timeout: float = HANG,
                   what: str = 'condition') -> None:
        """Spin everything until ``done()``; fail the test after ``timeout`` seconds."""
        deadline = time.monotonic() + timeout
        while not done():
            assert time.monotonic() < deadline, f'timed out waiting for {what}'
            self.executor.spin_once(timeout_sec=0.02)

    def spin_for(self, seconds: float) -> None:
        """Spin for a while (to let messages that must NOT arrive have their chance)."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def matched(self, entity: Any) -> bool:
        """Tell whether a publisher has a subscriber (or a subscription a publisher) yet."""
        count = getattr(entity, 'get_subscription_count', None) or entity.get_publisher_count
        return count() > 0

    def close(self) -> None:
        for node in reversed(self._nodes):
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()
