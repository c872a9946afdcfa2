"""Whether a goal of following a path is done, and how (beyond the paper): pure, no ROS.

A FollowPath goal (nodes.follow_path) is watched once per feedback period with the
robot's pose p = (x, y, theta), the reference as held q_d = (x_d, y_d) and whether the
law ran (a command of the law, or a rest at the goal) or a fault stopped the robot:

- **succeeded**: the reference has ended and ||p - p_end|| <= ``xy`` and
  |theta - theta_end| <= ``yaw`` (p_end, theta_end: the reference's last sample);
- **heading off**: the law rests at the final point (its goal tolerance; the robot
  within ``xy``) but the heading is off by more than ``yaw``: the law does not turn the
  robot on the spot at rest;
- **no progress**: control.progress.ProgressMonitor says ERROR (no progress towards
  q_d, or turning in place);
- **patience exceeded**: the law did not run (no pose, a stale or refused pose, no
  obstacle list, inside Delta, ...) for ``time_limit`` in a row;
- **timed out**: the goal is not done ``time_limit`` after the reference's scheduled end.

``time_limit`` 0: neither of the last two.
"""

from __future__ import annotations

from dataclasses import dataclass
import enum
import math
from typing import NamedTuple, Optional, Tuple

from vfo_avoid_ros.control.angles import wrap
from vfo_avoid_ros.control.progress import ProgressLevel, ProgressMonitor, ProgressParams

Pose = Tuple[float, float, float]


class Outcome(enum.Enum):
    """How a goal stands after a check."""

    RUNNING = 'running'
    SUCCEEDED = 'succeeded'
    HEADING_OFF = 'at the final point with the heading off'
    NO_PROGRESS = 'failed to make progress'
    PATIENCE_EXCEEDED = 'no command from the law'
    TIMED_OUT = 'time limit exceeded'


@dataclass(frozen=True)
class GoalLimits:
    """Goal tolerance, progress thresholds and the time limit of a goal."""

    xy: float = 0.01          # goal tolerance on the position [m]
    yaw: float = 0.05         # goal tolerance on the heading [rad]
    time_limit: float = 0.0   # [s]; 0: none
    progress: ProgressParams = ProgressParams()


class Verdict(NamedTuple):
    """The outcome of a check and one line that says why."""

    outcome: Outcome
    message: str = ''


class GoalWatch:
    """Watches one goal; ``end_time``: the clock time the reference is scheduled to end."""

    def __init__(self, limits: GoalLimits, final: Pose, end_time: float) -> None:
        self.limits = limits
        self.final = final
        self.end_time = end_time
        self._progress = ProgressMonitor(limits.progress)
        self._law_ran_at: Optional[float] = None   # time the law last ran

    def update(self, t: float, pose: Pose, held: Tuple[float, float], ended: bool,
               law_ran: bool, at_rest: bool = False) -> Verdict:
        """Check at clock time t.

        ``ended``: the reference's schedule reached its end; ``law_ran``: the last command
        came from the law (not a fault's zeros); ``at_rest``: the law rests at the final
        point.
        """
        lim = self.limits
        x, y, theta = pose
        distance = math.hypot(x - self.final[0], y - self.final[1])
        heading = abs(wrap(theta - self.final[2]))
        if ended and distance <= lim.xy:
            if heading <= lim.yaw:
                return Verdict(Outcome.SUCCEEDED, f'within {distance:.4f} m and {heading:.4f} '
                               'rad of the final pose')
            if at_rest:
                return Verdict(Outcome.HEADING_OFF, f'the heading is {heading:.3f} rad off '
                               f'the final pose (goal_tolerance_yaw {lim.yaw:g} rad)')
        if law_ran or self._law_ran_at is None:
            self._law_ran_at = t
        status = self._progress.update(t, x, y, theta, *held)
        if status.level is ProgressLevel.ERROR:
            return Verdict(Outcome.NO_PROGRESS, status.message)
        if lim.time_limit > 0.0:
            if t - self._law_ran_at > lim.time_limit:
                return Verdict(Outcome.PATIENCE_EXCEEDED, 'the law sent no command for '
                               f'{t - self._law_ran_at:.2f} s (follow_path_time_limit)')
            if t - self.end_time > lim.time_limit:
                return Verdict(Outcome.TIMED_OUT, f'{t - self.end_time:.2f} s past the '
                               "path's scheduled end, the goal "
                               f'{distance:.3f} m away (follow_path_time_limit)')
        return Verdict(Outcome.RUNNING)
