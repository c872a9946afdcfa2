"""The vision localisation of Sec. 5.1: pose frames at 45 Hz with noise, latency, drops.

A frame is captured at t0 + k / vision_rate from the true pose, gets Gaussian noise,
may be dropped, and becomes available ``pose_latency`` later. One call serves both
users: the offline simulator polls at ``next_event_time()``, a ROS timer polls at its
own ticks (a late poll captures once, at the poll time).
"""

from __future__ import annotations

from collections import deque
import math
from typing import Deque, List, NamedTuple, Optional, Sequence, Tuple

import numpy as np
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.control.angles import wrap as wrap_angle
from vfo_avoid_ros.plant.drive import random_stream, TIME_EPS, VISION_STREAM


class PoseMeasurement(NamedTuple):
    """A measured pose; ``stamp`` is the capture time, theta in (-pi, pi].

    ``true`` is the true pose it was measured from (ground truth, for the evaluation).
    """

    stamp: float
    x: float
    y: float
    theta: float
    true: Tuple[float, float, float] = (math.nan, math.nan, math.nan)


class VisionSensor:
    """Pose frames at ``vision_rate`` with noise, latency and drops (DriveParams)."""

    def __init__(self, params: DriveParams, rng: Optional[np.random.Generator] = None,
                 t0: float = 0.0) -> None:
        self.params = params
        self.period = 1.0 / params.vision_rate
        self.latency = params.pose_latency
        self._rng = random_stream(params.seed, VISION_STREAM) if rng is None else rng
        self._t0 = float(t0)
        self._k = 0
        self._queue: Deque[PoseMeasurement] = deque()
        self.captured = 0
        self.dropped = 0
        self.released = 0

    @property
    def next_capture_time(self) -> float:
        """Time of the next capture slot [s]."""
        return self._t0 + self._k * self.period

    def next_event_time(self) -> float:
        """Earliest time a poll has something to do: a capture or a release [s]."""
        t = self.next_capture_time
        if self._queue:
            t = min(t, self._queue[0].stamp + self.latency)
        return t

    def due(self, t: float) -> bool:
        """Tell whether a poll at t would capture a frame or release one."""
        return t >= self.next_event_time() - TIME_EPS

    def poll(self, t: float, true_pose: Sequence[float]) -> List[PoseMeasurement]:
        """Capture from ``true_pose`` (the pose at t) if a slot is due; return released.

        Frames are released once stamp + latency <= t, oldest first.
        """
        t_cap = self.next_capture_time
        if t >= t_cap - TIME_EPS:
            stamp = t_cap if t <= t_cap + TIME_EPS else t
            self._capture(stamp, true_pose)
            self._k = int(math.floor((t - self._t0) / self.period + TIME_EPS)) + 1
        out = []
        queue = self._queue
        while queue and queue[0].stamp + self.latency <= t + TIME_EPS:
            out.append(queue.popleft())
        self.released += len(out)
        return out

    def _capture(self, stamp: float, true_pose: Sequence[float]) -> None:
        # every draw every frame, so the noise does not depend on the drop rate
        u_drop = self._rng.random()
        n_x, n_y, n_theta = self._rng.standard_normal(3)
        self.captured += 1
        if u_drop < self.params.pose_drop:
            self.dropped += 1
            return
        p = self.params
        x, y, theta = true_pose
        self._queue.append(PoseMeasurement(
            stamp, float(x + p.pose_noise_xy * n_x), float(y + p.pose_noise_xy * n_y),
            wrap_angle(float(theta + p.pose_noise_theta * n_theta)),
            (float(x), float(y), float(theta))))
