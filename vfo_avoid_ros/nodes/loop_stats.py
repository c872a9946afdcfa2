"""The controller loop's statistics for the diagnostics: counts, rates and gaps.

Plain values on the steady clock (time.monotonic seconds), no ROS: the node notes each
pose that arrived, each command it sent and each command that came from the law on a
fresh pose; ``rates`` turns the last ``window`` seconds into the values /diagnostics
reports. A progress monitor or an action server's feedback reads the same object.
"""

from __future__ import annotations

from collections import deque
import math
from typing import Deque, Dict

import numpy as np

#: steps kept for the rate and gap statistics of the diagnostics
STATS_WINDOW = 512


class LoopStatistics:
    """Counts of the control loop and the steady times of its recent poses and steps."""

    def __init__(self, window: int = STATS_WINDOW) -> None:
        self.steps = 0            # commands sent (zeros included)
        self.watchdog_steps = 0   # steps the stale-pose watchdog ran ('pose' trigger)
        self._pose_arrivals: Deque[float] = deque(maxlen=window)
        self._fresh_steps: Deque[float] = deque(maxlen=window)

    def pose_arrived(self, arrived: float) -> None:
        """Note a pose taken at steady time ``arrived``."""
        self._pose_arrivals.append(arrived)

    def command_sent(self) -> None:
        """Note a command sent."""
        self.steps += 1

    def watchdog_step(self) -> None:
        """Note a step the stale-pose watchdog ran."""
        self.watchdog_steps += 1

    def fresh_step(self, at: float) -> None:
        """Note a command from the law on a fresh pose, sent at steady time ``at``."""
        self._fresh_steps.append(at)

    def rates(self, now: float, period: float) -> Dict[str, float]:
        """Return the pose and fresh-command rates over the last ``period`` [s].

        Also the largest gap between two fresh commands of the window (NaN: fewer than
        two).
        """
        since = now - period
        steps = np.asarray(self._fresh_steps, dtype=float)
        poses = np.asarray(self._pose_arrivals, dtype=float)
        gaps = np.diff(steps)
        return {'pose_rate_hz': int(np.count_nonzero(poses > since)) / period,
                'control_rate_hz': int(np.count_nonzero(steps > since)) / period,
                'largest_gap_s': float(np.max(gaps)) if gaps.size else math.nan}
