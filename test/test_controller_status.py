"""nodes.controller_status: the controller's state and its /diagnostics statuses."""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticStatus
import pytest
from vfo_avoid_ros.control.controller import ControlOutput, zero_output
from vfo_avoid_ros.control.scene import SceneIssue
from vfo_avoid_ros.control.state_row import FIELD_INDEX, STATE_FIELDS
from vfo_avoid_ros.nodes.controller_status import (
    control_level,
    controller_statuses,
    flags,
    state_name,
)

NAME = '/ns/vfo_controller'


def running(**flags: float) -> ControlOutput:
    row = [0.0] * len(STATE_FIELDS)
    for field, value in flags.items():
        row[FIELD_INDEX[field]] = value
    return ControlOutput(1.0, 1.0, tuple(row))


def status(**changes) -> dict:
    values = {'state': 'tracking', 'stop_reason': '', 'in_gamma': False, 'frozen': False,
              'saddle_escape': False, 'pose_age_s': 0.01, 'pose_rate_hz': 45.0,
              'control_rate_hz': 45.0, 'largest_gap_s': 0.023, 'pose_timeout_s': 0.067,
              'obstacles': 3, 'reference_s': 20.0, 'refused': {}, 'guard_interventions': 0,
              'scene_issues': 0}
    values.update(changes)
    return values


def by_concern(statuses) -> dict:
    return {s.name.split(': ')[-1]: s for s in statuses}


def values(s: DiagnosticStatus) -> dict:
    return {kv.key: kv.value for kv in s.values}


@pytest.mark.parametrize('out, name', [
    (None, 'waiting'),
    (zero_output(0.0, (0.0, 0.0, 0.0), 'stale pose'), 'stopped'),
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


@pytest.mark.parametrize('state, reason, guard, level', [
    ('tracking', '', 0, 'ok'),
    ('frozen', '', 0, 'ok'),
    ('tracking', '', 1, 'warn'),          # the last guard had to change a command
    ('waiting', '', 0, 'warn'),
    ('stopped', 'stale pose', 0, 'warn'),
    ('stopped', 'inside Delta of obstacle 2', 0, 'error'),
    ('stopped', 'control step failed: x', 0, 'error'),
    ('stopped', 'non-finite command', 0, 'error'),
])
def test_control_level(state, reason, guard, level):
    assert control_level(state, reason, guard) == level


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
    assert values(got['loop'])['largest_gap_s'] == '0.023'
    assert got['inputs'].level == DiagnosticStatus.WARN     # a scene issue stands
    inputs = values(got['inputs'])
    assert inputs['obstacles'] == '3' and inputs['refused_pose'] == '2'
    assert inputs['scene_issues'] == str(issue)
    clean = by_concern(controller_statuses(NAME, status(), 'pose', []))['inputs']
    assert clean.level == DiagnosticStatus.OK and values(clean)['scene_issues'] == 'none'


@pytest.mark.parametrize('age', [0.5, math.nan])
def test_a_stale_or_missing_pose_warns(age):
    pose = by_concern(controller_statuses(NAME, status(pose_age_s=age), 'pose', []))['pose']
    assert pose.level == DiagnosticStatus.WARN


def test_a_stop_reason_is_part_of_the_control_message():
    control = by_concern(controller_statuses(
        NAME, status(state='stopped', stop_reason='inside Delta'), 'pose', []))['control']
    assert control.level == DiagnosticStatus.ERROR
    assert control.message == 'stopped: inside Delta'
