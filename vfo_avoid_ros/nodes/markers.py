"""The controller's obstacle markers: built off the control path, once someone listens.

The markers of the obstacle list in force are asked for (``request``) whenever a list is
put in force or markers_rate changes; they are built in the input process (nodes.
input_prep, kind 'markers') only once ``obstacle_markers`` has a listener, and at most
markers_rate times a second: a list that comes sooner waits for a one-shot timer, and the
markers then drawn are the newest list's. A periodic check looks for a first listener.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable

from rclpy.node import Node
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.timers import OneShots
from visualization_msgs.msg import MarkerArray

#: how often the controller looks for a first listener of obstacle_markers [s]
MARKER_CHECK_PERIOD = 0.5


class ObstacleMarkers:
    """Ask for the markers of the list in force at markers_rate; publish them latched."""

    def __init__(self, node: Node, shots: OneShots, rate: Callable[[], float],
                 ask: Callable[[], None]) -> None:
        """``rate``: markers_rate [1/s]; ``ask``: submit the markers' preparation.

        ``shots``: the node's steady one-shots (nodes.timers), for a list that came too
        soon; the periodic check runs on their clock.
        """
        self._rate, self._ask = rate, ask
        self.publisher = node.create_publisher(MarkerArray, 'obstacle_markers', qos.LATCHED,
                                               event_callbacks=qos.no_events())
        self.wanted = False           # the list in force has no markers out yet
        self._asked = -math.inf       # steady time markers were last asked for
        node.create_timer(MARKER_CHECK_PERIOD, self._if_due, clock=shots.clock)
        # its one-shot (shared, nodes.timers): when markers_rate allows the markers of a
        # list that came too soon
        self._shots = shots

    def request(self) -> None:
        """Ask for the markers of the list in force (once someone listens, at markers_rate)."""
        self.wanted = True
        self._if_due()

    def publish(self, markers: Any) -> None:
        """Publish prepared markers (serialized already)."""
        self.publisher.publish(markers)

    def _if_due(self) -> None:
        self._shots.cancel(self._if_due)
        if not self.wanted or self.publisher.get_subscription_count() == 0:
            return   # nothing new, or nobody listens: the periodic check looks again
        now = time.monotonic()
        wait = self._asked + 1.0 / self._rate() - now
        if wait > 0.0:
            self._shots.arm(self._if_due, wait)
            return
        self.wanted, self._asked = False, now
        self._ask()
