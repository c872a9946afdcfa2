"""The true motion of the obstacles of a scene (beyond the paper: moving obstacles).

A scene's ``obstacle_motion`` (``config.params.ScenarioParams``) says how its obstacles
move; ``ObstacleMotion`` is that motion as a pure value: the rows [x, y, r, R, vx, vy] at
any time (what a perception node would publish then) and the centres at many times at once
(the ground truth's clearance at every drive step). Every motion is piecewise constant
velocity: 'constant', 'crossing' and 'head_on' move in straight lines, 'bounce' is reflected
by the walls of a box (a closed form: each coordinate folds into the box, a triangle wave).

'crossing' and 'head_on' take each row [x, y, r, R] as the point where the obstacle is
when the reference p_d passes closest to it: the obstacle crosses the trajectory there
(velocity along the left normal of p_d') or comes along it against p_d' (head-on), at
``obstacle_speed``. So the obstacle reaches the trajectory just when the robot, tracking
p_d, does: a collision course.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np
from vfo_avoid_ros.config.params import ScenarioParams
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.control.zones import obstacle_table

#: time step of the search for where p_d passes closest to an obstacle [s]
CLOSEST_STEP = 0.01
#: longest stretch of a periodic reference searched [s]
CLOSEST_HORIZON = 600.0


@dataclass(frozen=True)
class ObstacleMotion:
    """Rows [x, y, r, R] at time ``t0``, moving at ``velocity`` (M, 2), folded into ``box``."""

    table: np.ndarray
    velocity: np.ndarray
    box: Optional[Tuple[float, float, float, float]] = None
    t0: float = 0.0

    def positions(self, t: np.ndarray) -> Tuple[np.ndarray, ...]:
        """Return x, y, vx, vy of every centre at the times t: arrays of shape t.shape + (M,)."""
        dt = np.asarray(t, dtype=float)[..., None] - self.t0
        out = []
        for k in range(2):
            free = self.table[:, k] + self.velocity[:, k] * dt
            v = np.broadcast_to(self.velocity[:, k], free.shape)
            if self.box is not None:
                free, v = _fold(free, v, self.box[k], self.box[k + 2])
            out.append((free, v))
        (x, vx), (y, vy) = out
        return x, y, vx, vy

    def rows(self, t: float) -> np.ndarray:
        """Return the (M, 6) rows [x, y, r, R, vx, vy] at time t."""
        x, y, vx, vy = self.positions(np.float64(t))
        return np.column_stack([x, y, self.table[:, 2], self.table[:, 3], vx, vy])

    def speeds(self) -> np.ndarray:
        """||v_oi|| per obstacle [m/s] (the same at every time)."""
        return np.hypot(self.velocity[:, 0], self.velocity[:, 1])

    @classmethod
    def from_rows(cls, rows: np.ndarray, t0: float = 0.0) -> 'ObstacleMotion':
        """Constant velocity from rows [x, y, r, R, vx, vy] valid at time t0."""
        table = np.asarray(rows, dtype=float).reshape(-1, 6)
        return cls(table[:, :4].copy(), table[:, 4:].copy(), None, float(t0))


def _fold(q: np.ndarray, v: np.ndarray, low: float,
          high: float) -> Tuple[np.ndarray, np.ndarray]:
    """Reflect free motion q at walls low and high: the position and the velocity's sign."""
    span = high - low
    u = np.mod(q - low, 2.0 * span)
    back = u > span
    return low + np.where(back, 2.0 * span - u, u), np.where(back, -v, v)


def scene_motion(scenario: ScenarioParams) -> Optional[ObstacleMotion]:
    """Return the motion the scenario's ``obstacle_motion`` asks for (None: static)."""
    kind = scenario.obstacle_motion
    table = obstacle_table(scenario.obstacles)
    if kind == 'static' or len(table) == 0:
        return None
    if kind in ('constant', 'bounce'):
        velocity = np.asarray(scenario.obstacle_velocities, dtype=float).reshape(-1, 2)
        box = tuple(scenario.obstacle_box) if kind == 'bounce' else None
        return ObstacleMotion(table, velocity, box)
    reference = make_reference(scenario, CLOSEST_HORIZON)
    end = min(reference.duration, CLOSEST_HORIZON)
    taus = np.arange(0.0, end + 0.5 * CLOSEST_STEP, CLOSEST_STEP)
    path = reference.positions(taus)
    velocity = np.zeros((len(table), 2))
    start = table.copy()
    for i, (x, y) in enumerate(table[:, :2]):
        tau = float(taus[int(np.argmin(np.hypot(path[:, 0] - x, path[:, 1] - y)))])
        p = reference.sample(tau)
        tangent = np.array([p.dx, p.dy]) / (np.hypot(p.dx, p.dy) or 1.0)
        if kind == 'crossing':
            velocity[i] = scenario.obstacle_speed * np.array([-tangent[1], tangent[0]])
        else:
            velocity[i] = -scenario.obstacle_speed * tangent
        start[i, :2] = table[i, :2] - velocity[i] * (scenario.start_time + tau)
    return ObstacleMotion(start, velocity)
