"""The distance still to go along a path (a FollowPath goal's ``distance_to_goal``): pure.

The distance is measured along the path: from the robot to the path's vertex nearest to
it, then along the path to its end (as Nav2's controller_server reports it). The nearest
vertex never moves back (a path that crosses itself is not cut short), and is searched
from the last one on.
"""

from __future__ import annotations

import numpy as np


class RemainingPath:
    """The path's vertices (x, y) and the arc length left from each of them."""

    def __init__(self, x: np.ndarray, y: np.ndarray) -> None:
        self._xy = np.column_stack((np.asarray(x, dtype=float), np.asarray(y, dtype=float)))
        steps = np.hypot(*np.diff(self._xy, axis=0).T)
        self._left = np.concatenate((np.cumsum(steps[::-1])[::-1], [0.0]))
        self._index = 0

    @property
    def length(self) -> float:
        """Return the whole path's length [m]."""
        return float(self._left[0])

    def distance(self, x: float, y: float) -> float:
        """Return the distance to go from (x, y) [m]; moves the nearest vertex forward."""
        gaps = np.hypot(*(self._xy[self._index:] - (x, y)).T)
        k = int(np.argmin(gaps))
        self._index += k
        return float(gaps[k] + self._left[self._index])
