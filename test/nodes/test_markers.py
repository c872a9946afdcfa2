"""nodes.markers: obstacle markers asked for once someone listens, at most markers_rate."""

from __future__ import annotations

from rclpy.clock import Clock, ClockType
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.markers import ObstacleMarkers
from vfo_avoid_ros.nodes.timers import OneShots
from visualization_msgs.msg import MarkerArray


def _markers(h, rate: float, asked: list) -> ObstacleMarkers:
    return ObstacleMarkers(h.node, OneShots(h.node, Clock(clock_type=ClockType.STEADY_TIME)),
                           lambda: rate, lambda: asked.append(1))


def test_markers_are_asked_for_once_a_listener_comes(h):
    asked = []
    markers = _markers(h, 100.0, asked)
    markers.request()
    h.spin_for(0.1)
    assert markers.wanted and asked == []                 # nobody listens
    got = h.collect(MarkerArray, 'obstacle_markers', qos.LATCHED)
    h.spin_until(lambda: asked, what='the periodic check to find the listener')
    assert not markers.wanted and asked == [1]
    markers.publish(MarkerArray())
    h.spin_until(lambda: got, what='the markers')


def test_markers_rate_holds_a_second_request_back(h):
    asked = []
    markers = _markers(h, 2.0, asked)                     # one per 0.5 s
    h.collect(MarkerArray, 'obstacle_markers', qos.LATCHED)
    h.spin_until(lambda: h.matched(markers.publisher), what='the listener')
    markers.request()
    markers.request()
    assert asked == [1] and markers.wanted                # the second waits its turn
    h.spin_until(lambda: len(asked) == 2, what='the held back request')
    assert not markers.wanted
