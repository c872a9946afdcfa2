"""Which zone of an obstacle a point is in (paper Definition 1), in one place.

For an obstacle with collision radius r and APF radius R, at distance l from its centre:

    Delta:  l <= r         the collision area, where the APF is not defined;
    Gamma:  r < l < R      the ring where the APF acts;
    D:      l < R          Delta u Gamma (``margin`` widens it, for the freezing).

The predicates take distances and radii, as floats or numpy arrays (elementwise), so the
law, the freezing, the scene checks and the metrics all test membership the same way;
the ``*_mask`` functions evaluate them for N points against M obstacles.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def in_delta(dist: Any, r: Any) -> Any:
    """Test l <= r (l = dist): inside the collision area Delta."""
    return dist <= r


def in_gamma(dist: Any, r: Any, R: Any) -> Any:
    """Test r < l < R (l = dist): inside the APF ring Gamma."""
    return (dist > r) & (dist < R)


def in_d(dist: Any, R: Any, margin: float = 0.0) -> Any:
    """Test l < R + margin (l = dist): inside D = Delta u Gamma (widened by ``margin``)."""
    return dist < R + margin


def obstacle_table(obstacles: Any) -> np.ndarray:
    """Obstacles as an (M, 4) float array of rows [x, y, r, R] (None: no obstacles)."""
    if obstacles is None:
        return np.zeros((0, 4))
    return np.asarray(obstacles, dtype=float).reshape(-1, 4)


def point_distances(x: Any, y: Any, obstacles: Any) -> np.ndarray:
    """(N, M) distances l_i between the points (x, y) and the obstacle centres."""
    obs = obstacle_table(obstacles)
    px = np.asarray(x, dtype=float).reshape(-1, 1)
    py = np.asarray(y, dtype=float).reshape(-1, 1)
    return np.hypot(px - obs[:, 0], py - obs[:, 1])


def delta_mask(x: Any, y: Any, obstacles: Any) -> np.ndarray:
    """(N,) True where the point lies in Delta of some obstacle (a collision)."""
    obs = obstacle_table(obstacles)
    return np.any(in_delta(point_distances(x, y, obs), obs[:, 2]), axis=1)


def gamma_mask(x: Any, y: Any, obstacles: Any) -> np.ndarray:
    """(N,) True where the point lies in Gamma of some obstacle."""
    obs = obstacle_table(obstacles)
    return np.any(in_gamma(point_distances(x, y, obs), obs[:, 2], obs[:, 3]), axis=1)


def outside_d_mask(x: Any, y: Any, obstacles: Any) -> np.ndarray:
    """(N,) True where the point lies outside D of every obstacle (NaN: not outside)."""
    obs = obstacle_table(obstacles)
    # l >= R rather than not in_d: a NaN point (a non-finite pose) is not outside D
    return np.all(point_distances(x, y, obs) >= obs[:, 3], axis=1)
