"""A finite reference that slows smoothly to rest at its end, instead of stopping at once.

A closed-form curve cut at ``duration`` (``control.references``) stops there from full
speed: p_d' jumps to 0 and the robot, which cannot stop at once, passes the point or ends
beside it and turns on the spot to come back and to the reference's heading. A reference
that a robot is given ends at rest: a Path timed here (``control.path_timing``) brakes
to its last point. ``EasedEnd`` does that to any curve by a time warp over the last
``ramp`` seconds [t_0, T] (t_0 = T - ramp): the reference at t is the curve at s(t), with

    ds/dt = phi(tau) = (1 + cos(pi tau)) / 2,   tau = (t - t_0) / ramp,
    s(t) = t_0 + ramp (tau + sin(pi tau) / pi) / 2,

so it follows the same path with the curve's heading (phi > 0 until T), its speed falls
continuously from the curve's to 0, and p_d'' = phi^2 p''(s) + phi' p'(s) is continuous
(phi' = 0 at both ends of the ramp): the deceleration along the path is at most
pi / 2 x speed / ramp. The reference comes to rest at the curve's point s(T) =
T - ramp / 2 at time T and rests there from T on, as every finite reference does. Before
t_0 it is the curve itself, sample for sample.
"""

from __future__ import annotations

import math
from typing import Tuple

import numpy as np
from vfo_avoid_ros.control.reference_types import ReferenceSample, VelocityReference


def ease(tau: float) -> Tuple[float, float, float]:
    """Return (s, phi, phi') of the warp at tau in [0, 1], in units of the ramp.

    s = (tau + sin(pi tau) / pi) / 2 is the curve time covered since the ramp began, phi
    = ds/dtau = (1 + cos(pi tau)) / 2 the speed ratio, phi' = d phi / d tau.
    """
    a = math.pi * tau
    return (0.5 * (tau + math.sin(a) / math.pi), 0.5 * (1.0 + math.cos(a)),
            -0.5 * math.pi * math.sin(a))


class EasedEnd:
    """``curve`` slowing to rest over its last ``ramp`` seconds (see the module docstring).

    ``curve`` must be finite (``duration`` < inf) and 0 < ``ramp`` <= its duration;
    ValueError otherwise. The duration stays the curve's.
    """

    def __init__(self, curve: VelocityReference, ramp: float) -> None:
        duration, ramp = float(curve.duration), float(ramp)
        if not math.isfinite(duration):
            raise ValueError('an end ramp needs a finite duration: a periodic reference '
                             'never ends')
        if not 0.0 < ramp <= duration:
            raise ValueError(f'end ramp must be > 0 and at most the duration {duration:g} s, '
                             f'got {ramp!r}')
        self.curve, self.ramp, self.duration = curve, ramp, duration
        self.ramp_start = duration - ramp
        self._last = curve.sample(self.curve_time(duration)).at_rest()

    def curve_time(self, t: float) -> float:
        """Return s(t), the curve's time at the reference's time t in the ramp."""
        tau = min(max((t - self.ramp_start) / self.ramp, 0.0), 1.0)
        return self.ramp_start + self.ramp * ease(tau)[0]

    def _curve_times(self, t: np.ndarray) -> np.ndarray:
        tau = np.clip((np.asarray(t, dtype=float) - self.ramp_start) / self.ramp, 0.0, 1.0)
        warped = self.ramp_start + 0.5 * self.ramp * (tau + np.sin(np.pi * tau) / np.pi)
        return np.where(t < self.ramp_start, t, warped)

    def sample(self, t: float) -> ReferenceSample:
        """q_d, p_d', p_d'' and sigma_d at time t (the curve's before the ramp)."""
        if t < self.ramp_start:
            return self.curve.sample(t)
        if t >= self.duration:
            return self._last
        s, phi, dphi = ease((t - self.ramp_start) / self.ramp)
        q = self.curve.sample(self.ramp_start + self.ramp * s)
        dphi /= self.ramp
        return ReferenceSample(q.x, q.y, phi * q.dx, phi * q.dy,
                               phi * phi * q.ddx + dphi * q.dx,
                               phi * phi * q.ddy + dphi * q.dy, q.theta, q.sigma)

    def positions(self, t: np.ndarray) -> np.ndarray:
        """p_d at many times, shape (N, 2)."""
        t = np.asarray(t, dtype=float).ravel()
        return self.curve.positions(self._curve_times(t))

    def velocities(self, t: np.ndarray) -> np.ndarray:
        """Return the curve's p_d' where the reference is at times t, shape (N, 2).

        For the excitation scan (``control.excitation``): the slowing to rest in the ramp
        is the designed end, as the rest after ``duration`` is, and not a loss of
        persistent excitation; the path's own velocity there (its cusps too) is scanned.
        """
        return self.curve.velocities(self._curve_times(np.asarray(t, dtype=float)))

    def speed_step(self) -> float:
        """Return the curve's speed sampling step."""
        return self.curve.speed_step()
