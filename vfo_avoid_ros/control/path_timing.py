"""Time-parameterise a geometric path: the poses of an untimed nav_msgs/Path to p_d(t).

Nav2's planners, RViz tools and most scripts publish a Path whose stamps are all equal
(or zero): a geometry, no schedule. ``time_path`` gives it one, as samples (t, x, y,
theta) of the same form a time-stamped Path has, so the reference built from them (a
``SampledReference``) and everything downstream is what a timed Path gives.

The steps:

1. Repeated points (closer than ``REPEAT_DISTANCE``) are removed.
2. The polyline's corners are rounded by circular arcs (each arc uses at most half of
   its two segments and stays within ``corner_tolerance`` of the corner), so the curve is
   G1 with piecewise constant curvature kappa(s): lines and arcs in arc length s.
3. A path that turns back (a cusp: the next segment points against the previous one, a
   turn of more than 90 degrees at a pose) is refused. The VFO law tracks a reference
   that moves persistently (Definition 1, u_2d != 0); a reversal needs the robot to
   stop and turn on the spot, which is a new path: send the two parts one after the
   other, or a timed Path. A 90 degree corner is a corner, not a cusp.
4. The speed is capped along s by ``path_speed``, by the lateral acceleration
   (v <= sqrt(a_lat / |kappa|)) and by the wheels: a diff-drive's faster wheel turns at
   v (1 + |kappa| b / 2) / r_w, kept below ``WHEEL_SHARE`` of omega_max so the
   feedback keeps a share of the wheel speed. The caps are eroded by the distance the
   smoothing window covers (step 6 then keeps them).
5. A forward and a backward pass with ``path_accel`` give the fastest speed profile
   under the caps that starts and ends at rest (v^2 linear in s between grid points).
6. The velocity is made C1: v(t) is averaged over a window of ``SMOOTHING_TIME`` (the
   acceleration becomes continuous, its size stays below ``path_accel``), so the VFO
   feed-forward (u_1d = kappa u_2d, and the rate of theta_d) is bounded. The profile
   still starts and ends at rest, and covers the same arc length.
7. Samples every ``step`` seconds: positions on the rounded curve, theta from its
   tangent. Poses that carry an orientation (a yaw other than exactly 0, the identity
   quaternion's) decide the direction: when they face against the motion on the whole
   (the mean of cos(theta_pose - tangent) is negative) the path is driven backward
   (sigma_d = -1, theta_d = tangent + pi), else forward.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import NamedTuple, Sequence, Tuple

import numpy as np
from vfo_avoid_ros.config.params import PathTiming

#: consecutive points closer than this are one point [m]
REPEAT_DISTANCE = 1e-6
#: largest distance of a rounded corner's arc from the corner [m]
CORNER_TOLERANCE = 0.05
#: the speed profile is computed on an arc-length grid at most this fine [m]
GRID_STEP = 0.005
#: the fewest grid intervals of a path, however short (a few mm)
MIN_INTERVALS = 4
#: time window of the velocity's moving average: jerk <= path_accel / this [s]
SMOOTHING_TIME = 0.25
#: time between output samples [s]
SAMPLE_STEP = 0.05
#: extra samples near each end of a timed path, each half as far from it as the last
END_KNOTS = 12
#: share of the wheel speed limit the reference may use; the rest is for the feedback
WHEEL_SHARE = 0.8


def times_here(mode: PathTiming, stamps_ns: np.ndarray) -> bool:
    """Tell whether a Path with these stamps is timed here rather than by its stamps."""
    if mode is PathTiming.STAMPS:
        return False
    if mode is PathTiming.SPEED:
        return True
    return not bool(np.all(np.diff(stamps_ns) > 0))


@dataclass(frozen=True)
class SpeedLimits:
    """What bounds the speed along a path (every field > 0).

    ``speed`` [m/s] the cruise speed, ``accel`` [m/s^2] the along-path acceleration,
    ``lateral_accel`` [m/s^2] v^2 |kappa|, ``wheel_speed`` [m/s] the rim speed a wheel may
    reach (WHEEL_SHARE omega_max r_w), ``half_base`` [m] half the distance between the
    wheels.
    """

    speed: float
    accel: float
    lateral_accel: float
    wheel_speed: float
    half_base: float

    def __post_init__(self) -> None:
        for name in ('speed', 'accel', 'lateral_accel', 'wheel_speed', 'half_base'):
            value = getattr(self, name)
            if not (value > 0.0 and math.isfinite(value)):
                raise ValueError(f'SpeedLimits.{name} must be finite and > 0, got {value!r}')

    def caps(self, kappa: np.ndarray) -> np.ndarray:
        """Return the highest speed at curvatures ``kappa`` [1/m]."""
        k = np.abs(np.asarray(kappa, dtype=float))
        with np.errstate(divide='ignore'):
            lateral = np.where(k > 0.0, np.sqrt(self.lateral_accel / np.maximum(k, 1e-300)),
                               np.inf)
        wheel = self.wheel_speed / (1.0 + k * self.half_base)
        return np.minimum(np.minimum(self.speed, lateral), wheel)


def robot_limits(path_speed: float, path_accel: float, path_lateral_accel: float,
                 omega_wheel_max: float, wheel_radius: float,
                 wheel_base: float) -> SpeedLimits:
    """Return the SpeedLimits of a diff-drive robot (its wheels) and the path parameters."""
    return SpeedLimits(path_speed, path_accel, path_lateral_accel,
                       WHEEL_SHARE * omega_wheel_max * wheel_radius, 0.5 * wheel_base)


class Curve(NamedTuple):
    """Pieces of constant curvature in arc length.

    Piece k starts at s0[k] at (x0[k], y0[k]) heading psi0[k], with curvature kappa[k],
    and is length[k] long.
    """

    s0: np.ndarray
    x0: np.ndarray
    y0: np.ndarray
    psi0: np.ndarray
    kappa: np.ndarray
    length: np.ndarray

    @property
    def total(self) -> float:
        """Return the arc length of the whole curve [m]."""
        return float(self.s0[-1] + self.length[-1])

    def piece_of(self, s: np.ndarray) -> np.ndarray:
        """Return the index of the piece each arc length falls in."""
        return np.clip(np.searchsorted(self.s0, s, side='right') - 1, 0, len(self.s0) - 1)

    def at(self, s: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (x, y, tangent angle) at arc lengths ``s`` (clipped to the curve)."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.total)
        k = self.piece_of(s)
        sigma = s - self.s0[k]
        half = 0.5 * self.kappa[k] * sigma
        chord = sigma * np.sinc(half / np.pi)   # sin(half) / half, 1 on a line
        mid = self.psi0[k] + half
        return (self.x0[k] + chord * np.cos(mid), self.y0[k] + chord * np.sin(mid),
                self.psi0[k] + 2.0 * half)


def clean_points(x: Sequence[float], y: Sequence[float],
                 theta: Sequence[float]) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the points with repeated ones (closer than REPEAT_DISTANCE) removed."""
    x, y, theta = (np.asarray(a, dtype=float) for a in (x, y, theta))
    keep = [0]
    for k in range(1, len(x)):
        j = keep[-1]
        if math.hypot(x[k] - x[j], y[k] - y[j]) > REPEAT_DISTANCE:
            keep.append(k)
    return x[keep], y[keep], theta[keep]


