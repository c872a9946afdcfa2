"""Moving obstacles (beyond the paper): a list of zones whose centres move at constant velocity.

An obstacle list may carry a velocity per row, [x, y, r, R, vx, vy]: the centre p_oi is
where the row says at the time the list was received (t0) and moves on at v_oi, so at
time t it is p_oi(t) = p_oi + v_oi (t - t0). ``MovingObstacles`` is that list as a value:
``at(t)`` gives the zones at t (an ``apf.Obstacles``), ``velocity`` the v_oi the law's
time derivative needs (``apf.apf_terms``, docs/moving_obstacles.md). A list whose
velocities are all zero (or that has 4 columns) is static: ``at`` then returns the very
same ``Obstacles`` object at every t, so a static list gives the results it gave before
velocities existed, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Tuple

import numpy as np
from vfo_avoid_ros.control.apf import Obstacles

#: the columns of a row without and with a velocity
STATIC_FIELDS = 4
MOVING_FIELDS = 6

Velocity = Tuple[np.ndarray, np.ndarray]


def split_rows(rows: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Split an (M, 4) or (M, 6) table into [x, y, r, R] and [vx, vy] (zeros for 4 columns)."""
    table = np.asarray(rows, dtype=float)
    if table.ndim != 2 or table.shape[1] not in (STATIC_FIELDS, MOVING_FIELDS):
        raise ValueError(f'obstacle rows need {STATIC_FIELDS} or {MOVING_FIELDS} columns, '
                         f'got shape {table.shape}')
    if table.shape[1] == STATIC_FIELDS:
        return table, np.zeros((table.shape[0], 2))
    if not np.all(np.isfinite(table[:, 4:])):
        raise ValueError('obstacle velocities must be finite')
    return table[:, :4], table[:, 4:]


@dataclass(frozen=True)
class MovingObstacles:
    """Zones at reception time ``t0`` and the constant velocities of their centres."""

    obstacles: Obstacles      # the zones at t0
    vx: np.ndarray
    vy: np.ndarray
    t0: float = 0.0
    #: whether some centre moves (a velocity is not zero): decided once, on construction
    moving: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        moving = bool(np.any(self.vx != 0.0) or np.any(self.vy != 0.0))
        object.__setattr__(self, 'moving', moving)

    @classmethod
    def from_rows(cls, rows: np.ndarray, t0: float = 0.0,
                  use_velocity: bool = True) -> 'MovingObstacles':
        """Build from rows [x, y, r, R] or [x, y, r, R, vx, vy] valid at time ``t0``.

        ``use_velocity`` False: every list is static at its positions (the velocities are
        dropped), the law as it was before velocities existed.
        """
        table, velocity = split_rows(rows)
        if not use_velocity:
            velocity = np.zeros_like(velocity)
        return cls(Obstacles.from_array(table), np.ascontiguousarray(velocity[:, 0]),
                   np.ascontiguousarray(velocity[:, 1]), float(t0))

    @classmethod
    def static(cls, obstacles: Obstacles) -> 'MovingObstacles':
        """Wrap a static list (zero velocities)."""
        zero = np.zeros(len(obstacles))
        return cls(obstacles, zero, zero.copy(), 0.0)

    @property
    def velocity(self) -> Optional[Velocity]:
        """Return (vx, vy) per obstacle, or None for a static list."""
        return (self.vx, self.vy) if self.moving else None

    def speeds(self) -> np.ndarray:
        """||v_oi|| per obstacle [m/s]."""
        return np.hypot(self.vx, self.vy)

    def at(self, t: float) -> Obstacles:
        """Return the zones at time t: the same object for a static list."""
        if not self.moving:
            return self.obstacles
        o = self.obstacles
        dt = float(t) - self.t0
        return Obstacles(o.x + self.vx * dt, o.y + self.vy * dt, o.r, o.R)

    def rows(self, t: Optional[float] = None) -> np.ndarray:
        """Return the (M, 6) rows [x, y, r, R, vx, vy] at time t (default t0)."""
        o = self.at(self.t0 if t is None else t)
        return np.column_stack([o.x, o.y, o.r, o.R, self.vx, self.vy])
