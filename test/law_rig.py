"""A law in closed loop with the unicycle kinematics (1), for the tests of the control law."""

from __future__ import annotations

import math
from typing import Any, Tuple

import numpy as np
from vfo_avoid_ros.control.reference_types import ReferenceSample
from vfo_avoid_ros.control.state_row import FIELD_INDEX


def closed_loop(controller: Any, pose: Tuple[float, float, float], steps: int, dt: float,
                sub: int) -> np.ndarray:
    """Step ``controller`` every ``dt`` from ``pose``; return its rows.

    Between steps the kinematics (1) are integrated with the commanded (u1, u2) by
    ``sub`` midpoint steps.
    """
    x, y, th = pose
    rows = []
    for k in range(steps):
        row = controller.step(k * dt, x, y, th).row
        rows.append(row)
        u1, u2 = row[FIELD_INDEX['u1']], row[FIELD_INDEX['u2']]
        h = dt / sub
        for _ in range(sub):  # midpoint integration of the kinematics (1)
            mid = th + 0.5 * u1 * h
            x += u2 * math.cos(mid) * h
            y += u2 * math.sin(mid) * h
            th += u1 * h
    return np.array(rows)


class Ramp:
    """x_d = v t along the x axis (a minimal analytic reference for unit tests)."""

    duration = math.inf

    def __init__(self, v: float = 0.1) -> None:
        self.v = v

    def sample(self, t: float) -> ReferenceSample:
        return ReferenceSample(self.v * t, 0.0, self.v, 0.0, 0.0, 0.0, 0.0, 1.0)

    def positions(self, t: Any) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.column_stack([self.v * t, np.zeros_like(t)])