def rounded_curve(x: np.ndarray, y: np.ndarray,
                  corner_tolerance: float = CORNER_TOLERANCE) -> Curve:
    """Return the polyline through (x, y) with its corners rounded by arcs.

    Raise ValueError for fewer than 2 distinct points or a cusp (a turn above 90 deg).
    """
    if len(x) < 2:
        raise ValueError('the path has fewer than 2 distinct points')
    dx, dy = np.diff(x), np.diff(y)
    seg = np.hypot(dx, dy)
    psi = np.arctan2(dy, dx)
    turn = np.angle(np.exp(1j * np.diff(psi)))   # signed turn at each interior point
    back = np.flatnonzero(np.abs(turn) > 0.5 * math.pi + 1e-9)
    if back.size:
        k = int(back[0]) + 1
        raise ValueError(
            f'the path turns back at pose {k} ({math.degrees(abs(turn[k - 1])):.0f} deg: a '
            'cusp); an untimed path must keep moving forward (the VFO law tracks a moving '
            'reference): send the parts one after the other, or a time-stamped path')
    half_tan = np.tan(0.5 * np.abs(turn))
    excess = 1.0 / np.cos(0.5 * np.abs(turn)) - 1.0   # corner distance per unit radius
    with np.errstate(divide='ignore', invalid='ignore'):
        by_tolerance = np.where(excess > 0.0, corner_tolerance * half_tan / excess, np.inf)
    tangent = np.minimum(np.minimum(0.5 * seg[:-1], 0.5 * seg[1:]), by_tolerance)
    tangent = np.where(np.abs(turn) > 1e-12, tangent, 0.0)
    t_in = np.concatenate([[0.0], tangent])    # cut at the start of each segment
    t_out = np.concatenate([tangent, [0.0]])   # cut at its end
    pieces = []   # (x0, y0, psi0, kappa, length)
    for k in range(len(seg)):
        line = seg[k] - t_in[k] - t_out[k]
        ux, uy = math.cos(psi[k]), math.sin(psi[k])
        sx, sy = x[k] + t_in[k] * ux, y[k] + t_in[k] * uy
        if line > 1e-12:
            pieces.append((sx, sy, psi[k], 0.0, line))
        if k < len(turn) and t_out[k] > 0.0:
            radius = t_out[k] / half_tan[k]
            arc = radius * abs(turn[k])
            ex, ey = x[k + 1] - t_out[k] * ux, y[k + 1] - t_out[k] * uy
            pieces.append((ex, ey, psi[k], turn[k] / arc, arc))
    table = np.array(pieces, dtype=float).reshape(-1, 5)
    # unwrap the headings so the tangent angle is continuous along the curve
    table[:, 2] = psi[0] + np.concatenate(
        [[0.0], np.cumsum(np.angle(np.exp(1j * np.diff(table[:, 2]))))])
    s0 = np.concatenate([[0.0], np.cumsum(table[:-1, 4])])
    return Curve(s0, table[:, 0], table[:, 1], table[:, 2], table[:, 3], table[:, 4])


