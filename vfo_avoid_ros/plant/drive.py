"""The MTV3 drive control level of Sec. 5.1: radio link, 512 Hz PI wheel loops, DC motors.

The platform level sends wheel speed setpoints (eq. 38) over a radio link with a
transport delay and frame losses; on board, one discrete PI loop per wheel drives a
first-order DC motor. The motors are integrated exactly under the zero-order-hold
voltage, and the pose by eq. (1) with the mean wheel speeds of each drive step.

Everything per drive step is plain float arithmetic: ``Mtv3Drive.advance_to`` runs
whole stretches of drive steps between two link deliveries in one tight loop.
"""

from __future__ import annotations

from collections import deque
import math
from typing import Deque, List, NamedTuple, Optional, Sequence, Tuple

import numpy as np
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.control.kinematics import arc_step
from vfo_avoid_ros.plant.ground_truth import ClearanceMonitor
from vfo_avoid_ros.plant.planar_body import PlanarBody

LINK_STREAM = 0
VISION_STREAM = 1

#: times closer than this are taken as equal (drive grid vs. deliveries and targets) [s]
TIME_EPS = 1e-9

#: longest stretch of drive steps run by one inner loop (size of the step buffers)
_CHUNK = 1024


def random_stream(seed: int, stream: int) -> np.random.Generator:
    """Independent random stream ``stream`` of ``seed`` (link and vision never share)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(stream,)))


class CommandFrame(NamedTuple):
    """One command on the link: wheel speeds (MTV3), or (v, w) (plant.diff_drive)."""

    sent: float
    arrival: float
    omega_r: float
    omega_l: float


class CommandLink:
    """Radio link: delay + U(0, jitter) per frame, losses, deliveries in sending order."""

    def __init__(self, delay: float, jitter: float, loss: float,
                 rng: np.random.Generator) -> None:
        self.delay = float(delay)
        self.jitter = float(jitter)
        self.loss = float(loss)
        self._rng = rng
        self._queue: Deque[CommandFrame] = deque()
        self._last_arrival = -math.inf
        self.sent = 0
        self.lost = 0
        self.delivered = 0

    def send(self, t: float, omega_r: float, omega_l: float,
             stamp: Optional[float] = None) -> Optional[float]:
        """Send a frame at time t; return its arrival time, or None if it is lost.

        ``stamp`` (default t) is the frame's ``sent`` time, the one a receiver judges its
        age by (a TwistStamped's header stamp).
        """
        # both draws every frame, so the loss pattern does not depend on the jitter
        u_loss, u_jitter = self._rng.random(2)
        self.sent += 1
        if u_loss < self.loss:
            self.lost += 1
            return None
        arrival = max(t + self.delay + self.jitter * float(u_jitter), self._last_arrival)
        self._last_arrival = arrival
        sent = t if stamp is None else float(stamp)
        self._queue.append(CommandFrame(sent, arrival, float(omega_r), float(omega_l)))
        return arrival

    def next_delivery_time(self) -> float:
        """Arrival time of the next pending frame (inf when none is on the way)."""
        return self._queue[0].arrival if self._queue else math.inf

    def deliver_until(self, t: float) -> List[CommandFrame]:
        """Remove and return the frames that have arrived by time t, oldest first."""
        out = []
        queue = self._queue
        while queue and queue[0].arrival <= t:
            out.append(queue.popleft())
        self.delivered += len(out)
        return out

    @property
    def pending(self) -> int:
        """Number of frames on the way."""
        return len(self._queue)


def command_link(params: DriveParams) -> CommandLink:
    """Return a new radio link of a plant's parameters (delay, jitter, loss, its seed)."""
    return CommandLink(params.transport_delay, params.delay_jitter, params.frame_loss,
                       random_stream(params.seed, LINK_STREAM))


class DcMotorWheel:
    """One wheel: discrete PI speed loop with back-calculation anti-windup, DC motor.

    Motor: tau domega/dt = -omega + K V with |V| <= Vmax, integrated exactly for the
    voltage held over a step. PI: V = sat(kp e + I), then
    I += ki Ts e + kb (V - (kp e + I)) with the tracking gain kb = Ts / Ti, Ti = kp/ki:
    while saturated the integrator settles at the saturated voltage itself.
    """

    __slots__ = ('gain', 'tau', 'vmax', 'kp', 'ki_ts', 'kb', 'ts', '_a', '_c',
                 'setpoint', 'omega', 'angle', 'integral', 'voltage')

    def __init__(self, params: DriveParams) -> None:
        self.gain = params.motor_gain
        self.tau = params.motor_time_constant
        self.vmax = params.voltage_max
        self.ts = 1.0 / params.drive_rate
        self.kp = params.pi_kp
        self.ki_ts = params.pi_ki * self.ts
        self.kb = 1.0 if self.kp <= 0.0 else min(1.0, self.ki_ts / self.kp)
        self._a, self._c = self._zoh(self.ts)
        self.reset()

    def reset(self) -> None:
        """At rest, zero setpoint and integrator."""
        self.setpoint = 0.0
        self.omega = 0.0
        self.angle = 0.0
        self.integral = 0.0
        self.voltage = 0.0

    def _zoh(self, dt: float) -> Tuple[float, float]:
        """Speed decay a = exp(-dt/tau) and angle factor c = tau (1 - a) over dt."""
        a = math.exp(-dt / self.tau)
        return a, self.tau * (1.0 - a)

    def step(self) -> float:
        """Run one full drive step, a PI sample then the motor over Ts; return the new speed."""
        self.run(1, [0.0], self.ts)
        return self.omega

    def run(self, n: int, out: List[float], dt: Optional[float] = None) -> None:
        """Run n drive steps with a constant setpoint; angle increments go to out[:n].

        Each step samples the PI loop and holds its voltage for dt (Ts by default; a
        shorter dt only for a step cut short, as the last one of ``advance_to``).
        """
        if dt is None or dt == self.ts:
            dt, a, c = self.ts, self._a, self._c
        else:
            a, c = self._zoh(dt)
        sp, kp, ki_ts, kb = self.setpoint, self.kp, self.ki_ts, self.kb
        vmax, gain = self.vmax, self.gain
        w, integ, angle, v = self.omega, self.integral, self.angle, self.voltage
        for j in range(n):
            e = sp - w
            v = kp * e + integ
            if v > vmax:
                integ += ki_ts * e + kb * (vmax - v)
                v = vmax
            elif v < -vmax:
                integ += ki_ts * e - kb * (vmax + v)
                v = -vmax
            else:
                integ += ki_ts * e
            kv = gain * v
            d = kv * dt + (w - kv) * c
            w = kv + (w - kv) * a
            angle += d
            out[j] = d
        self.omega, self.integral, self.angle, self.voltage = w, integ, angle, v

    def coast(self, dt: float) -> float:
        """Motor alone for dt under the held voltage (the rest of a step); the increment."""
        a, c = self._zoh(dt)
        kv = self.gain * self.voltage
        d = kv * dt + (self.omega - kv) * c
        self.omega = kv + (self.omega - kv) * a
        self.angle += d
        return d


class Mtv3Drive(PlanarBody):
    """Both wheels, the command link and the unicycle pose, stepped at the drive rate.

    The PI loops sample at t0 + k Ts and use the last setpoint delivered by then; a
    lost frame leaves the setpoint unchanged. ``reset`` gives the state of a new drive
    (same random realisation of the link).
    """

    def __init__(self, params: DriveParams) -> None:
        self.params = params
        self.ts = 1.0 / params.drive_rate
        self.right = DcMotorWheel(params)
        self.left = DcMotorWheel(params)
        self._half_r = 0.5 * params.wheel_radius
        self._r_b = params.wheel_radius / params.wheel_base
        self._buf_r = [0.0] * _CHUNK
        self._buf_l = [0.0] * _CHUNK
        #: fed the true position after every drive step when set (plant.ground_truth)
        self.monitor: Optional[ClearanceMonitor] = None
        self.reset()

    def reset(self, pose: Optional[Sequence[float]] = None, t: float = 0.0) -> None:
        """Restart at time t and pose (default ``initial_pose``), wheels at rest."""
        p = self.params
        self._place(p.initial_pose if pose is None else pose)
        self.link = command_link(p)
        self.right.reset()
        self.left.reset()
        self._t0 = float(t)
        self._k = 0              # index of the current (or next) drive step
        self._time = float(t)
        self._mid_step = False   # True when step k is sampled and partly integrated
        self._last_delivery: Optional[float] = None   # time of the last frame delivered
        self.watchdog_stops = 0  # times the command watchdog zeroed the setpoints
        self.last_delivery: Optional[float] = None   # public copies for tests and tools
        self.watchdog_time: Optional[float] = None   # when the watchdog last fired

    # -- inputs ---------------------------------------------------------------------
    def send_command(self, t: float, omega_r: float, omega_l: float) -> Optional[float]:
        """Send wheel speed setpoints over the link at time t; arrival time or None."""
        return self.link.send(t, omega_r, omega_l)

    def advance_to(self, t: float) -> None:
        """Run the drive up to time t (no-op if t is not later than ``time``)."""
        if t <= self._time + TIME_EPS:
            return
        ts = self.ts
        if self._mid_step:
            t_next = self._grid(self._k + 1)
            if t < t_next - TIME_EPS:
                self._coast(t - self._time)
                self._time = t
                return
            self._coast(t_next - self._time)
            self._k += 1
            self._time = t_next
            self._mid_step = False
        n_left = int(math.floor((t - self._time) / ts + TIME_EPS / ts))
        while n_left > 0:
            t_k = self._time
            self._apply_deliveries(t_k)
            t_d = min(self.link.next_delivery_time(), self._watchdog_time())
            n = n_left
            if t_d < math.inf:
                n = min(n, max(1, int(math.ceil((t_d - t_k - TIME_EPS) / ts))))
            n = min(n, _CHUNK)
            self._run(n, ts)
            self._k += n
            self._time = self._grid(self._k)
            n_left -= n
        if t > self._time + TIME_EPS:
            self._apply_deliveries(self._time)
            self._run(1, t - self._time)
            self._time = t
            self._mid_step = True

    # -- state ----------------------------------------------------------------------
    # time, pose and heading: plant.planar_body.PlanarBody
    @property
    def wheel_positions(self) -> Tuple[float, float]:
        """Wheel angles (right, left) [rad]."""
        return self.right.angle, self.left.angle

    @property
    def wheel_speeds(self) -> Tuple[float, float]:
        """Wheel speeds (right, left) [rad/s]."""
        return self.right.omega, self.left.omega

    @property
    def setpoint(self) -> Tuple[float, float]:
        """Setpoints (right, left) the PI loops currently track [rad/s]."""
        return self.right.setpoint, self.left.setpoint

    @property
    def voltages(self) -> Tuple[float, float]:
        """The (right, left) motor voltages held over the current step [V]."""
        return self.right.voltage, self.left.voltage

    # -- internals ------------------------------------------------------------------
    def _grid(self, k: int) -> float:
        return self._t0 + k * self.ts

    def _apply_deliveries(self, t: float) -> None:
        frames = self.link.deliver_until(t + TIME_EPS)
        if frames:
            self.right.setpoint = frames[-1].omega_r
            self.left.setpoint = frames[-1].omega_l
            self._last_delivery = self.last_delivery = frames[-1].arrival
        elif t >= self._watchdog_time() - TIME_EPS:
            self.right.setpoint = self.left.setpoint = 0.0   # the link went silent
            self.watchdog_stops += 1
            self.watchdog_time = t

    def _watchdog_time(self) -> float:
        """Return when the watchdog zeroes the setpoints (inf: never, or already zero)."""
        timeout = self.params.command_timeout
        if (timeout <= 0.0 or self._last_delivery is None
                or (self.right.setpoint == 0.0 and self.left.setpoint == 0.0)):
            return math.inf
        return self._last_delivery + timeout

    def _run(self, n: int, dt: float) -> None:
        """Run n PI-sampled steps of length dt with constant setpoints, pose included."""
        buf_r, buf_l = self._buf_r, self._buf_l
        self.right.run(n, buf_r, dt)
        self.left.run(n, buf_l, dt)
        half_r, r_b = self._half_r, self._r_b
        x, y, th = self._x, self._y, self._theta
        monitor = self.monitor
        if monitor is None:
            for j in range(n):
                d_r = buf_r[j]
                d_l = buf_l[j]
                x, y, th = arc_step(x, y, th, half_r * (d_r + d_l), r_b * (d_r - d_l))
        else:
            xs, ys = [0.0] * n, [0.0] * n
            for j in range(n):
                d_r = buf_r[j]
                d_l = buf_l[j]
                x, y, th = arc_step(x, y, th, half_r * (d_r + d_l), r_b * (d_r - d_l))
                xs[j] = x
                ys[j] = y
            monitor.observe(self._time, dt, xs, ys)
        self._x, self._y, self._theta = x, y, th

    def _coast(self, dt: float) -> None:
        d_r = self.right.coast(dt)
        d_l = self.left.coast(dt)
        self._x, self._y, self._theta = arc_step(
            self._x, self._y, self._theta, self._half_r * (d_r + d_l),
            self._r_b * (d_r - d_l))
        if self.monitor is not None:
            self.monitor.observe(self._time, dt, [self._x], [self._y])
