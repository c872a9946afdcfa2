"""The 'timer' trigger's commands sent at a fixed phase of their tick.

An rclpy timer's callback starts a little after the time the tick was due (the kernel's
wake-up, the executor's dispatch in Python: a few tenths of a millisecond, more when
other callbacks run first), and the step then takes its own time (longer when the
screening or the freezing has work to do). Both vary from tick to tick, and a command
published as soon as it is computed carries that variation into the period between two
commands, which is what the drive sees. Sent at ``phase`` after the tick's due time, the
commands keep the timer's period whatever the dispatch and the step took, as long as the
two fit in ``phase``; a later command goes out at once. The price is ``phase`` of latency
(minus the time the step took anyway).

The due time comes from the timer itself (rcl keeps its schedule: the next call is due
one period after this one was): at the start of the callback,
``now + time_until_next_call - period``. On the node clock of a simulation (use_sim_time)
the phase is not kept: waiting there is in simulated time.
"""

from __future__ import annotations

import time
from typing import Callable, Optional

from rclpy.timer import Timer


class CommandPhase:
    """Hold each command of a timer's tick until ``phase`` seconds after the tick was due."""

    def __init__(self, timer: Timer, now_ns: Callable[[], int], phase: float) -> None:
        """``now_ns``: the timer's clock (system time); ``phase`` [s], 0: send at once.

        A phase beyond half the timer's period is held to half the period.
        """
        self._timer = timer
        self._now_ns = now_ns
        self.phase = phase
        self._due_ns: Optional[int] = None
        self._hold_ns = 0
        self.held = 0      # commands held back to their phase
        self.overran = 0   # commands computed after their phase: sent at once

    def tick(self) -> None:
        """Note the due time of the tick whose callback is starting."""
        until_next = self._timer.time_until_next_call()
        period_ns = self._timer.timer_period_ns
        self._hold_ns = min(int(round(self.phase * 1e9)), period_ns // 2)
        if self._hold_ns <= 0 or until_next is None:   # no phase, or the timer is cancelled
            self._due_ns = None
            return
        self._due_ns = self._now_ns() + until_next - period_ns + self._hold_ns

    def wait(self) -> None:
        """Sleep until the noted tick's phase (at most the phase); then forget the tick."""
        due, self._due_ns = self._due_ns, None
        if due is None:
            return
        wait_ns = min(due - self._now_ns(), self._hold_ns)
        if wait_ns > 0:
            self.held += 1
            time.sleep(wait_ns * 1e-9)
        else:
            self.overran += 1
