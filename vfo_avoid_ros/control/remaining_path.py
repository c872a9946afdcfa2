"""The distance still to go along a path (a FollowPath goal's ``distance_to_goal``): pure.

The robot is projected on the path's nearest segment; the distance is the gap to that
point plus the arc length from it to the path's end (Nav2's controller_server reports
the arc length from the nearest pose). The nearest segment never moves back (a path that
crosses itself is not cut short): it is searched from the last one on.
"""

from __future__ import annotations

import numpy as np


class RemainingPath:
    """The path's segments and the arc length left after each of them."""

    def __init__(self, x: np.ndarray, y: np.ndarray) -> None:
        xy = np.column_stack((np.asarray(x, dtype=float), np.asarray(y, dtype=float)))
        self._a, self._ab = xy[:-1], np.diff(xy, axis=0)
        self._lengths = np.hypot(*self._ab.T)
        # arc length after segment k's end
        self._after = np.concatenate((np.cumsum(self._lengths[::-1])[::-1][1:], [0.0]))
        self._index = 0

    @property
    def length(self) -> float:
        """Return the whole path's length [m]."""
        return float(self._after[0] + self._lengths[0]) if len(self._lengths) else 0.0

    def distance(self, x: float, y: float) -> float:
        """Return the distance to go from (x, y) [m]; moves the nearest segment forward."""
        k0 = self._index
        a, ab, lengths = self._a[k0:], self._ab[k0:], self._lengths[k0:]
        squared = np.maximum(lengths ** 2, 1e-300)
        s = np.clip(((x - a[:, 0]) * ab[:, 0] + (y - a[:, 1]) * ab[:, 1]) / squared, 0.0, 1.0)
        gaps = np.hypot(a[:, 0] + s * ab[:, 0] - x, a[:, 1] + s * ab[:, 1] - y)
        k = int(np.argmin(gaps))
        self._index = k0 + k
        return float(gaps[k] + (1.0 - s[k]) * lengths[k] + self._after[self._index])
