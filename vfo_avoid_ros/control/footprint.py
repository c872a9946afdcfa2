"""The robot's footprint as a circle: obstacles inflated by its radius.

The law and the scene checks treat the robot as a point (its centre, paper Sec. 2). A
robot whose footprint fits in a circle of radius rho around that centre keeps its hull
out of an obstacle of radius r when its centre keeps out of radius r + rho, so every
obstacle's r and R grow by rho (the APF band R - r keeps its width). See
docs/footprint.md.
"""

from __future__ import annotations

import numpy as np


def inflate(table: np.ndarray, robot_radius: float) -> np.ndarray:
    """Return obstacle rows with r and R grown by ``robot_radius`` [m].

    Rows [x, y, r, R] or [x, y, r, R, vx, vy].
    A radius of 0 returns ``table`` itself (the paper's point robot, bit for bit).
    """
    if not (robot_radius >= 0.0 and np.isfinite(robot_radius)):
        raise ValueError(f'robot_radius must be finite and >= 0, got {robot_radius!r}')
    if robot_radius == 0.0:
        return table
    out = np.array(table, dtype=float)
    out = out.reshape(-1, out.shape[1] if out.ndim == 2 else 4)
    out[:, 2:4] += robot_radius
    return out
