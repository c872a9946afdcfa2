"""Ground truth of a run: the true clearance at every drive step, not at the camera frames.

The vision system sees the robot 45 times a second, and may drop or delay frames; the
plant integrates the motion at the drive rate (512 Hz). ``ClearanceMonitor`` is fed the
true position after every drive step and keeps what the guarantee of the paper is about:
the smallest clearance l_i - r_i over the whole motion, and every entry into Delta, with
its time. It costs O(M) per chunk of drive steps plus the few obstacles that can be
nearest (the rest are ruled out by the distance travelled since the chunk began).
Moving obstacles (``set_motion``, a ``plant.obstacle_motion.ObstacleMotion``): the
clearance is measured against each centre where it is at each drive step's time.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
from vfo_avoid_ros.control.zones import in_delta, obstacle_table
from vfo_avoid_ros.plant.obstacle_motion import ObstacleMotion

#: drive steps buffered before they are checked
BATCH = 2048


@dataclass(frozen=True)
class TruthSummary:
    """What the monitor saw over a run (JSON-safe through ``as_dict``)."""

    min_clearance: float               # min over steps and obstacles of l_i - r_i [m]
    min_clearance_time: Optional[float]
    delta_entries: int                 # times the robot entered Delta
    delta_steps: int                   # drive steps spent inside Delta
    first_delta_time: Optional[float]
    steps: int                         # drive steps observed

    def as_dict(self) -> Dict[str, Any]:
        """Return the summary with inf as None."""
        clearance = self.min_clearance if math.isfinite(self.min_clearance) else None
        return {'min_clearance_m': clearance, 'min_clearance_time_s': self.min_clearance_time,
                'delta_entries': self.delta_entries, 'delta_steps': self.delta_steps,
                'first_delta_time_s': self.first_delta_time, 'drive_steps': self.steps}


class ClearanceMonitor:
    """Running true minimum clearance and Delta entries over the drive steps."""

    def __init__(self, obstacles: Any = None) -> None:
        self._bt: List[Tuple[float, float, int]] = []   # (t0, dt, n) per observe call
        self._bx: List[float] = []
        self._by: List[float] = []
        self._motion: Optional[ObstacleMotion] = None
        self.set_obstacles(obstacles)
        self.min_clearance = math.inf
        self.min_clearance_time: Optional[float] = None
        self.delta_entries = 0
        self.delta_steps = 0
        self.first_delta_time: Optional[float] = None
        self.steps = 0
        self._inside = False

    def set_obstacles(self, obstacles: Any) -> None:
        """Replace the obstacle table (rows [x, y, r, R]); what was seen is kept."""
        self._check()
        table = obstacle_table(obstacles)
        self._ox, self._oy, self._r = table[:, 0].copy(), table[:, 1].copy(), table[:, 2].copy()
        self._motion = None

    def set_motion(self, motion: ObstacleMotion) -> None:
        """Replace the obstacles by moving ones (their true motion); what was seen is kept."""
        self.set_obstacles(motion.table)
        self._motion = motion

    def observe(self, t0: float, dt: float, xs: Sequence[float], ys: Sequence[float]) -> None:
        """Take the positions after steps at t0 + dt, t0 + 2 dt, ... (one per drive step).

        Positions are buffered and checked in batches (``summary`` checks what is left).
        """
        n = len(xs)
        self.steps += n
        if n == 0 or self._ox.size == 0:
            return
        self._bt.append((t0, dt, n))
        self._bx.extend(xs)
        self._by.extend(ys)
        if len(self._bx) >= BATCH:
            self._check()

    def _check(self) -> None:
        if not self._bx or self._ox.size == 0:
            return
        px, py = np.asarray(self._bx), np.asarray(self._by)
        pt = np.concatenate([t0 + dt * np.arange(1, n + 1) for t0, dt, n in self._bt])
        self._bx, self._by, self._bt = [], [], []
        # clearances at the first point bound those along the batch: |change| <= path
        # length, so only a few obstacles can hold the minimum or be entered
        if self._motion is not None:   # every obstacle, where it is at each step
            ox, oy, _, _ = self._motion.positions(pt)
            near = np.arange(self._ox.size)
            dist = np.hypot(px[:, None] - ox, py[:, None] - oy)
        else:
            first = np.hypot(px[0] - self._ox, py[0] - self._oy) - self._r
            length = float(np.sum(np.hypot(np.diff(px), np.diff(py))))
            near = np.flatnonzero((first - 2.0 * length <= first.min()) | (first <= length))
            dist = np.hypot(px[:, None] - self._ox[near], py[:, None] - self._oy[near])
        clear = dist - self._r[near]
        per_step = clear.min(axis=1)
        k = int(np.argmin(per_step))
        if per_step[k] < self.min_clearance:
            self.min_clearance = float(per_step[k])
            self.min_clearance_time = float(pt[k])
        inside = np.any(in_delta(dist, self._r[near]), axis=1)
        self.delta_steps += int(np.count_nonzero(inside))
        entering = np.flatnonzero(inside & ~np.concatenate(([self._inside], inside[:-1])))
        self.delta_entries += int(entering.size)
        if self.first_delta_time is None and entering.size:
            self.first_delta_time = float(pt[entering[0]])
        self._inside = bool(inside[-1])

    def summary(self) -> TruthSummary:
        """Return what was seen so far."""
        self._check()
        return TruthSummary(self.min_clearance, self.min_clearance_time, self.delta_entries,
                            self.delta_steps, self.first_delta_time, self.steps)
