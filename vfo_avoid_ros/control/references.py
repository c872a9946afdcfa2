"""Reference trajectories q_d(t) of Definition 1: analytic curves and time-stamped samples.

Every reference implements the ``Reference`` protocol of ``reference_types``. The path is
p_d(t); the orientation follows model (1), theta_d = Atan2(sigma_d y_d', sigma_d x_d'),
so with ``direction`` (sigma_d) = -1 the robot drives back first and theta_d is the
velocity angle + pi. ``direction`` never changes the path, only theta_d and sigma_d.
Before t = 0 a reference rests at its first point, from t = ``duration`` on at its last
one (zero derivatives, theta_d and sigma_d held). Analytic ``sample`` calls use ``math``
on Python floats only, since they run once per control step.

Every curve here is a ``VelocityReference``: it gives its velocity p_d' at many times
and the step to sample its speed at, for the persistent-excitation scan of
``control.excitation`` (``check_speed``), which a Lissajous without a common period runs
on itself when it is built.
"""

from __future__ import annotations

from bisect import bisect_right
from fractions import Fraction
import math
from typing import Any, Dict, Optional, Sequence, Tuple

import numpy as np
from scipy.interpolate import CubicSpline, PPoly
from vfo_avoid_ros.config.params import ScenarioParams
from vfo_avoid_ros.control.end_ramp import EasedEnd
from vfo_avoid_ros.control.excitation import scan_speed, TINY_SPEED
from vfo_avoid_ros.control.records import record
from vfo_avoid_ros.control.reference_types import Reference, ReferenceSample, VelocityReference

#: an instant with |u_2d| below this fraction of the axis speed amplitude counts as zero
_PE_TOLERANCE = 1e-6
#: largest denominator tried when looking for the common period of two frequencies
_MAX_DENOMINATOR = 1000
#: speed samples per period of the faster axis (the dips are then refined)
SAMPLES_PER_PERIOD = 100

Pair = Tuple[float, float]


def _pair(name: str, value: Sequence[float]) -> Pair:
    """Two finite floats, or ValueError naming the argument."""
    vals = tuple(float(v) for v in value)
    if len(vals) != 2 or not all(math.isfinite(v) for v in vals):
        raise ValueError(f'{name} needs two finite values, got {value!r}')
    return vals


def _finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value!r}')
    return value


def _sigma(direction: float) -> float:
    if direction not in (1, -1):
        raise ValueError(f'direction must be +1 or -1, got {direction!r}')
    return float(direction)


def _duration(duration: float) -> float:
    duration = float(duration)
    if not duration >= 0.0:
        raise ValueError(f'duration must be >= 0 (inf allowed), got {duration!r}')
    return duration


