"""Exact integration of the unicycle kinematics of eq. (1).

Pure ``math`` on floats: these functions run once per 512 Hz drive step.
"""

from __future__ import annotations

import math
from typing import Tuple

#: below this half turn angle sin(h)/h is evaluated by its Taylor series [rad]
_SERIES_LIMIT = 1e-3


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
