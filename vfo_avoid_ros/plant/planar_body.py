"""The state every plant shows: the time it was advanced to and the body's planar pose.

``PlanarBody`` is the base of plant.drive.Mtv3Drive and plant.diff_drive.DiffDrive: a
plant keeps its time in ``_time`` and its pose in ``_x``, ``_y`` and the unwrapped
``_theta``; the base reads them out the same way for both.
"""

from __future__ import annotations

from typing import Sequence, Tuple

from vfo_avoid_ros.control.angles import wrap as wrap_angle


class PlanarBody:
    """Time, pose and heading of a plant (its ``_time``, ``_x``, ``_y``, ``_theta``)."""

    _time: float
    _x: float
    _y: float
    _theta: float

    @property
    def time(self) -> float:
        """Time the plant has been advanced to [s]."""
        return self._time

    @property
    def pose(self) -> Tuple[float, float, float]:
        """True pose: (x, y, theta) with theta wrapped to (-pi, pi]."""
        return self._x, self._y, wrap_angle(self._theta)

    @property
    def heading(self) -> float:
        """Unwrapped orientation theta [rad]."""
        return self._theta

    def _place(self, pose: Sequence[float]) -> None:
        """Put the body at ``pose`` (x, y, theta)."""
        x, y, theta = pose
        self._x, self._y, self._theta = float(x), float(y), float(theta)
