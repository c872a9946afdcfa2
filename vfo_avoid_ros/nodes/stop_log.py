"""The controller's log of stops: one line when the robot stops (and why), one when it runs.

A zero command repeats at every step while its cause lasts; the log says it once per
episode, at the level of the reason's severity (control.stop_reason): an error inside
Delta or for a failed or non-finite step, the goal as information, a warning else.
Each episode is also throttled on its own (nodes.log_throttle): two causes that take
turns (a refused pose and the stale-pose watchdog) are a line each per period, not one
per change; the next line says how many starts were held back.
"""

from __future__ import annotations

from typing import Any, Optional, Tuple

from vfo_avoid_ros.control.controller import ControlOutput
from vfo_avoid_ros.control.stop_reason import Severity, StopReason
from vfo_avoid_ros.nodes.log_throttle import held_note, ReasonThrottle

#: what was logged last: (reason, detail); NOT_STARTED makes the first step log
_Episode = Optional[Tuple[Optional[StopReason], str]]
NOT_STARTED: _Episode = None


class StopLog:
    """Log the start of each stop episode and the return to control, once each."""

    def __init__(self, logger: Any, throttle: Optional[ReasonThrottle] = None) -> None:
        """``logger``: an rclpy logger (``node.get_logger()``); ``throttle``: per episode."""
        self._logger = logger
        self._throttle = throttle or ReasonThrottle()
        self._episode: _Episode = NOT_STARTED

    def report(self, out: ControlOutput, detail: str = '') -> None:
        """Log ``out``'s stop if it starts an episode; ``detail``: the node's explanation."""
        episode = (out.reason, out.detail)
        if episode == self._episode:
            return
        self._episode = episode
        held = self._throttle.admit(episode)
        if held is None:
            return
        note = held_note(held)
        if out.reason is None:
            self._logger.info('control running' + note)
            return
        severity = out.reason.severity
        if severity is Severity.OK:
            self._logger.info(out.reason_text + note)
            return
        text = f'zero command: {out.reason_text}' + (f': {detail}' if detail else '') + note
        if severity is Severity.ERROR:
            self._logger.error(text)
        else:
            self._logger.warning(text)
