"""Small helpers for rclpy timers: periods in ns, one-shot timers and shared one-shots.

Every timer of a node is in its executor's wait set: rclpy builds it into the wait set,
polls it and (nodes.executor) takes its triggers at every wake, also while it is
cancelled, between a pose and its command as well as right after it. A node's one-shot
deadlines (the step the command spacing put off, the inputs overdue for a step, the
markers held back by markers_rate) are rarely armed, so they share one timer
(``OneShots``), armed for the earliest deadline: the node makes one per clock type and
hands it to the collaborators that arm deadlines (nodes.controller).
"""

from __future__ import annotations

from typing import Callable, Dict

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
    """One-shot deadlines on one timer of ``clock``: each callback runs once when due.

    A node makes one per clock type and hands it to every collaborator that arms a
    deadline on that clock (the timer is the node's: a lifecycle cleanup destroys it).
    """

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
