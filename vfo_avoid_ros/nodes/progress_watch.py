"""The progress monitor in the controller node: its status, its log lines and its stop.

``ProgressWatch`` feeds ``control.progress.ProgressMonitor`` with each step the law ran on
a fresh pose (the measured pose and the reference as held, from the state row), and

- keeps the verdict for the ``<node>: progress`` status on /diagnostics (``values``;
  ``nodes.controller_status.progress_status`` builds it): OK, WARN, then ERROR with the
  reason (no progress towards the reference, turning in place);
- logs each change of verdict once (a warning, an error, and the return to progress);
- with ``stop_when_stuck``, replaces the command by exact zeros (StopReason.STUCK) while
  the verdict is ERROR, until a new reference arrives (a new mission resets the monitor).

A verdict that cannot change the command (no ``stop_when_stuck``) is reached after the
command is sent (``before_command``, ``after_command``): the command waits for no monitor.
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Tuple

from vfo_avoid_ros.config.nodes import ControllerNodeParams
from vfo_avoid_ros.control.controller import ControlOutput, zero_output
from vfo_avoid_ros.control.progress import (
    ProgressLevel,
    ProgressMonitor,
    ProgressParams,
    ProgressStatus,
    StuckReason,
)
from vfo_avoid_ros.control.state_row import FIELD_INDEX
from vfo_avoid_ros.control.stop_reason import StopReason

_T, _X, _Y, _THETA = (FIELD_INDEX[k] for k in ('t', 'x', 'y', 'theta'))
_XD, _YD = FIELD_INDEX['xd_held'], FIELD_INDEX['yd_held']


def progress_params(p: ControllerNodeParams) -> ProgressParams:
    """Return the monitor's thresholds from the node's parameters."""
    return ProgressParams(progress_distance=p.progress_distance,
                          progress_timeout=p.progress_timeout,
                          tracking_tolerance=p.progress_tracking_tolerance,
                          max_turn_in_place=p.max_turn_in_place)


class ProgressWatch:
    """Runs the progress monitor on the node's steps; reports, logs and stops."""

    def __init__(self, logger: Any) -> None:
        """``logger``: an rclpy logger (``node.get_logger()``)."""
        self._logger = logger
        self._monitor: Optional[ProgressMonitor] = None
        self._reference: Any = None
        self._node_params: Optional[ControllerNodeParams] = None   # the monitor's, as given
        self._verdict: Tuple[ProgressLevel, StuckReason] = (ProgressLevel.OK,
                                                            StuckReason.NONE)
        self.status: Optional[ProgressStatus] = None

    @staticmethod
    def may_stop(p: ControllerNodeParams) -> bool:
        """Tell whether the verdict can change a command (``stop_when_stuck``, monitor on)."""
        return p.progress_monitor and p.stop_when_stuck

    def before_command(self, out: ControlOutput, reference: Any,
                       p: ControllerNodeParams) -> ControlOutput:
        """Return the command to send for a step's ``out``: ``watch`` it if it may stop.

        A verdict that cannot change the command waits for ``after_command``.
        """
        return self.watch(out, reference, p) if self.may_stop(p) else out

    def after_command(self, out: ControlOutput, reference: Any,
                      p: ControllerNodeParams) -> None:
        """``watch`` a step whose command was sent, unless ``before_command`` did."""
        if not self.may_stop(p):
            self.watch(out, reference, p)

    def watch(self, out: ControlOutput, reference: Any,
              p: ControllerNodeParams) -> ControlOutput:
        """Take a step's output; return it, or zeros when stuck and ``stop_when_stuck``.

        ``reference``: the reference in force (another object: a new mission).
        """
        if not p.progress_monitor:
            self._monitor, self.status = None, None
            return out
        if self._monitor is None or p is not self._node_params:   # a parameter set changed
            params = progress_params(p)
            if self._monitor is None or self._monitor.params != params:
                self._monitor = ProgressMonitor(params)
            self._node_params = p
        if reference is not self._reference:
            self._reference = reference
            self._monitor.reset()
        row = out.row
        if row[_XD] == row[_XD] and row[_YD] == row[_YD]:   # a held reference (not NaN)
            self.status = self._monitor.update(row[_T], row[_X], row[_Y], row[_THETA],
                                               row[_XD], row[_YD])
            self._log(self.status)
        if (p.stop_when_stuck and self.status is not None
                and self.status.level is ProgressLevel.ERROR):
            return zero_output(row[_T], (row[_X], row[_Y], row[_THETA]), StopReason.STUCK,
                               self.status.reason.value)
        return out

    def values(self) -> Dict[str, Any]:
        """Return the verdict as the diagnostics report it ({}: the monitor is off)."""
        s = self.status
        if self._monitor is None:
            return {}
        if s is None:
            return {'progress_level': ProgressLevel.OK, 'progress_message': 'no step yet',
                    'progress_reason': StuckReason.NONE.value, 'stalled_s': 0.0,
                    'turned_rad': 0.0}
        return {'progress_level': s.level, 'progress_message': s.message,
                'progress_reason': s.reason.value, 'stalled_s': s.stalled_for,
                'turned_rad': s.turned}

    def _log(self, status: ProgressStatus) -> None:
        verdict = (status.level, status.reason)
        if verdict == self._verdict:
            return
        self._verdict = verdict
        if status.level is ProgressLevel.ERROR:
            self._logger.error(f'progress: {status.message}')
        elif status.level is ProgressLevel.WARN:
            self._logger.warning(f'progress: {status.message}')
        else:
            self._logger.info('progress: making progress again')
