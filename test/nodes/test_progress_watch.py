"""nodes.progress_watch: when the verdict is reached, before or after the command is sent."""

from __future__ import annotations

import dataclasses
import math

from vfo_avoid_ros.config.nodes import ControllerNodeParams
from vfo_avoid_ros.control.controller import ControlOutput
from vfo_avoid_ros.control.progress import ProgressLevel
from vfo_avoid_ros.control.state_row import FIELD_INDEX, STATE_FIELDS
from vfo_avoid_ros.control.stop_reason import StopReason
from vfo_avoid_ros.nodes.progress_watch import ProgressWatch

REFERENCE = object()   # one mission throughout


class Logger:
    """Records what the watch logs."""

    def __init__(self) -> None:
        self.lines = []

    def info(self, text: str) -> None:
        self.lines.append(text)

    warning = error = info


def held_still(t: float) -> ControlOutput:
    """Return a step at time ``t`` of a robot at the origin, its held reference 1 m away."""
    row = [math.nan] * len(STATE_FIELDS)
    for name, value in (('t', t), ('x', 0.0), ('y', 0.0), ('theta', 0.0), ('xd_held', 1.0),
                        ('yd_held', 0.0)):
        row[FIELD_INDEX[name]] = value
    return ControlOutput(1.0, 1.0, tuple(row))


def params(stop_when_stuck: bool) -> ControllerNodeParams:
    return dataclasses.replace(ControllerNodeParams(), progress_timeout=1.0,
                               stop_when_stuck=stop_when_stuck)


def stuck(watch: ProgressWatch, p: ControllerNodeParams) -> ControlOutput:
    """Feed steps of a robot held still until past the progress timeout; return the last sent."""
    sent = None
    for k in range(40):
        out = held_still(0.1 * k)
        sent = watch.before_command(out, REFERENCE, p)
        watch.after_command(out, REFERENCE, p)
    return sent


def test_without_stop_when_stuck_the_verdict_comes_after_the_command():
    watch, p = ProgressWatch(Logger()), params(stop_when_stuck=False)
    out = held_still(0.0)
    assert watch.before_command(out, REFERENCE, p) is out and watch.status is None
    watch.after_command(out, REFERENCE, p)
    assert watch.status is not None   # watched once the command is out
    sent = stuck(watch, p)
    assert watch.status.level is ProgressLevel.ERROR and sent.reason is None


def test_with_stop_when_stuck_the_verdict_stops_the_command_it_was_reached_on():
    watch, p = ProgressWatch(Logger()), params(stop_when_stuck=True)
    out = held_still(0.0)
    watch.before_command(out, REFERENCE, p)
    status = watch.status
    watch.after_command(out, REFERENCE, p)   # watched once, before the command
    assert status is not None and watch.status is status
    sent = stuck(watch, p)
    assert watch.status.level is ProgressLevel.ERROR
    assert sent.reason is StopReason.STUCK and (sent.omega_R, sent.omega_L) == (0.0, 0.0)


def test_with_the_monitor_off_there_is_no_status_whichever_the_order():
    watch = ProgressWatch(Logger())
    p = dataclasses.replace(params(stop_when_stuck=True), progress_monitor=False)
    out = held_still(0.0)
    assert watch.before_command(out, REFERENCE, p) is out
    watch.after_command(out, REFERENCE, p)
    assert watch.status is None and watch.values() == {}
