"""Angle helpers: wrapping to S^1 (f_theta of eq. 6) and the continuous Atan2c of eq. (11)."""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap(angle: float) -> float:
    """Map an angle to (-pi, pi] (the f_theta of eq. 6)."""
    a = math.fmod(angle + math.pi, TWO_PI)
    if a <= 0.0:
        a += TWO_PI
    return a - math.pi


def atan2c(y: float, x: float, previous: Optional[float]) -> float:
    """Continuous Atan2: the value of atan2(y, x) + 2 k pi closest to ``previous``.

    Atan2c of eq. (11) (defined in the paper's ref. [29]): it follows the angle over any
    number of turns, so it never jumps by 2 pi. With no previous value it is atan2(y, x).
    """
    a = math.atan2(y, x)
    if previous is None:
        return a
    return previous + wrap(a - previous)


def yaw_from_quaternion(w: float, x: float, y: float, z: float) -> float:
    """Rotation about z (ZYX yaw) of a quaternion of any norm, in (-pi, pi].

    atan2(2 (w z + x y), w^2 + x^2 - y^2 - z^2) is invariant to the quaternion's scale,
    unlike the unit-norm form atan2(., 1 - 2 (y^2 + z^2)).
    """
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def yaw_from_quaternions(w: np.ndarray, x: np.ndarray, y: np.ndarray,
                         z: np.ndarray) -> np.ndarray:
    """yaw_from_quaternion of arrays of quaternions, element by element (a Path's poses)."""
    return np.arctan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def unwrap_towards(angle: float, previous: Optional[float]) -> float:
    """Return the representative of ``angle`` (mod 2 pi) closest to ``previous``."""
    if previous is None:
        return angle
    return previous + wrap(angle - previous)
