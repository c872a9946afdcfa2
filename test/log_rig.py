"""A recording logger and stop outputs, for the tests of what the nodes log."""

from __future__ import annotations

from typing import List, Tuple

from vfo_avoid_ros.control.controller import ControlOutput, zero_output
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from vfo_avoid_ros.control.stop_reason import StopReason


class Logger:
    """Records (level, text) as an rclpy logger would log them."""

    def __init__(self) -> None:
        self.lines: List[Tuple[str, str]] = []

    def info(self, text: str) -> None:
        self.lines.append(('info', text))

    def warning(self, text: str) -> None:
        self.lines.append(('warning', text))

    def error(self, text: str) -> None:
        self.lines.append(('error', text))


#: a command of a running law
RUNNING = ControlOutput(1.0, 1.0, (0.0,) * len(STATE_FIELDS))


def stop(reason: StopReason, detail: str = '') -> ControlOutput:
    """Return the zero output of a stop for ``reason``."""
    return zero_output(0.0, (0.0, 0.0, 0.0), reason, detail)
