"""A generic differential-drive robot at the body level, as diff_drive_controller runs one.

What a user's robot under ros2_control looks like to the controller, beside the MTV3
model of ``plant.drive``: body commands (v, w) as a TwistStamped carries them, through the
link (delay, jitter, losses: ``drive.CommandLink``), taken by an update loop at
``drive_rate`` that, as Jazzy's diff_drive_controller does,

1. uses the last command delivered, or zero once its stamp is older than
   ``command_timeout`` (cmd_vel_timeout, 0.5 s: the robot brakes to zero);
2. clamps |v| <= v_max and |w| <= w_max separately (its speed limiters);
3. moves the setpoint towards that command by at most a_max / alpha_max per second
   (its acceleration limits; 0: none).

The body velocity (v, w) follows the setpoint through a first-order lag of time constant
``lag_time_constant`` (the wheels' hardware loops), integrated exactly under the held
setpoint, and the pose by eq. (1) along the arc of each stretch. The wheel angles and
speeds (joint states) follow from eq. (37) with ``wheel_radius`` and ``wheel_base``.
The odometry (its rate, noise, latency and drops) is ``plant.vision.VisionSensor`` on the
true pose, as for the MTV3.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence, Tuple

from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.control.kinematics import arc_step
from vfo_avoid_ros.control.wheels import unicycle_to_wheels, wheels_to_unicycle
from vfo_avoid_ros.plant.drive import command_link, TIME_EPS
from vfo_avoid_ros.plant.ground_truth import ClearanceMonitor
from vfo_avoid_ros.plant.planar_body import PlanarBody


def lag_step(value: float, target: float, tau: float, dt: float) -> Tuple[float, float]:
    """Return (new value, integral over dt) of tau x' = target - x from x = value.

    Exact for the target held over dt; tau = 0 jumps to the target at once.
    """
    if tau <= 0.0:
        return target, target * dt
    a = math.exp(-dt / tau)
    return target + (value - target) * a, target * dt + (value - target) * tau * (1.0 - a)


def ramp(value: float, target: float, max_step: float) -> float:
    """Return value moved towards target by at most max_step (max_step <= 0: no limit)."""
    if max_step <= 0.0:
        return target
    return value + min(max(target - value, -max_step), max_step)


class DiffDrive(PlanarBody):
    """The body-level robot: link, update loop with timeout and limits, lag, pose.

    The same interface as ``drive.Mtv3Drive`` (``advance_to``, ``pose``, ``link``,
    ``monitor``, the watchdog counters, wheel angles and speeds), with (v, w) commands in
    (``send_twist``); ``send_command`` takes wheel speeds and maps them with eq. (37).
    """

    def __init__(self, params: DriveParams) -> None:
        self.params = params
        self.ts = 1.0 / params.drive_rate
        #: fed the true position after every stretch of motion when set
        self.monitor: Optional[ClearanceMonitor] = None
        self.reset()

    def reset(self, pose: Optional[Sequence[float]] = None, t: float = 0.0) -> None:
        """Restart at time t and pose (default ``initial_pose``), at rest."""
        p = self.params
        self._place(p.initial_pose if pose is None else pose)
        self.link = command_link(p)
        self._t0 = float(t)
        self._k = 0                  # index of the next update
        self._time = float(t)
        self._command = (0.0, 0.0)   # the last (v, w) delivered
        self._stamp: Optional[float] = None   # its stamp
        self._setpoint = (0.0, 0.0)  # limited (v, w) the lag follows
        self._velocity = (0.0, 0.0)  # body (v, w) now
        self._wheel_angles = (0.0, 0.0)
        self.watchdog_stops = 0      # times the timeout zeroed a non-zero command
        self.last_delivery: Optional[float] = None
        self.watchdog_time: Optional[float] = None

    # -- inputs ---------------------------------------------------------------------
    def send_twist(self, t: float, v: float, w: float,
                   stamp: Optional[float] = None) -> Optional[float]:
        """Send (v, w) at time t, stamped ``stamp`` (default t); arrival time or None."""
        return self.link.send(t, v, w, stamp)

    def send_command(self, t: float, omega_r: float, omega_l: float) -> Optional[float]:
        """Send wheel speeds [rad/s] as (v, w) by eq. (37) with this robot's geometry."""
        w, v = wheels_to_unicycle(omega_r, omega_l, self.params.wheel_radius,
                                  self.params.wheel_base)
        return self.send_twist(t, v, w)

    def advance_to(self, t: float) -> None:
        """Run the robot up to time t (no-op if t is not later than ``time``)."""
        while True:
            t_update = self._t0 + self._k * self.ts
            if t_update > t + TIME_EPS:
                break
            self._move_to(t_update)
            self._update(t_update)
            self._k += 1
        self._move_to(t)

    # -- state ----------------------------------------------------------------------
    # time, pose and heading: plant.planar_body.PlanarBody
    @property
    def velocity(self) -> Tuple[float, float]:
        """Return the body velocity now: v [m/s] and w [rad/s]."""
        return self._velocity

    @property
    def setpoint(self) -> Tuple[float, float]:
        """The limited (v, w) the lag follows now."""
        return self._setpoint

    @property
    def wheel_speeds(self) -> Tuple[float, float]:
        """Wheel speeds (right, left) of the body velocity by eq. (37) [rad/s]."""
        v, w = self._velocity
        return unicycle_to_wheels(w, v, self.params.wheel_radius, self.params.wheel_base)

    @property
    def wheel_positions(self) -> Tuple[float, float]:
        """Wheel angles (right, left) [rad]."""
        return self._wheel_angles

    # -- internals ------------------------------------------------------------------
    def _update(self, t: float) -> None:
        """One update of the loop at t: deliveries, timeout, speed and acceleration limits."""
        p = self.params
        frames = self.link.deliver_until(t + TIME_EPS)
        if frames:
            last = frames[-1]
            self._command, self._stamp = (last.omega_r, last.omega_l), last.sent
            self.last_delivery = last.arrival
        v, w = self._command
        if (p.command_timeout > 0.0 and self._stamp is not None
                and t - self._stamp > p.command_timeout + TIME_EPS):
            if self._command != (0.0, 0.0):   # the command stream went silent
                self.watchdog_stops += 1
                self.watchdog_time = t
            v = w = 0.0
            self._command = (0.0, 0.0)
        v = min(max(v, -p.v_max), p.v_max)
        w = min(max(w, -p.w_max), p.w_max)
        sv, sw = self._setpoint
        self._setpoint = (ramp(sv, v, p.a_max * self.ts), ramp(sw, w, p.alpha_max * self.ts))

    def _move_to(self, t: float) -> None:
        """Integrate the lag and the pose up to t under the held setpoint."""
        dt = t - self._time
        if dt <= TIME_EPS:
            return
        tau = self.params.lag_time_constant
        (v, w), (sv, sw) = self._velocity, self._setpoint
        v, ds = lag_step(v, sv, tau, dt)
        w, dtheta = lag_step(w, sw, tau, dt)
        self._velocity = (v, w)
        self._x, self._y, self._theta = arc_step(self._x, self._y, self._theta, ds, dtheta)
        d_r, d_l = unicycle_to_wheels(dtheta, ds, self.params.wheel_radius,
                                      self.params.wheel_base)
        self._wheel_angles = (self._wheel_angles[0] + d_r, self._wheel_angles[1] + d_l)
        if self.monitor is not None:
            self.monitor.observe(self._time, dt, [self._x], [self._y])
        self._time = t
