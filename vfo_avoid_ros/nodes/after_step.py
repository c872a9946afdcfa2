"""Prepared inputs held for the end of the next control step (nodes.slow_inputs).

An input prepared while steps run waits for the end of the next step (``end_of_step``),
so that its swap uses the slack after a command; while no step runs (none for the step
wait, STEP_WAIT control periods) it goes in at once, and a one-shot timer puts the
waiting ones in should the next step not come.
"""

from __future__ import annotations

import time
from typing import Any, Callable, List, Optional, Tuple

from vfo_avoid_ros.nodes.timers import OneShots

#: (kind, (serialized message, prepared result, its stages since arrival)) waiting for a step
Prepared = Tuple[str, Tuple[Any, Any, Any]]


class AfterStep:
    """The prepared inputs waiting for a step's end, put in force in their order."""

    def __init__(self, shots: OneShots, step_wait: Callable[[], float],
                 put: Callable[[str, Tuple[Any, Any, Any]], None]) -> None:
        """``step_wait``: how long steps count as running after one [s]; ``put``: in force.

        ``shots``: the node's steady one-shots (nodes.timers), for the inputs overdue.
        """
        self._step_wait, self._put = step_wait, put
        self.waiting: List[Prepared] = []
        self._last_step: Optional[float] = None   # steady time of the last step's end
        # its one-shot (shared, nodes.timers): a step wait after an input was prepared
        # while steps ran
        self._shots = shots

    def take(self, kind: str, prepared: Tuple[Any, Any, Any]) -> None:
        """Take a prepared input: in force at the end of the next step, or now if none runs."""
        self.waiting.append((kind, prepared))
        if self._steps_stopped():
            self._put_waiting()   # no step to wait for
            return
        if len(self.waiting) == 1:   # should no step come; not later for the next ones
            self._shots.arm(self._overdue, self._step_wait())

    def end_of_step(self) -> None:
        """Put the waiting inputs in force, in order: a step's command is out."""
        self._put_waiting()
        self._last_step = time.monotonic()

    def drop(self, kind: str) -> None:
        """Drop the waiting inputs of ``kind``."""
        self.waiting = [item for item in self.waiting if item[0] != kind]

    def _overdue(self) -> None:
        if self.waiting:   # no step came since
            self._put_waiting()

    def _put_waiting(self) -> None:
        waiting, self.waiting = self.waiting, []
        for kind, prepared in waiting:
            self._put(kind, prepared)

    def _steps_stopped(self) -> bool:
        """Tell whether no control step ran for the step wait."""
        last = self._last_step
        return last is None or time.monotonic() - last > self._step_wait()
