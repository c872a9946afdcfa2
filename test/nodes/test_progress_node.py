"""The progress monitor in the controller node, on a constructed deadlock (issue 23 item 4).

The robot is held where it is (the test is the plant and never moves it) while its
reference waits 1 m away: no progress. Time is simulated (/clock and the pose stamps), so
the 10 s of Nav2's progress checker pass in a few hundred steps, not in wall time.
"""

from __future__ import annotations

from controller_rig import Rig, SEC, stopped
from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
from rosgraph_msgs.msg import Clock
from vfo_avoid_ros.control.progress import ProgressLevel, StuckReason
from vfo_avoid_ros.control.references import Line
from vfo_avoid_ros.control.stop_reason import StopReason
from vfo_avoid_ros.conversion.messages import obstacles_msg, reference_path_msg, time_msg
from vfo_avoid_ros.nodes.controller_status import controller_statuses

START = 100 * SEC
#: the reference: 5 cm along x from 1 m ahead of the robot, then at rest there
GOAL = (1.0, 0.0)


def path_from(start, start_ns):
    """Return a Path over 0.5 s at 0.1 m/s from ``start``, time 0 at ``start_ns``."""
    return reference_path_msg(Line(start, 0.0, 0.1, 0.5), start_ns, 0.5, 0.1, 'map')


class Deadlock:
    """A robot that never moves from the origin, a reference 1 m away, simulated time."""

    def __init__(self, h, **params) -> None:
        self.h = h
        self.rig = Rig(h, use_sim_time=True, progress_timeout=2.0, **params)
        self.clock = h.publisher(Clock, '/clock')
        self.t_ns = START
        self._tick()
        self.rig.ref_pub.publish(path_from(GOAL, START))
        self.rig.obs_pub.publish(obstacles_msg(np.zeros((0, 4))))
        h.spin_until(lambda: self.rig.node.ready, what='reference and obstacles')
        self.logged = []
        self.rig.node.progress._logger = self   # record what the watch logs

    # the node's logger, recorded
    def info(self, text, **_):
        self.logged.append(('info', text))

    def warning(self, text, **_):
        self.logged.append(('warning', text))

    def error(self, text, **_):
        self.logged.append(('error', text))

    def _tick(self) -> None:
        self.clock.publish(Clock(clock=time_msg(self.t_ns)))
        self.h.spin_until(lambda: self.rig.now_ns() == self.t_ns, what='sim time')

    def step(self, dt: float = 0.1):
        """Advance the clock by dt, send the pose at the origin; return (command, row)."""
        self.t_ns += int(dt * SEC)
        self._tick()
        return self.rig.step(self.t_ns, 0.0, 0.0, 0.0)

    def progress(self):
        """Return the node's progress status on /diagnostics (name ends with ': progress')."""
        node = self.rig.node
        statuses = controller_statuses('n', node.status(), node.pose_topic, [])
        return next(s for s in statuses if s.name.endswith(': progress'))


def test_deadlock_goes_warn_then_error_once_with_the_reason(h):
    d = Deadlock(h)
    levels = []
    for _ in range(25):   # 2.5 s of simulated time
        cmd, row = d.step()
        levels.append(d.rig.node.progress.status.level)
        assert cmd != (0.0, 0.0) and not stopped(row)   # reporting only: the law drives
    first_warn = levels.index(ProgressLevel.WARN)
    first_error = levels.index(ProgressLevel.ERROR)
    assert 0 < first_warn < first_error
    assert levels[first_error:] == [ProgressLevel.ERROR] * (25 - first_error)
    assert 0.9 <= first_warn * 0.1 <= 1.2 and 1.9 <= first_error * 0.1 <= 2.2
    status = d.progress()
    assert status.level == DiagnosticStatus.ERROR
    assert StuckReason.NO_PROGRESS.value in status.message
    assert [level for level, _ in d.logged] == ['warning', 'error']   # each once
    assert all(StuckReason.NO_PROGRESS.value in text for _, text in d.logged)


def test_stop_when_stuck_sends_zeros_until_a_new_mission(h):
    d = Deadlock(h, stop_when_stuck=True)
    answers = [d.step() for _ in range(25)]
    stops = [stopped(row) for _, row in answers]
    first = stops.index(True)
    assert not any(stops[:first]) and all(stops[first:])
    assert all(cmd == (0.0, 0.0) for cmd, _ in answers[first:])
    assert d.rig.node.outputs.last.reason is StopReason.STUCK
    assert d.rig.node.status()['severity'].name == 'ERROR'
    # a new reference is a new mission: the monitor starts afresh, the law drives again
    d.rig.ref_pub.publish(path_from((0.5, 0.5), d.t_ns))
    old = d.rig.node.inputs.reference
    h.spin_until(lambda: d.rig.node.inputs.reference is not old, what='the new reference')
    cmd, row = d.step()
    assert cmd != (0.0, 0.0) and not stopped(row)


def test_monitor_off_reports_no_progress_status(h):
    d = Deadlock(h, progress_monitor=False)
    for _ in range(25):
        d.step()
    node = d.rig.node
    names = [s.name for s in controller_statuses('n', node.status(), node.pose_topic, [])]
    assert not any(name.endswith(': progress') for name in names)
    assert d.logged == []
