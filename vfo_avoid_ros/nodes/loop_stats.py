"""The controller loop's statistics for the diagnostics: counts, rates and gaps.

Plain values on the steady clock (time.monotonic seconds), no ROS: the node notes each
pose that arrived, each command it sent and each command that came from the law on a
fresh pose; ``rates`` turns the last ``window`` seconds into the values /diagnostics
reports. A progress monitor or an action server's feedback reads the same object.

Over the last minute (``MINUTE``, per-second buckets: bounded memory and work) it also
keeps the largest gap between two fresh commands and the stale poses dropped (older poses
that waited with a newer one and were never stepped: issue 25, newest pose only).
"""

from __future__ import annotations

from collections import deque
import functools
import math
from typing import Callable, Deque, Dict, List, Optional

import numpy as np

#: steps kept for the rate and gap statistics of the diagnostics
STATS_WINDOW = 512
#: the span of the minute statistics [s]
MINUTE = 60.0


class PerSecond:
    """Values reduced per second of steady time, over the last ``span`` seconds."""

    def __init__(self, reduce: Callable[[float, float], float], span: float = MINUTE) -> None:
        self._reduce, self._span = reduce, span
        self._buckets: Deque[List[float]] = deque()   # [second, value], oldest first

    def add(self, at: float, value: float) -> None:
        """Add ``value`` seen at steady time ``at`` [s] (times never go back)."""
        second = math.floor(at)
        if self._buckets and self._buckets[-1][0] == second:
            last = self._buckets[-1]
            last[1] = self._reduce(last[1], value)
        else:
            self._buckets.append([second, value])
        while self._buckets[0][0] <= second - self._span:
            self._buckets.popleft()

    def over(self, now: float, empty: float) -> float:
        """Return the reduction of the values of the last ``span`` seconds (``empty``: none)."""
        values = [v for second, v in self._buckets if second > now - self._span]
        return functools.reduce(self._reduce, values) if values else empty


class LoopStatistics:
    """Counts of the control loop and the steady times of its recent poses and steps."""

    def __init__(self, window: int = STATS_WINDOW) -> None:
        self.steps = 0            # commands sent (zeros included)
        self.watchdog_steps = 0   # steps the stale-pose watchdog ran ('pose' trigger)
        self._pose_arrivals: Deque[float] = deque(maxlen=window)
        self._fresh_steps: Deque[float] = deque(maxlen=window)
        self.dropped_poses = 0    # stale poses dropped, never stepped
        self._minute_gap = PerSecond(max)
        self._minute_dropped = PerSecond(lambda a, b: a + b)

    def pose_arrived(self, arrived: float) -> None:
        """Note a pose taken at steady time ``arrived``."""
        self._pose_arrivals.append(arrived)

    def command_sent(self) -> None:
        """Note a command sent."""
        self.steps += 1

    def watchdog_step(self) -> None:
        """Note a step the stale-pose watchdog ran."""
        self.watchdog_steps += 1

    def poses_dropped(self, at: float, count: int) -> None:
        """Note ``count`` stale poses dropped at steady time ``at`` (a newer one was taken)."""
        if count:
            self.dropped_poses += count
            self._minute_dropped.add(at, count)

    def fresh_step(self, at: float) -> Optional[float]:
        """Note a command from the law on a fresh pose, sent at steady time ``at``.

        Return the gap since the previous one [s] (None: the first).
        """
        gap = at - self._fresh_steps[-1] if self._fresh_steps else None
        self._fresh_steps.append(at)
        if gap is not None:
            self._minute_gap.add(at, gap)
        return gap

    def rates(self, now: float, period: float) -> Dict[str, float]:
        """Return the pose and fresh-command rates over the last ``period`` [s].

        Also the largest gap between two fresh commands of the window (NaN: fewer than
        two), and over the last minute that largest gap and the stale poses dropped.
        """
        since = now - period
        steps = np.asarray(self._fresh_steps, dtype=float)
        poses = np.asarray(self._pose_arrivals, dtype=float)
        gaps = np.diff(steps)
        return {'pose_rate_hz': int(np.count_nonzero(poses > since)) / period,
                'control_rate_hz': int(np.count_nonzero(steps > since)) / period,
                'largest_gap_s': float(np.max(gaps)) if gaps.size else math.nan,
                'largest_gap_minute_s': self._minute_gap.over(now, math.nan),
                'dropped_poses_minute': int(self._minute_dropped.over(now, 0))}
