"""Wheel level: eq. (37) and the curvature-preserving scaling of eq. (38-39)."""

from __future__ import annotations

from typing import Tuple


def unicycle_to_wheels(u1: float, u2: float, wheel_radius: float,
                       wheel_base: float) -> Tuple[float, float]:
    """omega_R, omega_L of eq. (37) from the angular u1 and longitudinal u2 controls."""
    half = 0.5 * wheel_base * u1
    return (u2 + half) / wheel_radius, (u2 - half) / wheel_radius


def wheels_to_unicycle(omega_R: float, omega_L: float, wheel_radius: float,
                       wheel_base: float) -> Tuple[float, float]:
    """Inverse of eq. (37): (u1, u2) from the right and left wheel speeds."""
    return (wheel_radius * (omega_R - omega_L) / wheel_base,
            0.5 * wheel_radius * (omega_R + omega_L))


def scale_wheels(omega_R: float, omega_L: float,
                 omega_max: float) -> Tuple[float, float, float]:
    """Scaled wheel speeds omega / s and s = max(1, |omega_R|/wmax, |omega_L|/wmax).

    Eq. (38-39): dividing both wheels by the same s >= 1 keeps the direction of the
    wheel-speed vector and so the curvature u1 / u2 of the commanded motion.
    """
    a_R, a_L = abs(omega_R), abs(omega_L)
    if a_R <= omega_max and a_L <= omega_max:
        return omega_R, omega_L, 1.0   # both ratios <= 1 (NaN fails the test): s = 1
    # s = max(1.0, a_R / omega_max, a_L / omega_max) by max's comparisons in max's order
    # (a NaN ratio never wins), without its call (~0.1 us, more than the divisions)
    s = a_R / omega_max
    s = s if s > 1.0 else 1.0
    ratio = a_L / omega_max
    s = ratio if ratio > s else s
    if s == 1.0:
        return omega_R, omega_L, s
    # omega / s can land one ulp above omega_max: clamp the rounding away
    return clamp(omega_R / s, omega_max), clamp(omega_L / s, omega_max), s


def clamp(value: float, limit: float) -> float:
    """min(max(value, -limit), limit) for limit >= 0, by comparisons (NaN stays NaN).

    The same two comparisons as the builtins make, without their calls (~0.2 us each
    on the control step's path).
    """
    return -limit if value < -limit else (limit if value > limit else value)
