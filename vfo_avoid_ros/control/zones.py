"""Which zone of an obstacle a point is in (paper Definition 1), in one place.

For an obstacle with collision radius r and APF radius R, at distance l from its centre:

    Delta:  l <= r         the collision area, where the APF is not defined;
    Gamma:  r < l < R      the ring where the APF acts;
    D:      l < R          Delta u Gamma (``margin`` widens it, for the freezing).

The predicates take distances and radii, as floats or numpy arrays (elementwise), so the
law, the freezing, the scene checks and the metrics all test membership the same way;
the ``*_mask`` functions evaluate them for N points against M obstacles.

Beyond the paper, against measurement noise: ``in_gamma_hysteresis`` widens or narrows
Gamma's outer rim by half a band depending on whether the point was inside, and
``GammaLatch`` remembers that, so a pose jittering across R does not toggle membership.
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


def in_gamma_hysteresis(dist: Any, r: Any, R: Any, inside: Any, band: float) -> Any:
    """Test Gamma with a band of width ``band`` centred on the rim R (l = dist).

    A point not inside before enters at r < l < R - band / 2; a point inside stays while
    r < l < R + band / 2. ``band`` = 0 is :func:`in_gamma`.
    """
    half = 0.5 * band
    return (dist > r) & (dist < R + np.where(inside, half, -half))


class GammaLatch:
    """Whether the robot is in Gamma of some obstacle, with hysteresis on the rim.

    ``band`` [m] (``zone_hysteresis``) is the width of the band round R_i within which the
    membership keeps its previous value, so one noisy pose near the rim cannot toggle it
    (and the freezing of A2 with it). With ``band`` = 0 it returns the paper's test
    unchanged. The robot is inside while one obstacle holds it by the test above.
    """

    def __init__(self, band: float = 0.0) -> None:
        self.band = band
        self.inside = False

    def update(self, in_gamma_now: bool, dist: Any, r: Any, R: Any) -> bool:
        """Return the membership for this step.

        ``in_gamma_now`` is the paper's test r < l < R at the pose; ``dist`` (l_i to every
        obstacle, an array or a callable returning it: evaluated only inside the band),
        ``r`` and ``R`` the obstacles' radii.
        """
        if self.band <= 0.0:
            self.inside = bool(in_gamma_now)
            return self.inside
        if not in_gamma_now and not self.inside:
            return False    # outside R, hence outside R - band / 2: stays outside
        dist = dist() if callable(dist) else dist
        self.inside = bool(np.any(in_gamma_hysteresis(dist, r, R, self.inside, self.band)))
        return self.inside

    def update_at(self, in_gamma_now: bool, zones: Any, x: float, y: float) -> bool:
        """Return :meth:`update` at p = (x, y) among ``zones`` (an ``apf.Obstacles``).

        The control step's form: the distances l_i are asked of ``zones`` only inside
        the band, and with ``band`` = 0 (the paper's test, as in :meth:`update`) not even
        a closure for them is made.
        """
        if self.band <= 0.0:
            self.inside = bool(in_gamma_now)
            return self.inside
        return self.update(in_gamma_now, lambda: zones.distances(x, y), zones.r, zones.R)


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
