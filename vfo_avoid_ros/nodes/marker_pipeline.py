"""The obstacle markers' own child process and thread, at normal scheduling.

Markers are for a viewer. Building those of 10,000 obstacles (two SPHERE_LISTs of
10,000 points, about 0.5 MB serialized) took about 80 ms of CPU as message objects; they
are now written serialized from the arrays (conversion.marker_cdr, ~5 ms), markers_rate
times a second. In the input process, which runs under SCHED_FIFO so that Paths and
obstacle lists come into force at once (issue 25), they took that CPU ahead of every
normal process on the machine, the robot's pose source among them: with a new list of
10,000 obstacles at every republication the pose source paused for two to three times
longer with markers than without (benchmarks.ros, load part). Here they are built in a
second child that stays at normal scheduling, by a thread of their own that is not
raised either: an input never waits behind markers, and markers never run ahead of the
machine's other programs. Each request carries the obstacle table in force and the
frame, so the child keeps no state (nothing to restore when it is restarted).
"""

from __future__ import annotations

from typing import Callable, Optional, Tuple

import numpy as np
from rclpy.node import Node
from vfo_avoid_ros.nodes.input_prep import PreparerProcess, Stages
from vfo_avoid_ros.nodes.input_worker import Apply, InputWorker, Refuse
from vfo_avoid_ros.nodes.markers import ObstacleMarkers
from vfo_avoid_ros.nodes.timers import OneShots

#: the prepared markers, as the node's swap takes any prepared input: (frame, the
#: serialized MarkerArray, the Stages since the request)
Prepared = Tuple[str, bytes, Stages]


class MarkerPipeline:
    """Ask for markers (nodes.markers), build them in a normal child, publish them."""

    def __init__(self, node: Node, shots: OneShots, rate: Callable[[], float],
                 frame_id: Callable[[], str], table: Callable[[], np.ndarray],
                 take: Apply, refuse: Refuse) -> None:
        """``table``: the obstacle rows in force [x, y, r, R]; ``take``: the node's swap.

        ``shots``: the node's steady one-shots (nodes.markers holds a list back on them).

        ``take('markers', prepared)`` runs on the executor's thread (see Prepared);
        ``refuse('markers', err)`` on the markers thread when they could not be built.
        """
        self._frame_id, self._table = frame_id, table
        self._process = PreparerProcess(f'{node.get_name()}-markers')
        self._markers = ObstacleMarkers(node, shots, rate, self._ask)
        #: the latched obstacle_markers publisher
        self.publisher = self._markers.publisher
        self._worker = InputWorker(node, self._build, take, refuse,
                                   interrupt=self._process.stop, name='markers')

    @property
    def process_pid(self) -> Optional[int]:
        """Return the pid of the markers' child process (None: none yet)."""
        return self._process.pid

    @property
    def wanted(self) -> bool:
        """Tell whether the list in force has no markers out yet."""
        return self._markers.wanted

    def request(self) -> None:
        """Ask for the markers of the list in force (once someone listens, at markers_rate)."""
        self._markers.request()

    def publish(self, markers: bytes) -> None:
        """Publish built markers (serialized)."""
        self._markers.publish(markers)

    def _ask(self) -> None:
        self._worker.submit('markers', (self._table(), self._frame_id(), Stages()))

    def _build(self, kind: str, item: Tuple[np.ndarray, str, Stages]) -> Prepared:
        table, frame, stages = item
        return frame, self._process.call(kind, (table, frame)), stages

    def stop(self) -> None:
        """Stop the thread and the child (a request pending is dropped)."""
        self._worker.stop()
