"""Obstacle lists parsed in the controller's own thread, in force without the child.

A list of 10,000 rows is 320 KB: sent to the child process and its prepared zones and
k-d tree sent back (770 KB), it crossed the pipe in about 4 ms on a quiet machine and
45 ms beside CPU-bound programs at normal scheduling, where each chunk waits for the
other process to be scheduled; it also queued behind a Path being prepared (issue 25:
the first list came into force 106 ms after it arrived). Parsing it is vectorised
(about 0.6 ms for 10,000 rows, numpy) and the k-d tree of its centres is built with the
interpreter lock released (about 1.8 ms), so this thread of its own (latest wins,
nodes.input_worker) parses the list, builds the tree and hands the zones to the
executor: the child is not on the path to in force. The child then takes the list as
its mirror and runs the scene checks (A1, A3, margins, moving zones), whose report
follows (nodes.slow_inputs).
"""

from __future__ import annotations

from typing import Tuple

from rclpy.node import Node
from vfo_avoid_ros.nodes.input_prep import ObstaclesResult, parse_obstacles, Situation, Stages
from vfo_avoid_ros.nodes.input_worker import Apply, InputWorker, Refuse


class ObstacleIntake:
    """One thread that parses the latest obstacle list and builds its search tree."""

    def __init__(self, node: Node, take: Apply, refuse: Refuse) -> None:
        """``take('obstacles', (data, ObstaclesResult, Stages))`` runs on the executor.

        ``refuse('obstacles', err)`` on this thread, for a list that does not parse.
        """
        self._worker = InputWorker(node, lambda kind, item: self.parse(item), take, refuse,
                                   name='obstacles')

    def submit(self, item: Tuple[bytes, Situation, Stages]) -> None:
        """Queue (serialized list, its Situation, its Stages since arrival): latest wins."""
        self._worker.submit('obstacles', item)

    @property
    def thread_id(self) -> int:
        """Return the native id of the thread."""
        return self._worker.thread_id

    @property
    def idle(self) -> bool:
        """Tell whether no list waits, is being parsed or waits to be handed over."""
        return self._worker.idle

    @property
    def worker(self) -> InputWorker:
        """Return the InputWorker of the thread (its counts: prepared, superseded)."""
        return self._worker

    @staticmethod
    def parse(item: Tuple[bytes, Situation, Stages]) -> Tuple[bytes, ObstaclesResult, Stages]:
        """Parse one list and build its search tree (this thread; raises to refuse it)."""
        data, situation, stages = item
        stages.mark('queued')
        result = parse_obstacles(data, situation)
        stages.mark('parsed')
        result.obstacles.prepare_search()
        stages.mark('tree')
        return data, result, stages

    def stop(self) -> None:
        """Stop the thread (a list pending is dropped)."""
        self._worker.stop()
