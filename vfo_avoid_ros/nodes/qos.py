"""QoS profiles of the package's topics and a subscription for latched inputs.

DDS matching (checked in test_nodes_controller.py on this rmw): a TRANSIENT_LOCAL
subscription matches only TRANSIENT_LOCAL publishers (a VOLATILE one is "incompatible
QoS" and delivers nothing); a VOLATILE subscription matches both but receives no history.
So ``subscribe_latched`` keeps two subscriptions on one topic: a TRANSIENT_LOCAL one
(late joiners get the scenario's latched reference and obstacles; its QoS can be
overridden with ``qos_overrides./<topic>.subscription.*`` parameters) and a VOLATILE one
(a plain ``ros2 topic pub`` works). A latched publisher reaches both; the duplicate is
dropped by its source timestamp: a message is used only when it was published after the
last one used.

Event handlers: rclpy gives every publisher and subscription two by default (incompatible
QoS, incompatible type), and its executor waits on and polls each of them at every wake.
On the control path (the pose subscription, the command and state publishers) that
is most of the executor's work between a pose and its command, so those endpoints are
created with ``no_events()``: a QoS or type mismatch is still reported, by the other side's
default handler. The latched inputs keep one incompatible-QoS handler each, on their
VOLATILE subscription (a best-effort obstacle publisher would otherwise deliver nothing
without a word); the TRANSIENT_LOCAL one has none.
"""

from __future__ import annotations

from typing import Any, Callable

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSPolicyKind,
    QoSProfile,
    ReliabilityPolicy,
)
from rclpy.qos_overriding_options import QoSOverridingOptions

#: the topic of every node's parameter events (rclpy's publisher)
PARAMETER_EVENTS = '/parameter_events'
#: reference, obstacles, obstacle_markers: the last message kept for late joiners
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: the VOLATILE companion of a latched input
LATCHED_COMPANION = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                               reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.VOLATILE)
#: wheel_velocities, controller_state, joint_states, pose publisher: a reliable reader (the
#: recorder on a busy machine) may lag 100 messages (2.2 s at 45 Hz, 0.2 s of 512 Hz
#: joint_states) before the writer's history lets one go
RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
#: pose subscription: best effort matches reliable and best-effort publishers alike
SENSOR = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                    reliability=ReliabilityPolicy.BEST_EFFORT,
                    durability=DurabilityPolicy.VOLATILE)
#: /clock publisher (rclpy's time source subscribes best effort, depth 1)
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                   reliability=ReliabilityPolicy.BEST_EFFORT,
                   durability=DurabilityPolicy.VOLATILE)


def no_events(subscription: bool = False) -> Any:
    """Return event callbacks that create no event handler (see the module docstring)."""
    if subscription:
        return SubscriptionEventCallbacks(use_default_callbacks=False)
    return PublisherEventCallbacks(use_default_callbacks=False)


def quiet_publisher(node: Node, publisher: Any) -> int:
    """Take a publisher's event handlers (rclpy's defaults) out of the node's wait set.

    For publishers that rclpy creates with its default handlers (the node's
    ``/parameter_events``): each handler is a waitable the executor polls at every wake,
    between a pose and its command too. A QoS or type mismatch is still reported by the
    other side's handler. Return how many handlers were removed.
    """
    handlers, publisher.event_handlers = list(publisher.event_handlers), []
    for handler in handlers:
        node.remove_waitable(handler)
        handler.destroy()
    return len(handlers)


def quiet_parameter_events(node: Node) -> int:
    """``quiet_publisher`` on the node's own ``/parameter_events`` publisher (rclpy's).

    Once per node, when it is made (a lifecycle node's configure and cleanup leave it
    alone). Return how many handlers were removed.
    """
    return sum(quiet_publisher(node, publisher) for publisher in node.publishers
               if publisher.topic_name == PARAMETER_EVENTS)


def overridable(durability: bool = False) -> QoSOverridingOptions:
    """Let users override history, depth, reliability (and durability) by parameters."""
    if not durability:
        return QoSOverridingOptions.with_default_policies()
    return QoSOverridingOptions([QoSPolicyKind.HISTORY, QoSPolicyKind.DEPTH,
                                 QoSPolicyKind.RELIABILITY, QoSPolicyKind.DURABILITY])


class LatchedSubscription:
    """A TRANSIENT_LOCAL plus a VOLATILE subscription on one topic, deduplicated."""

    def __init__(self, node: Node, msg_type: Any, topic: str,
                 callback: Callable[[Any], None], raw: bool = False) -> None:
        """``raw``: the callback gets the serialized message (bytes), as rclpy's ``raw``."""
        self._callback = callback
        self._last_stamp = -1
        # a volatile publisher is incompatible with the latched subscription, and served
        # by the volatile one: no handler there (a waitable is executor work at each wake)
        quiet = SubscriptionEventCallbacks(use_default_callbacks=False)
        warn = SubscriptionEventCallbacks(
            incompatible_qos=lambda event: node.get_logger().warning(
                f'{topic}: a publisher with incompatible QoS ({event.last_policy_kind}) '
                'delivers nothing: publish it reliable'),
            use_default_callbacks=False)
        self.latched = node.create_subscription(
            msg_type, topic, self._on_message, LATCHED,
            qos_overriding_options=overridable(durability=True), event_callbacks=quiet,
            raw=raw)
        self.volatile = node.create_subscription(
            msg_type, topic, self._on_message, LATCHED_COMPANION, event_callbacks=warn,
            raw=raw)

    def _on_message(self, msg: Any, info: Any) -> None:
        stamp = int(info.get('source_timestamp') or 0)
        if stamp and stamp <= self._last_stamp:
            return  # the same message through the other subscription, or an older one
        self._last_stamp = max(self._last_stamp, stamp)
        self._callback(msg)
