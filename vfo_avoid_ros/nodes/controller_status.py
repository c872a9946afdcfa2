"""What the controller node reports on /diagnostics: its state and four statuses.

The node gathers its values (``ControllerNode.status``); this module names the state of
the last step and turns the values into diagnostic_msgs/DiagnosticStatus entries, one per
concern, each with its level:

``<node>: control``  the state (waiting, stopped, tracking, in Gamma, frozen, saddle
                     escape); stopped: the stop reason's severity (control.stop_reason:
                     error inside Delta or for a failed or non-finite step, ok at the
                     goal, warn else); warn when waiting or when the last guard ever had
                     to change a command
``<node>: pose``     rate and age of the pose; warn once it is older than the pose timeout
``<node>: loop``     rate of commands from fresh poses and the largest gap between two;
                     over the last minute the largest gap and the stale poses dropped;
                     the steps put off by the command spacing
``<node>: inputs``   obstacles and reference in force, the scene checks' findings and the
                     refused messages per topic; the time from arrival to in force of
                     the last of each; warn while a scene issue stands
``<node>: progress`` the progress monitor's verdict (nodes.progress_watch): ok, warn,
                     then error with the reason; absent while the monitor is off
"""

from __future__ import annotations

import math
from typing import Any, Dict, List, Mapping, Optional, Sequence

from diagnostic_msgs.msg import DiagnosticStatus
from vfo_avoid_ros.control.controller import ControlOutput
from vfo_avoid_ros.control.progress import ProgressLevel
from vfo_avoid_ros.control.scene import SceneIssue
from vfo_avoid_ros.control.state_row import FIELD_INDEX
from vfo_avoid_ros.control.stop_reason import Severity
from vfo_avoid_ros.conversion.messages import diagnostic_status

#: the level of diagnostic_status for each severity of the control layer
LEVELS = {Severity.OK: 'ok', Severity.WARN: 'warn', Severity.ERROR: 'error'}

#: the level of diagnostic_status for each level of the progress monitor
PROGRESS_LEVELS = {ProgressLevel.OK: 'ok', ProgressLevel.WARN: 'warn',
                   ProgressLevel.ERROR: 'error'}

#: the state row's flags the control status reports: key there -> state_row field
FLAGS = {'in_gamma': 'in_gamma', 'frozen': 'frozen', 'saddle_escape': 'saddle'}
#: the state each flag names, the most specific first
FLAG_STATES = (('saddle_escape', 'saddle escape'), ('frozen', 'frozen'),
               ('in_gamma', 'in Gamma'))


def flags(out: Optional[ControlOutput]) -> Dict[str, bool]:
    """Return the FLAGS of the last step's row (all False: no step yet)."""
    row = None if out is None else out.row
    return {key: row is not None and row[FIELD_INDEX[field]] == 1.0
            for key, field in FLAGS.items()}


def state_name(out: Optional[ControlOutput]) -> str:
    """Name the state the last step left the robot in (None: no step yet)."""
    if out is None:
        return 'waiting'
    if out.reason is not None:
        return 'stopped'
    raised = flags(out)
    return next((name for key, name in FLAG_STATES if raised[key]), 'tracking')


def severity_of(out: Optional[ControlOutput]) -> Severity:
    """Return the severity of the last step's stop (OK: running, or no step yet)."""
    return Severity.OK if out is None or out.reason is None else out.reason.severity


def control_level(state: str, severity: Severity, guard_interventions: int) -> str:
    """Return the level of the control status: 'ok', 'warn' or 'error'.

    ``severity``: of the last step's stop (severity_of).
    """
    if state == 'waiting' or guard_interventions:
        severity = max(severity, Severity.WARN)
    return LEVELS[severity]


def controller_statuses(name: str, status: Mapping[str, Any], pose_topic: str,
                        scene_issues: Sequence[SceneIssue]) -> List[DiagnosticStatus]:
    """Return the control, pose, loop and inputs statuses of the node ``name``.

    ``status``: the values of ``ControllerNode.status`` (``stop_reason``: the written
    form of the last stop, ``severity``: its Severity).
    """
    s = status
    state, reason = s['state'], s['stop_reason']
    control = diagnostic_status(
        f'{name}: control', name, control_level(state, s['severity'], s['guard_interventions']),
        state + (f': {reason}' if reason else ''),
        {k: s[k] for k in ('state', 'stop_reason', 'in_gamma', 'frozen', 'saddle_escape',
                           'guard_interventions')})
    age = s['pose_age_s']
    fresh_pose = not math.isnan(age) and age <= s['pose_timeout_s']
    pose = diagnostic_status(
        f'{name}: pose', name, 'ok' if fresh_pose else 'warn',
        f'{pose_topic}: {s["pose_rate_hz"]:.1f} Hz, age {age:.3f} s',
        {k: s[k] for k in ('pose_age_s', 'pose_rate_hz', 'pose_timeout_s')})
    loop = diagnostic_status(
        f'{name}: loop', name, 'ok', f'{s["control_rate_hz"]:.1f} Hz of commands from fresh '
        'poses', {k: s[k] for k in ('control_rate_hz', 'largest_gap_s', 'largest_gap_minute_s',
                                    'dropped_poses_minute', 'commands_deferred')})
    inputs = diagnostic_status(
        f'{name}: inputs', name, 'warn' if scene_issues else 'ok',
        f'{s["obstacles"]} obstacles, reference {s["reference_s"]:.1f} s, '
        f'{len(scene_issues)} scene issue(s)',
        {'obstacles': s['obstacles'], 'reference_s': s['reference_s'],
         'reference_in_force_s': s['reference_in_force_s'],
         'obstacles_in_force_s': s['obstacles_in_force_s'],
         **{f'{kind}_in_force_stages': s.get(f'{kind}_in_force_stages', '')
            for kind in ('reference', 'obstacles')},
         'scene_issues': '; '.join(str(i) for i in scene_issues) or 'none',
         **{f'refused_{k}': v for k, v in s['refused'].items()}})
    progress = progress_status(name, s)
    return [control, pose, loop, inputs] + ([] if progress is None else [progress])


def progress_status(name: str, status: Mapping[str, Any]) -> Optional[DiagnosticStatus]:
    """Return the ``<node>: progress`` status (None while the monitor is off)."""
    if 'progress_level' not in status:
        return None
    return diagnostic_status(
        f'{name}: progress', name, PROGRESS_LEVELS[status['progress_level']],
        status['progress_message'],
        {k: status[k] for k in ('progress_reason', 'stalled_s', 'turned_rad')})
