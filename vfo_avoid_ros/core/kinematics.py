"""Unicycle kinematics of eq. (1) and the wheel/unicycle velocity maps of eq. (37).

Pure ``math`` on floats: these functions run once per 512 Hz drive step.
"""

from __future__ import annotations

import math
from typing import Tuple

TWO_PI = 2.0 * math.pi

#: below this half turn angle sin(h)/h is evaluated by its Taylor series [rad]
_SERIES_LIMIT = 1e-3


def wrap_angle(a: float) -> float:
    """Wrap an angle to (-pi, pi]."""
    w = math.fmod(a, TWO_PI)
    if w > math.pi:
        w -= TWO_PI
    elif w <= -math.pi:
        w += TWO_PI
    return w


def sinc(h: float) -> float:
    """sin(h)/h, smooth through h = 0."""
    if -_SERIES_LIMIT < h < _SERIES_LIMIT:
        h2 = h * h
        return 1.0 - h2 * (1.0 / 6.0 - h2 / 120.0)
    return math.sin(h) / h


def arc_step(x: float, y: float, theta: float, ds: float,
             dtheta: float) -> Tuple[float, float, float]:
    """Move along a circular arc of length ``ds`` turning by ``dtheta``.

    The chord of the arc has length ds*sinc(dtheta/2) and points along theta + dtheta/2,
    which is the exact solution of eq. (1) for constant u over the step.
    """
    h = 0.5 * dtheta
    chord = ds * sinc(h)
    mid = theta + h
    return x + chord * math.cos(mid), y + chord * math.sin(mid), theta + dtheta


def integrate_unicycle(x: float, y: float, theta: float, u1: float, u2: float,
                       dt: float) -> Tuple[float, float, float]:
    """Exact solution of eq. (1) after ``dt`` for constant u1 (angular), u2 (linear).

    theta is not wrapped, so that steps compose exactly.
    """
    return arc_step(x, y, theta, u2 * dt, u1 * dt)


def wheels_to_unicycle(omega_r: float, omega_l: float, wheel_radius: float,
                       wheel_base: float) -> Tuple[float, float]:
    """Inverse of eq. (37): (u1, u2) from the right and left wheel speeds."""
    u1 = wheel_radius * (omega_r - omega_l) / wheel_base
    u2 = 0.5 * wheel_radius * (omega_r + omega_l)
    return u1, u2


def unicycle_to_wheels(u1: float, u2: float, wheel_radius: float,
                       wheel_base: float) -> Tuple[float, float]:
    """Eq. (37): right and left wheel speeds from (u1, u2)."""
    half = 0.5 * wheel_base * u1
    return (u2 + half) / wheel_radius, (u2 - half) / wheel_radius
