"""nodes.qos.quiet_publisher: rclpy's default event handlers out of the wait set."""

from __future__ import annotations

from rcl_interfaces.msg import ParameterEvent
import rclpy
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.controller import ControllerNode
from vfo_avoid_ros.nodes.qos import PARAMETER_EVENTS


def test_a_quieted_publisher_still_publishes_and_is_destroyed_cleanly(h):
    node = h.add_node(rclpy.create_node('quiet', namespace=h.namespace, context=h.context))
    publisher = node.create_publisher(Float64MultiArray, 'quiet_out', qos.RELIABLE)
    handlers = list(publisher.event_handlers)
    assert handlers and all(w in node.waitables for w in handlers)
    assert qos.quiet_publisher(node, publisher) == len(handlers)
    assert not any(w in node.waitables for w in handlers) and publisher.event_handlers == []
    got = h.collect(Float64MultiArray, 'quiet_out')
    h.spin_until(lambda: h.matched(publisher), what='the subscriber')
    publisher.publish(Float64MultiArray(data=[1.0]))
    h.spin_until(lambda: got, what='the message')
    assert node.destroy_publisher(publisher)


def test_the_controller_keeps_no_handler_of_its_parameter_events_and_still_sends_them(h):
    node = h.add(ControllerNode)
    events = [p for p in node.publishers if p.topic_name == PARAMETER_EVENTS]
    assert len(events) == 1 and events[0].event_handlers == []
    got = h.collect(ParameterEvent, PARAMETER_EVENTS, qos.RELIABLE)
    h.spin_until(lambda: h.matched(events[0]), what='the parameter events subscriber')
    result, = node.set_parameters([Parameter('markers_rate', value=3.0)])
    assert result.successful, result.reason
    h.spin_until(lambda: any(e.node == node.get_fully_qualified_name() for e in got),
                 what='a parameter event')
