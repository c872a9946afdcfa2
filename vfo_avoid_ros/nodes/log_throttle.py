"""Log each reason at most once per period, on its own: a steady fault is one line per period.

rclpy's ``throttle_duration_sec`` throttles a call site: two reasons that alternate at
one call site, or one reason said from two, get through at every change. Here each
reason (any hashable key: a StopReason, an episode, a topic) has its own period; a
line let through after others were held back says how many.
"""

from __future__ import annotations

import re
import time
from typing import Any, Callable, Dict, Hashable, Optional

#: the period of a reason's lines in the controller's log [s]
LOG_PERIOD = 5.0
#: a number inside a text (a norm, an index, an age): not part of the reason
NUMBER = re.compile(r'[-+]?\d+(\.\d*)?([eE][-+]?\d+)?')


def reason_of(text: str) -> str:
    """Return the reason of a message text: the text with its numbers left out.

    'orientation quaternion is not unit (norm 1.2)' and '... (norm 1.3)' are one reason.
    """
    return NUMBER.sub('#', text)


class ReasonThrottle:
    """Let a reason through once per ``period``; count what is held back."""

    def __init__(self, period: float = LOG_PERIOD,
                 now: Callable[[], float] = time.monotonic) -> None:
        """``now``: the clock [s] (steady by default; a test passes its own)."""
        self.period = period
        self._now = now
        self._last: Dict[Hashable, float] = {}
        self._held: Dict[Hashable, int] = {}

    def admit(self, reason: Hashable) -> Optional[int]:
        """Return how many lines of ``reason`` were held back since its last (None: hold)."""
        now = self._now()
        last = self._last.get(reason)
        if last is not None and now - last < self.period:
            self._held[reason] = self._held.get(reason, 0) + 1
            return None
        self._last[reason] = now
        return self._held.pop(reason, 0)


def held_note(held: int) -> str:
    """Return what a line adds about the lines held back before it ('' for none)."""
    return f' ({held} more since the last such line)' if held else ''


class ThrottledLog:
    """An rclpy logger whose lines are throttled per reason (ReasonThrottle)."""

    def __init__(self, logger: Any, throttle: Optional[ReasonThrottle] = None) -> None:
        self._logger = logger
        self.throttle = throttle or ReasonThrottle()

    def warning(self, reason: Hashable, text: str) -> bool:
        """Log ``text`` as a warning unless ``reason`` was logged within the period."""
        held = self.throttle.admit(reason)
        if held is not None:
            self._logger.warning(text + held_note(held))
        return held is not None

    def error(self, reason: Hashable, text: str) -> bool:
        """Log ``text`` as an error unless ``reason`` was logged within the period."""
        held = self.throttle.admit(reason)
        if held is not None:
            self._logger.error(text + held_note(held))
        return held is not None