def _grid(curve: Curve) -> np.ndarray:
    """Return arc lengths every GRID_STEP at most, every piece boundary included."""
    # at least two intervals: with one, both ends at rest leave no speed between them
    n = max(MIN_INTERVALS, math.ceil(curve.total / GRID_STEP))
    s = np.unique(np.concatenate([np.linspace(0.0, curve.total, n + 1), curve.s0]))
    s = s[np.concatenate([np.diff(s) > 1e-9, [False]])]   # no point within 1 nm of the next
    return np.append(s, curve.total)


def _eroded_caps(curve: Curve, s: np.ndarray, limits: SpeedLimits,
                 reach: float) -> np.ndarray:
    """Return the speed caps at the grid points: the lowest cap of any piece within ``reach``."""
    cap = limits.caps(curve.kappa)
    lo = curve.piece_of(np.maximum(s - reach, 0.0))
    hi = curve.piece_of(np.minimum(s + reach, curve.total))
    # pieces are few next to the grid points: a running minimum over [lo, hi]
    out = np.empty(len(s))
    for i, (a, b) in enumerate(zip(lo.tolist(), hi.tolist(), strict=True)):
        out[i] = cap[a:b + 1].min()
    return out


def speed_profile(s: np.ndarray, caps: np.ndarray, accel: float) -> np.ndarray:
    """Return the fastest speeds on the grid ``s`` under ``caps`` and ``accel``.

    At rest at both ends; a forward pass (accelerating) and a backward one (braking).
    """
    v = np.array(caps, dtype=float)
    v[0] = v[-1] = 0.0
    ds = np.diff(s)
    for i in range(1, len(s)):
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2.0 * accel * ds[i - 1]))
    for i in range(len(s) - 2, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2.0 * accel * ds[i]))
    return v


