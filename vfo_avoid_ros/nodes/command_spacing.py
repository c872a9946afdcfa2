"""No two commands closer together than half a control period.

After a stall, a subscriber used to get a burst of commands a few milliseconds apart
(each computed from a pose that had queued up). The newest-pose rule (nodes.pose_intake)
removes the queued poses; this guard removes what is left: a step due less than
``MIN_SPACING`` control periods after the last command is put off ('pose' trigger: it
runs on the newest pose once the spacing is over, from a one-shot timer) or skipped
('timer' trigger: the next tick comes a period later). Each is counted (``deferred``).
Not under simulated time (use_sim_time): a simulation paces the commands itself, and in
lockstep a step put off would only slow it down. A zero command that stops the robot (a
refused pose, the stale-pose watchdog) is never held back.
"""

from __future__ import annotations

from typing import Callable, Optional

from vfo_avoid_ros.nodes.timers import OneShots

#: the least time between two commands [control periods]
MIN_SPACING = 0.5


class CommandSpacing:
    """The node-clock time of the last command and the one-shot timer of a step put off."""

    def __init__(self, shots: OneShots, run: Callable[[], None]) -> None:
        """``run``: the step put off, run once the spacing is over ('pose' trigger).

        ``shots``: the node's steady one-shots (nodes.timers), where it waits.
        """
        self._run = run
        self.last_sent: Optional[float] = None   # node-clock time of the last command [s]
        self.deferred = 0                         # steps put off or skipped
        self._shots = shots   # the one-shot of a step put off
        self.pending = False

    def wait(self, now: float, control_rate: float) -> float:
        """Return how long a command must wait at node-clock time ``now`` (0: none) [s]."""
        if self.last_sent is None:
            return 0.0
        return max(0.0, self.last_sent + MIN_SPACING / control_rate - now)

    def defer(self, seconds: float) -> None:
        """Put the step off by ``seconds`` (a step already put off keeps its time)."""
        self.deferred += 1
        if not self.pending:
            self.pending = True
            self._shots.arm(self._due, seconds)

    def skip(self) -> None:
        """Count a step skipped ('timer' trigger: the next tick is a period away)."""
        self.deferred += 1

    def sent(self, at: float) -> None:
        """Note a command sent at node-clock time ``at`` [s]."""
        self.last_sent = at

    def _due(self) -> None:
        if self.pending:
            self.pending = False
            self._run()