class _Analytic:
    """Clamping to [0, duration] shared by the closed-form references."""

    duration: float

    def _finish_init(self, duration: float) -> None:
        self.duration = _duration(duration)
        self._first = self._eval(0.0).at_rest()
        end = self.duration if math.isfinite(self.duration) else 0.0
        self._last = self._eval(end).at_rest()

    def _eval(self, t: float) -> ReferenceSample:
        raise NotImplementedError

    def _eval_positions(self, t: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def sample(self, t: float) -> ReferenceSample:
        """q_d, p_d', p_d'' and sigma_d at time t (at rest outside [0, duration))."""
        if t < 0.0:
            return self._first
        if t >= self.duration:
            return self._last
        return self._eval(t)

    def positions(self, t: np.ndarray) -> np.ndarray:
        """p_d at many times, shape (N, 2)."""
        tc = np.clip(np.asarray(t, dtype=float).ravel(), 0.0, self.duration)
        return self._eval_positions(tc)


def _common_period(wx: float, wy: float) -> Optional[float]:
    """Return the common period of sin(wx t) and sin(wy t), None if none with a small ratio."""
    ratio = Fraction(abs(wy / wx)).limit_denominator(_MAX_DENOMINATOR)
    if abs(float(ratio) - abs(wy / wx)) > 1e-12 * abs(wy / wx):
        return None
    return 2.0 * math.pi * ratio.denominator / abs(wx)


def _speed_vanishes(wx: float, px: float, wy: float, py: float, window: float) -> bool:
    """Tell whether x' and y' of the Lissajous vanish together at some t in [0, window].

    x' = 0 exactly at wx t + px = pi/2 + k pi; y' is proportional to cos(wy t + py).
    """
    lo, hi = sorted((px, px + wx * window))
    k = np.arange(math.ceil((lo - math.pi / 2) / math.pi),
                  math.floor((hi - math.pi / 2) / math.pi) + 1)
    t_k = (math.pi / 2 + k * math.pi - px) / wx
    return bool(np.any(np.abs(np.cos(wy * t_k + py)) < _PE_TOLERANCE))


class Lissajous(_Analytic):
    """x = cx + ax sin(wx t + px), y = cy + ay sin(wy t + py), the paper's Sec. 5 curve.

    Persistent excitation (u_2d != 0 for all t, Definition 1) is checked in the
    constructor. When the frequency ratio is a ratio of integers <= _MAX_DENOMINATOR the
    speed vanishes only where both cosines vanish together, which is tested exactly at
    every zero of x' over one common period (this covers every horizon). Otherwise the
    speed comes arbitrarily close to 0, but only over an ever longer time: it is checked
    by ``check_speed`` over [0, min(duration, horizon)], ``horizon`` being the time span
    the reference will be used over (the run's duration); the reference is refused only
    when it stops or has a cusp there. Zero amplitudes or frequencies, and incommensurate
    frequencies with neither a finite duration nor a horizon, raise ValueError.
    """

    def __init__(self, center: Sequence[float] = (0.0, 0.0),
                 amplitude: Sequence[float] = (0.6, 0.6),
                 frequency: Sequence[float] = (0.2, 0.4),
                 phase: Sequence[float] = (0.0, 0.0), direction: int = 1,
                 duration: float = math.inf, horizon: Optional[float] = None) -> None:
        self.center = _pair('center', center)
        self.amplitude = _pair('amplitude', amplitude)
        self.frequency = _pair('frequency', frequency)
        self.phase = _pair('phase', phase)
        self.sigma = _sigma(direction)
        (self._cx, self._cy), (ax, ay) = self.center, self.amplitude
        self._ax, self._ay = ax, ay
        (self._wx, self._wy), (self._px, self._py) = self.frequency, self.phase
        self._axw, self._ayw = ax * self._wx, ay * self._wy
        self._axw2, self._ayw2 = -self._axw * self._wx, -self._ayw * self._wy
        self._check_excitation(_duration(duration), horizon)
        self._finish_init(duration)

    def _check_excitation(self, duration: float, horizon: Optional[float]) -> None:
        if self._axw == 0.0 or self._ayw == 0.0:
            raise ValueError('Lissajous: an axis with zero amplitude or frequency makes the '
                             'speed u_2d vanish (persistent excitation, Definition 1)')
        if horizon is not None and not float(horizon) > 0.0:
            raise ValueError(f'Lissajous: horizon must be > 0 (inf allowed), got {horizon!r}')
        window = _common_period(self._wx, self._wy)
        if window is not None:
            if _speed_vanishes(self._wx, self._px, self._wy, self._py, window):
                raise ValueError(
                    f'Lissajous: frequencies {self.frequency} with phases {self.phase} give '
                    'an instant of zero speed (u_2d = 0 breaks persistent excitation)')
            return
        span = min(duration, math.inf if horizon is None else float(horizon))
        if not math.isfinite(span):
            raise ValueError(
                f'Lissajous: frequencies {self.frequency} are not in a ratio of integers <= '
                f'{_MAX_DENOMINATOR}; the speed comes arbitrarily close to 0 on an endless '
                'reference: give the horizon it will be used over (horizon=...)')
        if span > 0.0:
            scan_speed(self.velocities, 0.0, span, self.speed_step(), 'Lissajous: ')

    def velocities(self, t: np.ndarray) -> np.ndarray:
        """Return p_d' of the moving curve at many times, shape (N, 2) (no rest at the ends)."""
        return np.column_stack([self._axw * np.cos(self._wx * t + self._px),
                                self._ayw * np.cos(self._wy * t + self._py)])

    def speed_step(self) -> float:
        """Return the speed sampling step: SAMPLES_PER_PERIOD per period of the faster axis."""
        return 2.0 * math.pi / (SAMPLES_PER_PERIOD * max(abs(self._wx), abs(self._wy)))

    def _eval(self, t: float) -> ReferenceSample:
        ax_, ay_ = self._wx * t + self._px, self._wy * t + self._py
        sx, sy = math.sin(ax_), math.sin(ay_)
        dx, dy = self._axw * math.cos(ax_), self._ayw * math.cos(ay_)
        sig = self.sigma
        return record(ReferenceSample, (self._cx + self._ax * sx, self._cy + self._ay * sy,
                                        dx, dy, self._axw2 * sx, self._ayw2 * sy,
                                        math.atan2(sig * dy, sig * dx), sig))

    def _eval_positions(self, t: np.ndarray) -> np.ndarray:
        x = self._cx + self.amplitude[0] * np.sin(self._wx * t + self._px)
        y = self._cy + self.amplitude[1] * np.sin(self._wy * t + self._py)
        return np.column_stack([x, y])


class Circle(Lissajous):
    """x = cx + r cos(w t + phi), y = cy + r sin(w t + phi); speed r |w| everywhere."""

    def __init__(self, center: Sequence[float] = (0.0, 0.0), radius: float = 0.5,
                 omega: float = 0.2, phase: float = 0.0, direction: int = 1,
                 duration: float = math.inf) -> None:
        radius, omega, phase = (_finite(n, v) for n, v in
                                (('radius', radius), ('omega', omega), ('phase', phase)))
        if radius <= 0.0 or omega == 0.0:
            raise ValueError(f'Circle needs radius > 0 and omega != 0, got {radius}, {omega}')
        self.radius, self.omega = radius, omega
        super().__init__(center, (radius, radius), (omega, omega),
                         (phase + math.pi / 2, phase), direction, duration)


class FigureEight(Lissajous):
    """x = cx + ax sin(w t + phi), y = cy + ay sin(2 (w t + phi)): a lemniscate-like eight.

    Where x' = 0 (cos(w t + phi) = 0) the angle 2(w t + phi) is an odd multiple of pi, so
    |y'| = 2 |ay w| there: the speed never vanishes. ax, ay are the half widths.
    """

    def __init__(self, center: Sequence[float] = (0.0, 0.0),
                 amplitude: Sequence[float] = (0.6, 0.3), omega: float = 0.2,
                 phase: float = 0.0, direction: int = 1, duration: float = math.inf) -> None:
        omega, phase = _finite('omega', omega), _finite('phase', phase)
        self.omega = omega
        super().__init__(center, amplitude, (omega, 2.0 * omega), (phase, 2.0 * phase),
                         direction, duration)


class Line(_Analytic):
    """p_d = start + speed t (cos heading, sin heading); heading is the travel direction."""

    def __init__(self, start: Sequence[float] = (0.0, 0.0), heading: float = 0.0,
                 speed: float = 0.1, duration: float = math.inf,
                 direction: int = 1) -> None:
        self.start = _pair('start', start)
        self.heading = _finite('heading', heading)
        self.speed = _finite('speed', speed)
        if self.speed <= 0.0:
            raise ValueError(f'Line speed must be > 0 (persistent excitation), got {speed}')
        self.sigma = _sigma(direction)
        self._vx = self.speed * math.cos(self.heading)
        self._vy = self.speed * math.sin(self.heading)
        self._theta = math.atan2(self.sigma * self._vy, self.sigma * self._vx)
        self._finish_init(duration)

    def _eval(self, t: float) -> ReferenceSample:
        return record(ReferenceSample, (self.start[0] + self._vx * t,
                                        self.start[1] + self._vy * t, self._vx, self._vy,
                                        0.0, 0.0, self._theta, self.sigma))

    def _eval_positions(self, t: np.ndarray) -> np.ndarray:
        return np.column_stack([self.start[0] + self._vx * t, self.start[1] + self._vy * t])

    def velocities(self, t: np.ndarray) -> np.ndarray:
        """Return p_d' of the moving line at many times, shape (N, 2) (no rest at the end)."""
        return np.tile([self._vx, self._vy], (len(t), 1))

    def speed_step(self) -> float:
        """Return the speed sampling step: the speed is constant, the two ends suffice."""
        return math.inf


def _validated_samples(t: Sequence[float], x: Sequence[float], y: Sequence[float],
                       theta: Sequence[float]) -> Tuple[np.ndarray, ...]:
    arrays = [np.asarray(a, dtype=float) for a in (t, x, y, theta)]
    names = ('t', 'x', 'y', 'theta')
    for name, a in zip(names, arrays, strict=True):
        if a.ndim != 1:
            raise ValueError(f'SampledReference: {name} must be one-dimensional')
        if len(a) != len(arrays[0]):
            raise ValueError(f'SampledReference: {name} has {len(a)} samples, t has '
                             f'{len(arrays[0])}')
        if not np.all(np.isfinite(a)):
            raise ValueError(f'SampledReference: {name} contains NaN or inf')
    if len(arrays[0]) < 2:
        raise ValueError('SampledReference needs at least 2 samples')
    if not np.all(np.diff(arrays[0]) > 0.0):
        raise ValueError('SampledReference: stamps must be strictly increasing')
    return tuple(arrays)


def _knot_sigmas(vel: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """sigma_d at each knot: sign of p' . (cos theta, sin theta); rests take a neighbour's."""
    dot = vel[:, 0] * np.cos(theta) + vel[:, 1] * np.sin(theta)
    sig = np.where(np.abs(dot) > TINY_SPEED, np.sign(dot), np.nan)
    known = np.flatnonzero(np.isfinite(sig))
    if known.size == 0:
        return np.ones(len(sig))
    # every undecided knot takes the sigma of the previous decided one (the first decided
    # one for leading rests)
    idx = np.maximum.accumulate(np.where(np.isfinite(sig), np.arange(len(sig)), 0))
    idx[:known[0]] = known[0]
    return sig[idx]


class SampledReference:
    """A reference through time-stamped poses (a nav_msgs/Path), C2 cubic spline in time.

    Stamps are the times the robot must be at the poses; sample(t) takes t relative to
    the first stamp (kept in ``start_time``). theta_d = Atan2(sigma y', sigma x') from the
    spline wherever the speed is above TINY_SPEED, else the linearly interpolated
    (unwrapped) given orientation. sigma_d comes from the given orientations: the sign of
    p' . (cos theta, sin theta), so poses facing against the motion mean backward driving.
    """

    def __init__(self, t: Sequence[float], x: Sequence[float], y: Sequence[float],
                 theta: Sequence[float]) -> None:
        t, x, y, theta = _validated_samples(t, x, y, theta)
        self.start_time = float(t[0])
        tau = t - t[0]
        self.duration = float(tau[-1])
        self._spline = CubicSpline(tau, np.column_stack([x, y]), bc_type='not-a-knot')
        theta = np.unwrap(theta)
        self.sigmas = _knot_sigmas(self._spline(tau, 1), theta)
        c = self._spline.c  # (4, n - 1, 2): cubic, quadratic, linear, constant terms
        slope = np.diff(theta) / np.diff(tau)
        #: one row per spline piece: its start, the x and y coefficients, theta and its
        #: slope, the length, the sigmas at both ends (the step reads one row at a time)
        self._table = np.column_stack([tau[:-1], c[:, :, 0].T, c[:, :, 1].T, theta[:-1],
                                       slope, np.diff(tau), self.sigmas[:-1],
                                       self.sigmas[1:]])
        self._knots = tau[:-1].tolist()
        self._piece: Tuple[int, Tuple[float, ...]] = (-1, ())
        self._first = self._eval(0, 0.0).at_rest()
        self._last = self._eval(len(self._table) - 1, self.duration).at_rest()

    def __getstate__(self) -> Dict[str, Any]:
        """Pickle arrays only: a reference travels from the input process (nodes.input_prep).

        Python lists of the knots and of the pieces would cost the receiving thread a
        float object per value (about 2.5 ms for 3,000 poses, holding the interpreter
        lock the control step needs); the spline's coefficients are the table's.
        """
        state = dict(self.__dict__)
        del state['_knots'], state['_piece'], state['_spline']   # the table holds them
        return state

    def __setstate__(self, state: Dict[str, Any]) -> None:
        self.__dict__.update(state)
        table = self._table
        self._knots = table[:, 0].tolist()
        self._piece = (-1, ())
        x = np.append(table[:, 0], self.duration)
        self._spline = PPoly.construct_fast(
            np.stack([table[:, 1:5].T, table[:, 5:9].T], axis=-1), x)

    def _coefficients(self, i: int) -> Tuple[float, ...]:
        """Return the row of piece ``i`` as floats; the last one read is kept."""
        piece = self._piece
        if piece[0] != i:
            piece = self._piece = (i, tuple(self._table[i].tolist()))
        return piece[1]

    def _eval(self, i: int, t: float) -> ReferenceSample:
        t0, a3, a2, a1, a0, b3, b2, b1, b0, th0, dth, h, sig0, sig1 = self._coefficients(i)
        s = t - t0
        dx = (3.0 * a3 * s + 2.0 * a2) * s + a1
        dy = (3.0 * b3 * s + 2.0 * b2) * s + b1
        th = th0 + dth * s
        sig = sig0
        if sig0 != sig1:  # the motion reverses in this piece: follow the orientations
            dot = dx * math.cos(th) + dy * math.sin(th)
            if abs(dot) > TINY_SPEED:
                sig = math.copysign(1.0, dot)
            elif s > 0.5 * h:
                sig = sig1
        if dx * dx + dy * dy > TINY_SPEED * TINY_SPEED:
            th = math.atan2(sig * dy, sig * dx)
        return record(ReferenceSample, (((a3 * s + a2) * s + a1) * s + a0,
                                        ((b3 * s + b2) * s + b1) * s + b0, dx, dy,
                                        6.0 * a3 * s + 2.0 * a2, 6.0 * b3 * s + 2.0 * b2,
                                        th, sig))

    def sample(self, t: float) -> ReferenceSample:
        """q_d, p_d', p_d'' and sigma_d at t seconds after the first stamp."""
        if t < 0.0:
            return self._first
        if t >= self.duration:
            return self._last
        return self._eval(bisect_right(self._knots, t) - 1, t)

    def positions(self, t: np.ndarray) -> np.ndarray:
        """p_d at many times relative to the first stamp, shape (N, 2)."""
        tc = np.clip(np.asarray(t, dtype=float).ravel(), 0.0, self.duration)
        return self._spline(tc)

    def velocities(self, t: np.ndarray) -> np.ndarray:
        """Return the spline p_d' at times in [0, duration], shape (N, 2) (no rest at the end)."""
        return self._spline(np.clip(t, 0.0, self.duration), 1)

    def speed_step(self) -> float:
        """Return the speed sampling step: a quarter of the shortest spline piece."""
        return 0.25 * float(np.min(np.diff(self._knots + [self.duration])))


def make_reference(params: ScenarioParams,
                   horizon: Optional[float] = None) -> VelocityReference:
    """Build the reference trajectory described by the scenario parameters.

    ``horizon`` [s] is the time span from t = 0 the reference will be used over (the
    run's duration); it bounds the excitation check of a Lissajous whose frequencies have
    no common period (see ``Lissajous``). It defaults to ``params.path_horizon``, the span
    the scenario node publishes. Use ``check_speed`` for later windows and the warnings.
    With ``end_ramp`` > 0 the curve slows to rest over its last seconds
    (``control.end_ramp.EasedEnd``); 0 keeps its sudden stop at ``duration``.
    """
    curve = _curve(params, horizon)
    return EasedEnd(curve, params.end_ramp) if params.end_ramp > 0.0 else curve


def _curve(params: ScenarioParams, horizon: Optional[float]) -> VelocityReference:
    kind, dur, sig = params.trajectory, params.duration, params.direction
    if kind == 'lissajous':
        return Lissajous(params.center, params.amplitude, params.frequency, params.phase,
                         sig, dur, params.path_horizon if horizon is None else horizon)
    if kind == 'circle':
        return Circle(params.center, params.amplitude[0], params.frequency[0],
                      params.phase[0], sig, dur)
    if kind == 'figure_eight':
        return FigureEight(params.center, params.amplitude, params.frequency[0],
                           params.phase[0], sig, dur)
    if kind == 'line':
        return Line(params.center, params.line_heading, params.line_speed, dur, sig)
    raise ValueError(f'unknown trajectory type {kind!r}')


def sample_times(reference: Reference, horizon: float, resolution: float) -> np.ndarray:
    """Uniform times over [0, min(duration, horizon)], both ends included, step <= resolution.

    A zero-length span still gives two samples (0 and resolution) so that a Path built
    from them is a valid SampledReference.
    """
    if not (horizon > 0.0 and math.isfinite(horizon)):
        raise ValueError(f'horizon must be finite and > 0, got {horizon!r}')
    if not (resolution > 0.0 and math.isfinite(resolution)):
        raise ValueError(f'resolution must be finite and > 0, got {resolution!r}')
    span = min(reference.duration, horizon)
    if span <= 0.0:
        return np.array([0.0, resolution])
    n = max(1, math.ceil(span / resolution - 1e-9))
    return np.linspace(0.0, span, n + 1)


def path_samples(reference: Reference, horizon: float, resolution: float,
                 start: float = 0.0) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Arrays (t, x, y, theta) of a reference for publishing it as a nav_msgs/Path.

    ``start`` > 0 gives the window [start, start + horizon] of a periodic reference (a
    rolling Path); a finite reference is always published whole.
    """
    if not math.isfinite(reference.duration):
        t = max(0.0, start) + sample_times(reference, horizon, resolution)
    else:
        t = sample_times(reference, horizon, resolution)
    rows = [reference.sample(float(ti)) for ti in t]
    x, y, theta = (np.array([getattr(r, f) for r in rows]) for f in ('x', 'y', 'theta'))
    return t, x, y, theta
