"""nodes.controller_diagnostics: the values the controller reports, on /diagnostics."""

from __future__ import annotations

from collections import Counter
import math
from types import SimpleNamespace

from diagnostic_msgs.msg import DiagnosticArray
import pytest
from rclpy.clock import Clock, ClockType
from rclpy.logging import get_logger
from vfo_avoid_ros.conversion.messages import pose_msg
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.activity import Activity, ActivityLog
from vfo_avoid_ros.nodes.controller_diagnostics import (
    ControllerDiagnostics,
    refused_counts,
    status_values,
)
from vfo_avoid_ros.nodes.in_force_times import InForceTimes
from vfo_avoid_ros.nodes.loop_stats import LoopStatistics
from vfo_avoid_ros.nodes.pose_intake import POSE_TOPICS, PoseIntake
from vfo_avoid_ros.nodes.progress_watch import ProgressWatch

SEC = 10**9


def _timing() -> InForceTimes:
    timing = InForceTimes(get_logger('test_controller_diagnostics'))
    timing.seconds['reference'] = 0.25
    timing.stages['reference'] = {'parsed': 0.2, 'swap': 0.05}
    return timing


def _sources(pose_refused: int = 0) -> dict:
    intake = PoseIntake(POSE_TOPICS['pose'][2])
    intake.take(pose_msg(2 * SEC, 0.0, 0.0, 0.0, 'map'), 1.0, '', '')
    intake.refused = pose_refused
    inputs = SimpleNamespace(reference=SimpleNamespace(duration=12.5),
                             refused=Counter({'obstacles': 2}), scene_issues=['one'],
                             timing=_timing())
    return {'outputs': SimpleNamespace(last=None, guard_interventions=1), 'inputs': inputs,
            'intake': intake, 'stats': LoopStatistics(),
            'controller': SimpleNamespace(obstacles=[1, 2, 3]),
            'progress': ProgressWatch(None), 'spacing': SimpleNamespace(deferred=4)}


def test_refused_counts_names_the_pose_only_when_one_was_refused():
    sources = _sources()
    assert refused_counts(sources['inputs'], sources['intake']) == {'obstacles': 2}
    sources = _sources(pose_refused=3)
    assert refused_counts(sources['inputs'], sources['intake']) == {'obstacles': 2,
                                                                    'pose': 3}


def test_status_values_gather_each_collaborators_values():
    values = status_values(2.5, 0.2, 1.0, **_sources(pose_refused=3))
    assert values['state'] == 'waiting' and values['stop_reason'] == ''
    assert values['pose_age_s'] == pytest.approx(0.5)
    assert values['pose_timeout_s'] == 0.2 and values['obstacles'] == 3
    assert values['reference_s'] == 12.5
    assert values['refused'] == {'obstacles': 2, 'pose': 3}
    assert values['guard_interventions'] == 1 and values['scene_issues'] == 1
    assert values['commands_deferred'] == 4
    assert values['reference_in_force_s'] == 0.25
    assert math.isnan(values['obstacles_in_force_s'])
    assert values['reference_in_force_stages'] == 'parsed 200.0 ms, swap 50.0 ms'
    assert values['obstacles_in_force_stages'] == ''
    assert 'progress_level' not in values   # the monitor is off
    assert values['pose_rate_hz'] == 0.0 and values['dropped_poses_minute'] == 0   # stats


def test_the_statuses_are_published_on_diagnostics_as_an_activity(h):
    arrays = h.collect(DiagnosticArray, '/diagnostics', qos.RELIABLE)
    activity = ActivityLog()
    sources = _sources()
    ControllerDiagnostics(h.node, 0.05, Clock(clock_type=ClockType.STEADY_TIME), activity,
                          lambda: status_values(2.5, 0.2, 1.0, **sources), 'pose',
                          lambda: [])
    h.spin_until(lambda: arrays, what='a DiagnosticArray')
    name = h.node.get_fully_qualified_name()
    names = [s.name for s in arrays[0].status]
    assert f'{name}: control' in names and f'{name}: pose' in names
    assert Activity.DIAGNOSTICS in activity.spent()
