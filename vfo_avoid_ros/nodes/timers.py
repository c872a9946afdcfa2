"""Small helpers for rclpy timers: periods in ns, one-shot timers and shared one-shots.

Every timer of a node is in its executor's wait set: rclpy builds it into the wait set,
polls it and (nodes.executor) takes its triggers at every wake, also while it is
cancelled, between a pose and its command as well as right after it. A node's one-shot
deadlines (the step the command spacing put off, the inputs overdue for a step, the
markers held back by markers_rate) are rarely armed, so they share one timer
(``one_shots``), armed for the earliest deadline.
"""

from __future__ import annotations

from typing import Any, Callable, Dict
import weakref

from rclpy.clock import Clock
from rclpy.node import Node
from rclpy.timer import Timer


def period_ns(seconds: float) -> int:
    """Return a timer period of ``seconds`` in ns (at least 1)."""
    return max(1, int(round(seconds * 1e9)))


def arm_once(timer: Timer, seconds: float) -> None:
    """Make a one-shot timer (its callback cancels it) fire ``seconds`` from now."""
    timer.timer_period_ns = period_ns(seconds)
    timer.reset()


class OneShots:
    """One-shot deadlines on one timer of ``clock``: each callback runs once when due."""

    def __init__(self, node: Node, clock: Clock) -> None:
        self.clock = clock
        self.timer = node.create_timer(1.0, self._fire, clock=clock, autostart=False)
        self._due: Dict[Callable[[], None], int] = {}   # callback -> deadline [ns]

    def arm(self, callback: Callable[[], None], seconds: float) -> None:
        """Run ``callback`` once, ``seconds`` from now (a callback armed already: moved)."""
        self._due[callback] = self._now_ns() + period_ns(seconds)
        self._schedule()

    def cancel(self, callback: Callable[[], None]) -> None:
        """Forget ``callback``'s deadline (none: nothing happens)."""
        if self._due.pop(callback, None) is not None:
            self._schedule()

    def armed(self, callback: Callable[[], None]) -> bool:
        """Tell whether ``callback`` waits for its deadline."""
        return callback in self._due

    def _now_ns(self) -> int:
        return self.clock.now().nanoseconds

    def _schedule(self) -> None:
        """Arm the timer for the earliest deadline, or cancel it (none)."""
        if not self._due:
            self.timer.cancel()
            return
        arm_once(self.timer, max(1, min(self._due.values()) - self._now_ns()) * 1e-9)

    def _fire(self) -> None:
        now = self._now_ns()
        ready = [cb for cb, at in sorted(self._due.items(), key=lambda item: item[1])
                 if at <= now]
        for callback in ready:
            del self._due[callback]
        self._schedule()
        for callback in ready:
            callback()


#: each node's OneShots, per clock type (the node owns them: gone with it)
_SHARED: 'weakref.WeakKeyDictionary[Node, Dict[Any, OneShots]]' = weakref.WeakKeyDictionary()


def one_shots(node: Node, clock: Clock) -> OneShots:
    """Return the OneShots of ``node`` on ``clock``'s type, made at the first call.

    One per node and clock type; made anew once its timer was destroyed (a lifecycle
    node's cleanup releases it).
    """
    per_clock = _SHARED.setdefault(node, {})
    shots = per_clock.get(clock.clock_type)
    if shots is None or shots.timer not in node.timers:
        shots = per_clock[clock.clock_type] = OneShots(node, clock)
    return shots
