"""A robot at rest stays at rest (beyond the paper): the goal tolerance with hysteresis.

When the reference is at rest (before its start, at its end, or held by the freezing of
A2) and the robot is on it, e = p_d - p is pose noise, and so is the direction of
h* = kp e (eq. 8): theta_a (eq. 11) follows the noise round the circle and the robot
turns on the spot. ``RestHold`` decides, per step, from the error the law sees:

- ``Rest.HOLD``: within ``tolerance_xy`` of the point and ``tolerance_yaw`` of its
  heading: the command is exact zeros;
- ``Rest.ALIGN``: within ``tolerance_xy`` but not the heading, or not yet within it but
  within ``release`` times it with the point ahead or behind (the error across the
  heading below ``tolerance_xy``): fine positioning along the heading, turning towards
  the reference's heading, u1 = k1 (theta_d - theta), u2 = kp (e . [cos theta, sin theta])
  (forwards or backwards: the law would turn round to correct a centimetre behind it,
  and would steer by the direction of the noise; theta_d is noise-free). A point beside
  the robot is left to the law: driving along the heading never gets nearer to it than
  the error across the heading, and fine positioning would rest there for good (seen
  on the diff-drive plant: 1.2 cm beside the end of the reference, issue 23 item 7; the
  controller passes the error across at the end of the reference only). Once left to
  the law for that, the robot stays with it until it is inside the tolerance: fine
  positioning in between would turn it back to the reference's heading, the point beside
  it again, and the two would take turns turning it;
- ``Rest.RUN``: the law.

Once inside, the robot stays inside until the error exceeds ``release`` times the
tolerance (hysteresis), so noise round a tolerance cannot toggle the decision. With
``settle`` > 0 the position counts as inside only once the error has stayed below the
tolerance for that long: a robot that reaches the point at speed coasts on (its drive's
lag) and the law, not the hold, brings it back. With
``tolerance_yaw`` infinite there is no heading test and no fine positioning (the rule
the law has always applied at the end of a finite reference, ``goal_tolerance``).
"""

from __future__ import annotations

import enum
import math
from typing import Optional

from vfo_avoid_ros.control.reference_types import ReferenceSample


class Rest(enum.Enum):
    """What the rest hold decides for a step."""

    RUN = 'run'       # the law's command
    ALIGN = 'align'   # turn on the spot to the reference's heading
    HOLD = 'hold'     # exact zeros


def at_rest(sample: ReferenceSample) -> bool:
    """Tell whether a reference sample is at rest (zero velocity and acceleration)."""
    return sample.dx == 0.0 and sample.dy == 0.0 and sample.ddx == 0.0 and sample.ddy == 0.0


class RestHold:
    """The goal tolerance: position and heading, each with hysteresis."""

    def __init__(self, tolerance_xy: float, tolerance_yaw: float = math.inf,
                 release: float = 2.0, settle: float = 0.0) -> None:
        self.configure(tolerance_xy, tolerance_yaw, release, settle)
        self.reset()

    def configure(self, tolerance_xy: float, tolerance_yaw: float = math.inf,
                  release: float = 2.0, settle: float = 0.0) -> None:
        """Set the tolerances [m], [rad], the release factor (>= 1) and the settle time [s].

        The state is kept.
        """
        if not (tolerance_xy > 0.0 and tolerance_yaw > 0.0 and release >= 1.0
                and settle >= 0.0):
            raise ValueError('tolerances must be > 0, release >= 1 and settle >= 0')
        self.tolerance_xy = tolerance_xy
        self.tolerance_yaw = tolerance_yaw
        self.release = release
        self.settle = settle

    def reset(self) -> None:
        """Forget the state: the robot is not inside either tolerance."""
        self._near = False      # inside the position tolerance
        self._beside = False    # left to the law: the point was beside the robot
        self._aligned = False   # inside the heading tolerance (while near)
        self._within: Optional[float] = None   # since when below the tolerance (settling)

    def update(self, resting: bool, e_norm: float, e_theta: float, t: float = 0.0,
               e_across: float = 0.0) -> Rest:
        """Return the decision for the step at time ``t`` [s].

        ``resting``: whether the reference is at rest (and the rule applies); ``e_norm``:
        ||p_d - p|| [m]; ``e_theta``: the wrapped theta_d - theta [rad]; ``e_across``: the
        error across the robot's heading, e . [-sin theta, cos theta] [m].
        """
        if not resting:
            self.reset()
            return Rest.RUN
        self._near = self._position(e_norm, t)
        if not self._near:
            self._aligned = False
            close = e_norm < self.tolerance_xy * self.release
            self._beside = close and (self._beside or abs(e_across) >= self.tolerance_xy)
            align = close and not self._beside and not math.isinf(self.tolerance_yaw)
            return Rest.ALIGN if align else Rest.RUN
        self._beside = False
        if math.isinf(self.tolerance_yaw):
            return Rest.HOLD
        limit = self.tolerance_yaw * (self.release if self._aligned else 1.0)
        self._aligned = abs(e_theta) < limit
        return Rest.HOLD if self._aligned else Rest.ALIGN

    def _position(self, e_norm: float, t: float) -> bool:
        """Return whether the position is inside: released beyond release x, settled in."""
        if self._near:
            return e_norm < self.tolerance_xy * self.release
        if e_norm >= self.tolerance_xy:
            self._within = None
            return False
        if self._within is None:
            self._within = t
        return t - self._within >= self.settle
