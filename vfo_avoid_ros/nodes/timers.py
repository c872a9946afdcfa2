"""Small helpers for rclpy timers: periods in ns and one-shot timers."""

from __future__ import annotations

from rclpy.timer import Timer


def period_ns(seconds: float) -> int:
    """Return a timer period of ``seconds`` in ns (at least 1)."""
    return max(1, int(round(seconds * 1e9)))


def arm_once(timer: Timer, seconds: float) -> None:
    """Make a one-shot timer (its callback cancels it) fire ``seconds`` from now."""
    timer.timer_period_ns = period_ns(seconds)
    timer.reset()
