"""The judgement of the robot campaigns (benchmarks.robot) and the turns-in-place measure."""

from __future__ import annotations

import math

from benchmarks.robot import arrived, by_variant, judge
import numpy as np
import pytest
from vfo_avoid_ros.evaluation.metrics import compute_metrics, turns_in_place, worst_progress


def _row(variant='v', mode='jump', final=0.001, held=0.001, turns=0.2, level=0,
         collisions=0, clearance=0.1, stopped=0):
    return {'variant': variant, 'freeze_mode': mode, 'final_error_m': final,
            'final_error_held_m': held, 'turns_in_place': turns, 'progress_level': level,
            'collisions': collisions, 'min_clearance_m': clearance, 'error': '',
            'stopped_steps': stopped, 'samples': 100, 'ends_in_gamma': (final or 0) > 0.25}


def test_turns_in_place_counts_only_turning_on_the_spot():
    t = np.linspace(0.0, 10.0, 1001)
    spin = turns_in_place(t, np.zeros_like(t), np.zeros_like(t), 2.0 * math.pi * t / 5.0)
    assert spin == pytest.approx(2.0)
    arc = turns_in_place(t, np.cos(0.2 * t), np.sin(0.2 * t), 0.2 * t + math.pi / 2)
    assert arc == 0.0   # 0.2 m/s along a circle: moving, not in place
    wrapped = np.angle(np.exp(1j * 2.0 * math.pi * t / 5.0))   # the same spin, wrapped
    assert turns_in_place(t, 0 * t, 0 * t, wrapped) == pytest.approx(2.0)


def test_metrics_report_turns_on_the_true_pose_and_the_progress_level():
    t = np.arange(0.0, 30.0, 0.1)
    z = np.zeros_like(t)
    trace = {'t': t, 'x': z, 'y': z, 'theta': 0.3 * t, 'xd_held': z + 1.0, 'yd_held': z,
             'ex': z + 1.0, 'ey': z}
    true = np.column_stack([t, z, z, 0.1 * t])
    m = compute_metrics(trace, np.zeros((0, 4)), true_pose=true)
    assert m['turns_in_place'] == pytest.approx(0.1 * 29.9 / (2 * math.pi))
    assert m['progress_level'] == 2   # 1 m away for 30 s: no progress, ERROR
    assert worst_progress({'t': t}) is None


def test_arrival_is_judged_against_p_d_or_the_held_reference_in_resume():
    assert arrived(_row(final=0.005))
    assert not arrived(_row(final=0.02))
    assert arrived(_row(mode='resume', final=0.5, held=0.004))   # resume: time-shifted
    assert not arrived(_row(mode='none', final=None))


def test_judge_counts_the_goals():
    rows = [_row(), _row(turns=1.5), _row(final=0.3, level=2), _row(final=0.2, level=1),
            _row(level=2, collisions=3, clearance=-0.01)]
    g = judge(rows)
    assert g['runs'] == 5 and g['collision_runs'] == 1 and g['min_clearance_m'] == -0.01
    assert g['arrived_fraction'] == 0.6 and g['at_most_one_turn_fraction'] == 0.8
    assert g['max_turns_in_place'] == 1.5
    assert g['stuck_runs'] == 2 and g['stuck_flagged_fraction'] == 0.5
    assert g['stuck_warned_fraction'] == 1.0 and g['stuck_in_gamma_at_end'] == 1
    assert g['flagged_arrived_runs'] == 1 and g['started_in_delta'] == 0


def test_a_run_that_never_moved_from_inside_delta_is_counted_apart():
    g = judge([_row(), _row(collisions=4000, clearance=-0.02, stopped=100, final=0.5)])
    assert g['started_in_delta'] == 1 and g['runs'] == 1 and g['collision_runs'] == 0
    assert g['min_clearance_m'] == 0.1


def test_groups_by_variant_in_order():
    groups = by_variant([_row('b'), _row('a'), _row('b', final=1.0)])
    assert list(groups) == ['b', 'a']
    assert groups['b']['runs'] == 2 and groups['b']['arrived_fraction'] == 0.5
