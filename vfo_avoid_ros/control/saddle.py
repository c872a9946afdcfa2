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
turned aside before it reaches the saddle.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import List, Optional, Tuple

import numpy as np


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

    def reset(self) -> None:
        """Forget the detection and the shift."""
        self._since = None
        self._shift = None
        self._centre = None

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
        if self._centre is not None and self._centre != obstacle[1:]:
            self.reset()   # another obstacle holds the robot now
        self._centre = obstacle[1:]
        if self._shift is not None:
            return self._shift
        if self.preempt and on_saddle_line(x, y, obstacle[1], obstacle[2], xd, yd,
                                           self.offset):
            return self._shift_aside(t, x, y, obstacle, xd, yd)
        if h_norm >= self.speed:
            self._since = None
            return 0.0, 0.0
        if self._since is None:
            self._since = t
        if t - self._since < self.hold_time:
            return 0.0, 0.0
        return self._shift_aside(t, x, y, obstacle, xd, yd)

    def _shift_aside(self, t: float, x: float, y: float, obstacle: Tuple[int, float, float],
                     xd: float, yd: float) -> Tuple[float, float]:
        """Start the shift: ``offset`` perpendicular to the line robot-obstacle."""
        index, xo, yo = obstacle
        nx, ny = x - xo, y - yo
        norm = math.hypot(nx, ny) or 1.0
        px, py = -ny / norm, nx / norm
        # Push towards the side the reference already lies on (any side when collinear).
        side = 1.0 if (px * (xd - xo) + py * (yd - yo)) >= 0.0 else -1.0
        self._shift = (side * self.offset * px, side * self.offset * py)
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