def _times(s: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Return the times at the grid points (constant acceleration between them)."""
    return np.concatenate([[0.0], np.cumsum(2.0 * np.diff(s) / (v[:-1] + v[1:]))])


class _WindowAverage:
    """The mean of a profile's motion s_p(u) over the past ``window``, exact.

    s_p (at rest before 0 and at its end after T) is piecewise quadratic in u; its
    integral S(u) is piecewise cubic, so the mean (S(t) - S(t - window)) / window is
    exact up to rounding, which grows with S: it is small near t = 0 only.
    """

    def __init__(self, s: np.ndarray, v: np.ndarray, window: float) -> None:
        self.window = window
        self._t = _times(s, v)
        h = np.diff(self._t)
        self._s, self._v = s, v
        self._a = np.diff(v) / h
        self._S = np.concatenate([[0.0], np.cumsum(
            s[:-1] * h + v[:-1] * h * h / 2.0 + self._a * h ** 3 / 6.0)])
        self.end = float(self._t[-1])

    def _integral(self, u: np.ndarray) -> np.ndarray:
        i = np.clip(np.searchsorted(self._t, u, side='right') - 1, 0, len(self._a) - 1)
        w = np.clip(u, 0.0, self.end) - self._t[i]
        inside = (self._S[i] + self._s[i] * w + self._v[i] * w * w / 2.0
                  + self._a[i] * w ** 3 / 6.0)
        return np.where(u <= 0.0, 0.0, inside + self._s[-1] * np.maximum(u - self.end, 0.0))

    def __call__(self, t: np.ndarray) -> np.ndarray:
        return (self._integral(t) - self._integral(t - self.window)) / self.window


class SmoothedMotion:
    """s(t) of a speed profile (s, v) with its velocity averaged over ``window`` [s].

    s(t) = the mean of the profile's motion s_p over [t - window, t], so v(t) = (s_p'(t)
    ... ) = (v_p averaged): the acceleration is continuous and no larger than the
    profile's, v(t) lies between the profile's speeds over the window, the motion starts
    at rest at t = 0 and ends at rest at ``duration`` = T + window, covering the same arc
    length. The second half is computed from the reversed profile (s(t) = L - s_rev(
    duration - t), an identity), so that the rounding stays small at both ends.
    """

    def __init__(self, s: np.ndarray, v: np.ndarray, window: float = SMOOTHING_TIME) -> None:
        self.window = float(window)
        self.length = float(s[-1])
        self._forward = _WindowAverage(s, v, self.window)
        self._backward = _WindowAverage(self.length - s[::-1], v[::-1], self.window)
        self.duration = self._forward.end + self.window

    def arc_length(self, t: np.ndarray) -> np.ndarray:
        """Return s(t) at times ``t`` in [0, duration]."""
        t = np.asarray(t, dtype=float)
        late = t > 0.5 * self.duration
        s = np.where(late, self.length - self._backward(self.duration - t),
                     self._forward(t))
        return np.clip(s, 0.0, self.length)


def _direction(theta: np.ndarray, tangent: np.ndarray) -> float:
    """sigma_d of the poses that carry an orientation (yaw != 0): -1 when they face back."""
    carried = theta != 0.0
    if not np.any(carried):
        return 1.0
    return -1.0 if float(np.mean(np.cos(theta[carried] - tangent[carried]))) < 0.0 else 1.0


class TimedPath(NamedTuple):
    """Samples of a timed path (t [s] from 0, x, y, theta) and its sigma_d."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    sigma: float


def time_path(x: Sequence[float], y: Sequence[float], theta: Sequence[float],
              limits: SpeedLimits, step: float = SAMPLE_STEP,
              corner_tolerance: float = CORNER_TOLERANCE) -> TimedPath:
    """Time-parameterise the path through (x, y) (see the module docstring).

    ``theta`` are the poses' yaws (0: none given). Return samples every ``step`` s from
    0 (at rest at the first point) to the end (at rest at the last point). Raise
    ValueError for a path with fewer than 2 distinct points or with a cusp.
    """
    if not (step > 0.0 and math.isfinite(step)):
        raise ValueError(f'step must be finite and > 0, got {step!r}')
    px, py, pth = clean_points(x, y, theta)
    curve = rounded_curve(px, py, corner_tolerance)
    s = _grid(curve)
    reach = limits.speed * SMOOTHING_TIME
    v = speed_profile(s, _eroded_caps(curve, s, limits, reach), limits.accel)
    motion = SmoothedMotion(s, v)
    t = sample_times(motion.duration, step)
    xs, ys, psi = curve.at(motion.arc_length(t))
    _, _, vertex_tangent = curve.at(_vertex_arc_lengths(curve, px, py))
    sigma = _direction(pth, vertex_tangent)
    return TimedPath(t, xs, ys, psi if sigma > 0.0 else psi + math.pi, sigma)


def sample_times(duration: float, step: float) -> np.ndarray:
    """Return times every ``step`` over [0, duration], END_KNOTS more near each end.

    The reference is a cubic spline in time through the samples; knots that halve their
    distance to each end make its velocity vanish there to rounding (the motion at rest),
    where uniform knots would leave an error of ~1e-7 m/s pointing anywhere.
    """
    n = max(1, math.ceil(duration / step - 1e-9))
    uniform = np.linspace(0.0, duration, n + 1)
    first = uniform[1] * 0.5 ** np.arange(1, END_KNOTS + 1)
    times = np.concatenate([uniform, first, duration - first])
    return np.unique(np.round(times * 1e9) * 1e-9)   # whole nanoseconds, as stamps


def _vertex_arc_lengths(curve: Curve, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Return approximate arc lengths of the path's points: cumulative chord lengths, scaled."""
    chord = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    return chord * (curve.total / chord[-1])
