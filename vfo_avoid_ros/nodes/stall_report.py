"""A stall's log line: a gap between fresh commands longer than two control periods.

Each fresh command (the law ran on a fresh pose) is noted in the loop statistics; a gap
above ``STALL_PERIODS`` periods is logged (throttled) with what the node did meanwhile
(nodes.activity), on wall-clock time only: under simulated time a gap says nothing.
"""

from __future__ import annotations

from typing import Any, Callable, Optional

from vfo_avoid_ros.nodes.activity import ActivityLog
from vfo_avoid_ros.nodes.loop_stats import LoopStatistics

#: a gap between fresh commands longer than this many control periods is logged
STALL_PERIODS = 2
#: throttle period of that log line [s]
STALL_THROTTLE = 10.0


class StallReport:
    """Notes fresh commands in ``stats``; logs a stall with the ``activity`` since the last."""

    def __init__(self, logger: Any, stats: LoopStatistics, activity: ActivityLog,
                 simulated: Callable[[], bool]) -> None:
        """Log no stall while ``simulated()`` says the node runs on simulated time."""
        self._logger, self._stats, self._activity = logger, stats, activity
        self._simulated = simulated

    def fresh_step(self, at: float, control_rate: float) -> Optional[float]:
        """Note a fresh command at monotonic time ``at``; return the gap since the last."""
        gap = self._stats.fresh_step(at)
        if (gap is not None and gap > STALL_PERIODS / control_rate
                and not self._simulated()):   # wall gaps: real time only
            self._logger.warning(
                f'no fresh command for {gap * 1e3:.0f} ms (more than {STALL_PERIODS} '
                f'periods); meanwhile: {self._activity.describe(gap)}',
                throttle_duration_sec=STALL_THROTTLE)
        self._activity.reset()
        return gap
