"""nodes.controller_status: the controller's state and its /diagnostics statuses."""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticStatus
import pytest
from vfo_avoid_ros.control.controller import ControlOutput, zero_output
from vfo_avoid_ros.control.scene import SceneIssue
from vfo_avoid_ros.control.state_row import FIELD_INDEX, STATE_FIELDS
from vfo_avoid_ros.control.stop_reason import Severity, StopReason
from vfo_avoid_ros.nodes.controller_status import (
    control_level,
    controller_statuses,
    flags,
    severity_of,
    state_name,
)

NAME = '/ns/vfo_controller'


def running(**flags: float) -> ControlOutput:
    row = [0.0] * len(STATE_FIELDS)
    for field, value in flags.items():
        row[FIELD_INDEX[field]] = value
    return ControlOutput(1.0, 1.0, tuple(row))


def status(**changes) -> dict:
    values = {'state': 'tracking', 'stop_reason': '', 'severity': Severity.OK,
              'in_gamma': False, 'frozen': False, 'saddle_escape': False,
              'pose_age_s': 0.01, 'pose_rate_hz': 45.0,
              'control_rate_hz': 45.0, 'largest_gap_s': 0.023, 'pose_timeout_s': 0.067,
              'obstacles': 3, 'reference_s': 20.0, 'refused': {}, 'guard_interventions': 0,
              'scene_issues': 0, 'largest_gap_minute_s': 0.031, 'dropped_poses_minute': 9,
              'commands_deferred': 1, 'reference_in_force_s': 0.012,
              'obstacles_in_force_s': 0.008}
    values.update(changes)
    return values


def by_concern(statuses) -> dict:
    return {s.name.split(': ')[-1]: s for s in statuses}


def values(s: DiagnosticStatus) -> dict:
    return {kv.key: kv.value for kv in s.values}


@pytest.mark.parametrize('out, name', [
    (None, 'waiting'),
    (zero_output(0.0, (0.0, 0.0, 0.0), StopReason.STALE_POSE), 'stopped'),
    (zero_output(0.0, (0.0, 0.0, 0.0), StopReason.GOAL_REACHED), 'stopped'),
    (running(), 'tracking'),
    (running(in_gamma=1.0), 'in Gamma'),
    (running(in_gamma=1.0, frozen=1.0), 'frozen'),
    (running(in_gamma=1.0, frozen=1.0, saddle=1.0), 'saddle escape'),   # the most specific
])
def test_state_names_the_last_step(out, name):
    assert state_name(out) == name


def test_flags_read_the_rows_flags_by_their_diagnostics_keys():
    assert flags(None) == {'in_gamma': False, 'frozen': False, 'saddle_escape': False}
    assert flags(running(saddle=1.0, in_gamma=1.0)) == {
        'in_gamma': True, 'frozen': False, 'saddle_escape': True}


def stop(reason: StopReason, detail: str = '') -> ControlOutput:
    return zero_output(0.0, (0.0, 0.0, 0.0), reason, detail)


@pytest.mark.parametrize('out, guard, level', [
    (running(), 0, 'ok'),
    (running(in_gamma=1.0, frozen=1.0), 0, 'ok'),
    (running(), 1, 'warn'),          # the last guard had to change a command
    (None, 0, 'warn'),               # waiting
    (stop(StopReason.STALE_POSE), 0, 'warn'),
    (stop(StopReason.NO_OBSTACLES), 0, 'warn'),
    (stop(StopReason.GOAL_REACHED), 0, 'ok'),     # resting at the goal is no fault
    (stop(StopReason.GOAL_REACHED), 2, 'warn'),
    (stop(StopReason.IN_DELTA), 0, 'error'),
    (stop(StopReason.STEP_FAILED, 'x'), 0, 'error'),
    (stop(StopReason.NON_FINITE_CONTROL), 1, 'error'),
])
def test_control_level_is_the_stops_severity_raised_by_waiting_or_the_guard(out, guard, level):
    assert control_level(state_name(out), severity_of(out), guard) == level


def test_every_stop_reason_has_a_text_and_a_severity():
    texts = [reason.text for reason in StopReason]
    assert len(set(texts)) == len(texts) and all(texts)
    assert all(isinstance(reason.severity, Severity) for reason in StopReason)
    assert {r for r in StopReason if r.severity is Severity.ERROR} == {
        StopReason.IN_DELTA, StopReason.NON_FINITE_POSE, StopReason.NON_FINITE_CONTROL,
        StopReason.STEP_FAILED, StopReason.STUCK}
    failed = stop(StopReason.STEP_FAILED, 'division by zero')
    assert failed.reason_text == 'control step failed: division by zero'
    assert stop(StopReason.STALE_POSE).reason_text == 'stale pose'
    assert running().reason_text == ''
    assert stop(StopReason.IN_DELTA).row[FIELD_INDEX['in_delta']] == 1.0
    assert stop(StopReason.STALE_POSE).row[FIELD_INDEX['in_delta']] == 0.0


def test_four_statuses_with_their_values_and_levels():
    issue = SceneIssue('warning', 'margin', 'small margin')
    statuses = controller_statuses(NAME, status(refused={'pose': 2}), 'odom', [issue])
    assert [s.name for s in statuses] == [f'{NAME}: {k}'
                                          for k in ('control', 'pose', 'loop', 'inputs')]
    assert all(s.hardware_id == NAME for s in statuses)
    got = by_concern(statuses)
    assert got['control'].level == DiagnosticStatus.OK
    assert got['control'].message == 'tracking'
    assert got['pose'].level == DiagnosticStatus.OK
    assert got['pose'].message.startswith('odom: 45.0 Hz')
    loop = values(got['loop'])
    assert loop['largest_gap_s'] == '0.023' and loop['largest_gap_minute_s'] == '0.031'
    assert loop['dropped_poses_minute'] == '9' and loop['commands_deferred'] == '1'
    assert got['inputs'].level == DiagnosticStatus.WARN     # a scene issue stands
    inputs = values(got['inputs'])
    assert inputs['obstacles'] == '3' and inputs['refused_pose'] == '2'
    assert inputs['reference_in_force_s'] == '0.012'
    assert inputs['obstacles_in_force_s'] == '0.008'
    assert inputs['scene_issues'] == str(issue)
    clean = by_concern(controller_statuses(NAME, status(), 'pose', []))['inputs']
    assert clean.level == DiagnosticStatus.OK and values(clean)['scene_issues'] == 'none'


@pytest.mark.parametrize('age', [0.5, math.nan])
def test_a_stale_or_missing_pose_warns(age):
    pose = by_concern(controller_statuses(NAME, status(pose_age_s=age), 'pose', []))['pose']
    assert pose.level == DiagnosticStatus.WARN


def test_a_stop_reason_is_part_of_the_control_message():
    control = by_concern(controller_statuses(
        NAME, status(state='stopped', stop_reason=StopReason.IN_DELTA.text,
                     severity=Severity.ERROR), 'pose', []))['control']
    assert control.level == DiagnosticStatus.ERROR
    assert control.message == f'stopped: {StopReason.IN_DELTA.text}'
