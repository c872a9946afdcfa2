"""The package's executor: rclpy's SingleThreadedExecutor without the empty wakes.

rclpy (7.1.x) triggers the executor's own guard condition twice around every callback it
runs (``Executor._make_handler``: once the entity is taken, once its callback ended), so
that a wait set built while a callback runs is rebuilt with the entities it changed; rcl
triggers a timer's guard condition when the timer is reset (the 'pose' trigger's watchdog
after every pose), so that a wait already blocked computes its timeout again. In one
thread no wait is built or blocked while a callback runs: the next wait set is built
afterwards from the nodes' entities as they are then, and its timeout from the timers'
schedules as they are then. Those triggers only make that next wait return at once with
nothing to run, and the executor builds a whole wait set a second time (Python per
entity: with the controller's some 28 entities that was the larger part of its CPU at
45 Hz).

``LeanExecutor`` takes them right after each ``spin_once``, with a wait that does not
block on the executor's guard condition and the timers of steady or system clocks. A
trigger from another thread (a task created, a node added, a timer reset) that comes
before is taken with them, and what it stands for is seen by the wait built next, which
is built after; one that comes later wakes the next wait as before. Timers on a ROS time
clock are left out: under simulated time their guard condition is what wakes a wait when
the clock jumps past their due time, a trigger that must not be taken.

The guard condition is rclpy's ``Executor._guard`` (rclpy 7.1.x); test_executor.py fails
should it change.
"""

from __future__ import annotations

from contextlib import ExitStack
from typing import List, Optional

from rclpy.clock import ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.timer import Timer


class LeanExecutor(SingleThreadedExecutor):
    """A SingleThreadedExecutor that takes the triggers a callback left behind."""

    def spin_once(self, timeout_sec: Optional[float] = None) -> None:
        """Run at most one callback (as rclpy's), then take the triggers it left."""
        super().spin_once(timeout_sec)
        self.take_triggers()

    def _wall_timers(self) -> List[Timer]:
        """Return the timers of the executor's nodes whose clock is steady or system time."""
        return [tmr for node in self.get_nodes() for tmr in node.timers
                if tmr.clock.clock_type != ClockType.ROS_TIME]

    def take_triggers(self) -> bool:
        """Take the triggers of the executor's guard condition; return whether it had one.

        The wall-clock timers' guard conditions are taken too (a timer that is due stays
        due: a wait does not take that). False also once the executor or its context is
        shut down.
        """
        guard = self._guard
        if guard is None or self._is_shutdown or not self.context.ok():
            return False
        timers = self._wall_timers()
        with ExitStack() as handles:
            for handle in (guard.handle, self.context.handle, *(t.handle for t in timers)):
                handles.enter_context(handle)
            wait_set = _rclpy.WaitSet(0, 1, len(timers), 0, 0, 0, self.context.handle)
            wait_set.clear_entities()
            wait_set.add_guard_condition(guard.handle)
            for tmr in timers:
                wait_set.add_timer(tmr.handle)
            wait_set.wait(0)
            return guard.handle.pointer in wait_set.get_ready_entities('guard_condition')
