"""Progress monitoring (beyond the paper): whether the robot gets where it is sent.

The law guarantees no collision, not arrival: with A1 violated, at a saddle (Remark 4.1)
or under pose noise at the rim of Gamma the robot may rest, or turn on the spot, while
its reference waits. ``ProgressMonitor`` watches, per control step, the robot's position
p = (x, y), its heading theta and the reference as held q_d = (x_d, y_d) (what the law
tracks, frozen or not), and says so:

- **no progress**: within ``progress_timeout`` the robot neither came ``progress_distance``
  closer to q_d (or within ``tracking_tolerance`` of it: a robot on its reference needs no
  progress towards it) nor moved ``progress_distance`` away from where it was at its last
  progress (Nav2's progress checker: a displacement of 0.5 m in 10 s). WARN after
  ``warn_fraction`` of the timeout, ERROR at it.

  Both count, because neither alone is progress towards q_d. The distance alone calls a
  detour a stall: going round an obstacle that blocks the way, ||p - q_d|| first stays or
  grows (and a robot 0.3 m from q_d can never come 0.5 m closer), so a go-round of 1 m at
  0.1 m/s was flagged while it was making its way. The displacement alone misses a robot
  at rest whose reference comes to it (freeze mode none). What is flagged is a robot
  that keeps within a circle of ``progress_distance`` without approaching q_d: at rest
  (a deadlock at the rim of Gamma, Remark 4.1), crawling, or rocking to and fro.
- **turning in place**: the net heading change since the robot last moved
  ``turn_radius`` away is above ``max_turn_in_place`` (WARN above ``warn_fraction`` of
  it). Net, not summed: pose noise on theta does not accumulate, a spin does.

Pure: no ROS; a node publishes the status (level and reason) on /diagnostics.
"""

from __future__ import annotations

from dataclasses import dataclass
import enum
import math
from typing import NamedTuple, Optional

from vfo_avoid_ros.control.angles import wrap


class ProgressLevel(enum.IntEnum):
    """Severity, ordered as diagnostic_msgs/DiagnosticStatus levels (OK 0, WARN 1, ERROR 2)."""

    OK = 0
    WARN = 1
    ERROR = 2


class StuckReason(enum.Enum):
    """Why the monitor is not OK."""

    NONE = 'none'
    NO_PROGRESS = 'no progress towards the reference'
    TURNING_IN_PLACE = 'turning in place'


@dataclass(frozen=True)
class ProgressParams:
    """Thresholds of the progress monitor."""

    progress_distance: float = 0.5    # decrease of ||p - q_d||, or displacement [m] (Nav2)
    progress_timeout: float = 10.0    # ... within this time [s] (Nav2: 10 s)
    tracking_tolerance: float = 0.05  # closer than this to q_d counts as on it [m]; [chosen]
    max_turn_in_place: float = 2.0 * math.pi   # net turn on the spot allowed [rad]; [chosen]
    turn_radius: float = 0.05         # moving farther than this is not "in place" [m]
    warn_fraction: float = 0.5        # WARN from this fraction of a limit on

    def __post_init__(self) -> None:
        for name in ('progress_distance', 'progress_timeout', 'tracking_tolerance',
                     'max_turn_in_place', 'turn_radius'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} must be finite and > 0, got {value!r}')
        if not 0.0 < self.warn_fraction <= 1.0:
            raise ValueError(f'warn_fraction must be in (0, 1], got {self.warn_fraction!r}')


class ProgressStatus(NamedTuple):
    """The monitor's verdict after a step."""

    level: ProgressLevel
    reason: StuckReason
    stalled_for: float   # time since the last progress towards q_d [s]
    turned: float        # net heading change since the robot last moved [rad]

    @property
    def message(self) -> str:
        """One line for /diagnostics and the log."""
        if self.level is ProgressLevel.OK:
            return 'making progress'
        if self.reason is StuckReason.TURNING_IN_PLACE:
            return f'{self.reason.value}: {abs(self.turned) / (2.0 * math.pi):.1f} turns'
        return f'{self.reason.value} for {self.stalled_for:.1f} s'


class ProgressMonitor:
    """Watches progress towards the reference as held (or on the way round) and spins."""

    def __init__(self, params: ProgressParams = ProgressParams()) -> None:
        self.params = params
        self.reset()

    def reset(self) -> None:
        """Forget the baselines (a new mission)."""
        self._since: Optional[float] = None      # time of the last progress
        self._best = math.inf                    # ||p - q_d|| at that time
        self._origin = (0.0, 0.0)                # (x, y) at that time
        self._anchor: Optional[tuple] = None     # (x, y) where the robot last moved from
        self._theta: Optional[float] = None      # unwrapped heading now
        self._theta_anchor = 0.0

    def update(self, t: float, x: float, y: float, theta: float, xd: float,
               yd: float) -> ProgressStatus:
        """Take the step at time t: pose (x, y, theta) and the held reference (xd, yd)."""
        p = self.params
        distance = math.hypot(x - xd, y - yd)
        moved = math.hypot(x - self._origin[0], y - self._origin[1])
        if (self._since is None or distance <= p.tracking_tolerance
                or distance <= self._best - p.progress_distance
                or moved >= p.progress_distance):
            self._since, self._best, self._origin = t, distance, (x, y)
        stalled = t - self._since
        turned = self._turn(x, y, theta)
        level_progress = self._level(stalled, p.progress_timeout)
        level_turn = self._level(abs(turned), p.max_turn_in_place)
        if level_turn >= level_progress and level_turn is not ProgressLevel.OK:
            return ProgressStatus(level_turn, StuckReason.TURNING_IN_PLACE, stalled, turned)
        if level_progress is not ProgressLevel.OK:
            return ProgressStatus(level_progress, StuckReason.NO_PROGRESS, stalled, turned)
        return ProgressStatus(ProgressLevel.OK, StuckReason.NONE, stalled, turned)

    def _turn(self, x: float, y: float, theta: float) -> float:
        """Return the net heading change since the robot last left a turn_radius circle."""
        if self._theta is None:
            self._theta = theta
        else:
            self._theta += wrap(theta - self._theta)
        if (self._anchor is None
                or math.hypot(x - self._anchor[0], y - self._anchor[1]) > self.params.turn_radius):
            self._anchor, self._theta_anchor = (x, y), self._theta
        return self._theta - self._theta_anchor

    def _level(self, value: float, limit: float) -> ProgressLevel:
        if value > limit:
            return ProgressLevel.ERROR
        if value > self.params.warn_fraction * limit:
            return ProgressLevel.WARN
        return ProgressLevel.OK
