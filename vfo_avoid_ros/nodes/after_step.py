"""Prepared inputs put in force in the slack after a control step (nodes.slow_inputs).

An input prepared while steps run goes in at once if the last step ended less than SLACK
control periods ago (the next step is then at least half a period away: the swap uses
the slack after a command, not the moments before a tick); later in the period it waits
for the end of the next step (``end_of_step``). While no step runs (none for STEP_WAIT
control periods) it goes in at once, and a one-shot timer puts the waiting ones in should
the next step not come: STEP_WAIT periods after the last step's end, measured on the
same steady time as the steps' ends (the timer only wakes the check). Issue 25: an input
waited up to a whole period (22 ms at 45 Hz) for a step's end; now at most half a period.
"""

from __future__ import annotations

import time
from typing import Any, Callable, List, Optional, Tuple

from vfo_avoid_ros.nodes.timers import OneShots

#: (kind, (serialized message, prepared result, its stages since arrival)) waiting for a step
Prepared = Tuple[str, Tuple[Any, Any, Any]]
#: an input prepared within this many control periods of a step's end goes in at once
SLACK = 0.5
#: steps count as running for this many control periods after one: an input prepared
#: later goes in at once (no pose yet, poses stopped)
STEP_WAIT = 1.5


class AfterStep:
    """The prepared inputs waiting for a step's end, put in force in their order."""

    def __init__(self, shots: OneShots, period: Callable[[], float],
                 put: Callable[[str, Tuple[Any, Any, Any]], None],
                 now: Optional[Callable[[], float]] = None) -> None:
        """``period``: the control period [s]; ``put``: puts one input in force.

        ``shots``: the node's steady one-shots (nodes.timers), for the inputs overdue;
        ``now``: the steady time [s] the steps' ends are measured on (None: time.monotonic).
        """
        self._period, self._put = period, put
        self._now = now if now is not None else lambda: time.monotonic()
        self.waiting: List[Prepared] = []
        self._last_step: Optional[float] = None   # steady time of the last step's end
        # its one-shot (shared, nodes.timers): a step wait after an input was prepared
        # while steps ran
        self._shots = shots

    def take(self, kind: str, prepared: Tuple[Any, Any, Any]) -> None:
        """Take a prepared input: in force now, or at the end of the next step (see above)."""
        self.waiting.append((kind, prepared))
        period = self._period()
        since = None if self._last_step is None else self._now() - self._last_step
        if since is None or since < SLACK * period or since > STEP_WAIT * period:
            self._put_waiting()   # the next step is far enough, or none to wait for
            return
        if len(self.waiting) == 1:   # should no step come; not later for the next ones
            self._shots.arm(self._overdue, STEP_WAIT * period - since)

    def end_of_step(self) -> None:
        """Put the waiting inputs in force, in order: a step's command is out."""
        self._put_waiting()
        self._last_step = self._now()

    def holds(self, kind: str) -> bool:
        """Tell whether an input of ``kind`` waits for a step."""
        return any(item[0] == kind for item in self.waiting)

    def drop(self, kind: str) -> None:
        """Drop the waiting inputs of ``kind``."""
        self.waiting = [item for item in self.waiting if item[0] != kind]

    def _overdue(self) -> None:
        if not self.waiting or self._last_step is None:
            return   # a step came since and put them in
        left = STEP_WAIT * self._period() - (self._now() - self._last_step)
        if left > 0.0:   # the steps' time says they still run: check again then
            self._shots.arm(self._overdue, left)
            return
        self._put_waiting()

    def _put_waiting(self) -> None:
        waiting, self.waiting = self.waiting, []
        for kind, prepared in waiting:
            self._put(kind, prepared)
