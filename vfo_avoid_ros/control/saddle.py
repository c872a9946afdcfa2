"""Leaving the saddle point of Remark 4.1 (Fig. 4).

Behind each circular obstacle, on the line from the held reference through the obstacle
centre, lies one saddle point of the closed loop where E = e - w = 0 and so h* = 0: a
non-attracting equilibrium at which the robot can still get stuck. When the robot has
stayed in Gamma with ||h*|| below a threshold for long enough, the reference is shifted
sideways (perpendicular to the line robot-obstacle) until the robot leaves Gamma.

Beyond the paper, against pose noise (``saddle_preempt``): the line from the held
reference through the obstacle centre is the saddle's stable manifold, and near the rim of
Gamma the APF's radial stiffness (its Hessian, ~100 / s at the rim of a 0.1 / 0.3 m
obstacle) turns millimetres of pose noise into ||h*|| of tenths of m/s, so the paper's
test ||h*|| < ``speed`` never holds there while the direction of h*, hence theta_a,
flips between towards and away from the obstacle: the robot turns on the spot. With
``preempt`` the shift is applied as soon as the robot is in Gamma within ``offset`` of
that line on the far side of the obstacle from the reference: a head-on approach is
turned aside before it reaches the saddle. Two more things change with ``preempt``,
both for the same noise: a robot that has stayed within ``offset`` of one point for
STAY_TIME in Gamma is taken to be at a saddle whatever ||h*|| says, and the shift is at
least PREEMPT_ANGLE x ||e|| (a 5 cm shift of a reference 1.5 m away moves the saddle by
millimetres).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import List, Optional, Tuple

import numpy as np

#: with ``preempt``: staying this long within ``offset`` of a point in Gamma is a saddle [s]
STAY_TIME = 2.0
#: with ``preempt``: the shift is at least this times the distance to the reference [rad]
PREEMPT_ANGLE = 0.25


@dataclass
class SaddleEvent:
    """One detected stay at the saddle point."""

    t: float
    x: float
    y: float
    obstacle: int


@dataclass
class SaddleEscape:
    """Detects a robot stuck near the saddle point and perturbs its reference."""

    speed: float = 0.01
    hold_time: float = 0.5
    offset: float = 0.05
    enabled: bool = True
    preempt: bool = False
    events: List[SaddleEvent] = field(default_factory=list)
    _since: Optional[float] = None
    _shift: Optional[Tuple[float, float]] = None
    _centre: Optional[Tuple[float, float]] = None   # obstacle the state belongs to
    _stay: Optional[Tuple[float, float, float]] = None   # (t, x, y) where a stay began

    def reset(self) -> None:
        """Forget the detection and the shift."""
        self._since = None
        self._shift = None
        self._centre = None
        self._stay = None

    def keep_only(self, centres_x: np.ndarray, centres_y: np.ndarray) -> None:
        """Drop the state when its obstacle is not among the given centres any more.

        The state follows the obstacle, not its index: a new list that still holds the
        obstacle (wherever in the list) keeps it.
        """
        if self._centre is None:
            return
        cx, cy = self._centre
        if not np.any((np.asarray(centres_x) == cx) & (np.asarray(centres_y) == cy)):
            self.reset()

    @property
    def active(self) -> bool:
        return self._shift is not None

    @property
    def centre(self) -> Optional[Tuple[float, float]]:
        """Return the centre of the obstacle the state belongs to (None: no state)."""
        return self._centre

    def update(self, t: float, x: float, y: float, in_gamma: bool, h_norm: float,
               obstacle: Optional[Tuple[int, float, float]], xd: float,
               yd: float) -> Tuple[float, float]:
        """Return the reference shift (ox, oy) to apply at time t (0, 0 when none).

        ``obstacle`` is (index, x_o, y_o) of the obstacle whose Gamma holds p.
        """
        if not (self.enabled and in_gamma and obstacle is not None):
            self.reset()
            return 0.0, 0.0
        centre = obstacle[1:]
        if self._centre is not None and self._centre != centre:
            self.reset()   # another obstacle holds the robot now
        self._centre = centre
        if self._shift is not None:
            return self._shift
        if self.preempt and (on_saddle_line(x, y, obstacle[1], obstacle[2], xd, yd,
                                            self.offset) or self._stayed(t, x, y)):
            return self._shift_aside(t, x, y, obstacle, xd, yd)
        if h_norm >= self.speed:
            self._since = None
            return 0.0, 0.0
        if self._since is None:
            self._since = t
        if t - self._since < self.hold_time:
            return 0.0, 0.0
        return self._shift_aside(t, x, y, obstacle, xd, yd)

    def _stayed(self, t: float, x: float, y: float) -> bool:
        """Tell whether p has stayed within ``offset`` of one point for STAY_TIME."""
        if self._stay is None or math.hypot(x - self._stay[1], y - self._stay[2]) > self.offset:
            self._stay = (t, x, y)
        return t - self._stay[0] >= STAY_TIME

    def _shift_aside(self, t: float, x: float, y: float, obstacle: Tuple[int, float, float],
                     xd: float, yd: float) -> Tuple[float, float]:
        """Start the shift: ``offset`` perpendicular to the line robot-obstacle.

        With ``preempt``: at least PREEMPT_ANGLE x ||e||.
        """
        index, xo, yo = obstacle
        nx, ny = x - xo, y - yo
        norm = math.hypot(nx, ny) or 1.0
        px, py = -ny / norm, nx / norm
        # Push towards the side the reference already lies on (any side when collinear).
        side = 1.0 if (px * (xd - xo) + py * (yd - yo)) >= 0.0 else -1.0
        size = self.offset
        if self.preempt:
            size = max(size, PREEMPT_ANGLE * math.hypot(xd - x, yd - y))
        self._shift = (side * size * px, side * size * py)
        self.events.append(SaddleEvent(t, x, y, index))
        return self._shift


def on_saddle_line(x: float, y: float, xo: float, yo: float, xd: float, yd: float,
                   band: float) -> bool:
    """Tell whether p = (x, y) lies within ``band`` of the saddle's line, past the obstacle.

    The line runs from the reference (xd, yd) through the obstacle centre (xo, yo); p is
    on it past the obstacle when it lies on the far side of the centre from the reference
    and its distance from the line is below ``band``.
    """
    ux, uy = xo - xd, yo - yd
    norm = math.hypot(ux, uy)
    if norm == 0.0:
        return False
    along = (ux * (x - xo) + uy * (y - yo)) / norm
    across = abs(ux * (y - yo) - uy * (x - xo)) / norm
    return along > 0.0 and across < band
