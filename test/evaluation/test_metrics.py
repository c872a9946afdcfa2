"""Metrics on hand-built traces with analytically known answers."""

import json
import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from vfo_avoid_ros.evaluation import metrics

OBSTACLE = [[0.0, 0.0, 0.1, 0.3]]


def make_trace(t, **columns):
    """Build a trace with every state field, zero unless given (s defaults to 1)."""
    t = np.asarray(t, dtype=float)
    trace = {name: np.zeros_like(t) for name in STATE_FIELDS}
    trace['s'] = np.ones_like(t)
    trace['t'] = t
    for name, value in columns.items():
        trace[name] = np.broadcast_to(np.asarray(value, dtype=float), t.shape).copy()
    for axis in ('x', 'y'):   # the references that make e = p_d - p what was given
        for ref in (f'{axis}d_nominal', f'{axis}d_held'):
            if ref not in columns:
                trace[ref] = trace[axis] + trace[f'e{axis}']
    return trace


def test_straight_pass_gives_exact_min_clearance():
    x = np.linspace(-1.0, 1.0, 201)  # contains x = 0 exactly
    trace = make_trace(np.arange(x.size) * 0.01, x=x, y=0.2)
    obs = [[0.0, 0.0, 0.1, 0.3], [0.0, -1.0, 0.2, 0.4]]
    m = metrics.compute_metrics(trace, obs)
    assert m['min_clearance_per_obstacle_m'] == pytest.approx([0.1, 1.0])
    assert m['min_clearance_m'] == pytest.approx(0.1)
    assert m['collisions'] == 0


def test_gamma_entries_and_time_and_collisions():
    # outside (0.5 m away), in Gamma (0.2 m), in Delta (0.05 m) blocks of known length
    blocks = [(0.5, 10), (0.2, 10), (0.5, 10), (0.2, 3), (0.05, 2), (0.2, 5), (0.5, 5)]
    y = np.concatenate([np.full(n, d) for d, n in blocks])
    trace = make_trace(np.arange(y.size) * 0.1, y=y)
    m = metrics.compute_metrics(trace, OBSTACLE)
    assert m['gamma_entries'] == 3  # the collision splits the second visit in two
    assert m['time_in_gamma_s'] == pytest.approx(1.8)
    assert m['collisions'] == 2
    assert m['min_clearance_m'] == pytest.approx(-0.05)


def test_starting_inside_gamma_counts_as_one_entry():
    y = np.array([0.2, 0.2, 0.5, 0.5])
    m = metrics.compute_metrics(make_trace([0, 1, 2, 3], y=y), OBSTACLE)
    assert m['gamma_entries'] == 1
    assert m['time_in_gamma_s'] == pytest.approx(2.0)


def test_geometry_is_recomputed_not_read_from_flags():
    trace = make_trace(np.arange(5.0), y=0.5, in_gamma=1.0, in_delta=1.0)
    m = metrics.compute_metrics(trace, OBSTACLE)
    assert m['gamma_entries'] == 0 and m['collisions'] == 0


@pytest.mark.parametrize('eps', [0.1, 0.01, 0.001])
def test_exponential_error_converges_at_log_one_over_eps(eps):
    dt = 0.01
    t = np.arange(0.0, 10.0, dt)
    m = metrics.compute_metrics(make_trace(t, ex=np.exp(-t), y=5.0), OBSTACLE,
                                converge_eps=eps)
    assert m['converged']
    assert math.log(1.0 / eps) <= m['convergence_time_s'] <= math.log(1.0 / eps) + dt
    assert m['final_error_m'] == pytest.approx(math.exp(-t[-1]))


def test_convergence_only_counts_after_last_exit_from_gamma():
    t = np.arange(0.0, 10.0, 0.1)
    y = np.where((t > 6.0) & (t < 7.0), 0.2, 0.5)  # in Gamma between 6 s and 7 s
    trace = make_trace(t, ey=1e-4, y=y)
    m = metrics.compute_metrics(trace, OBSTACLE)
    last_in = t[y == 0.2][-1]
    assert m['convergence_time_s'] == pytest.approx(last_in + 0.1)


def test_convergence_time_is_measured_from_the_start_of_the_run():
    t = 100.0 + np.arange(0.0, 5.0, 0.5)
    ex = np.where(t - 100.0 < 2.0, 1.0, 0.0)
    m = metrics.compute_metrics(make_trace(t, ex=ex), None)
    assert m['convergence_time_s'] == pytest.approx(2.0)
    assert m['duration_s'] == pytest.approx(4.5)


def test_never_converged_gives_none():
    t = np.arange(0.0, 3.0, 0.1)
    m = metrics.compute_metrics(make_trace(t, ex=0.1), None)
    assert m['converged'] is False and m['convergence_time_s'] is None


def test_integrals_of_constant_error_and_controls():
    t = np.linspace(0.0, 4.0, 81)
    trace = make_trace(t, ex=0.3, ey=0.4, u1=1.0, u2=2.0, omega_R_cmd=3.0,
                       omega_L_cmd=-4.0, y=2.0)
    m = metrics.compute_metrics(trace, OBSTACLE)
    assert m['ise'] == pytest.approx(0.25 * 4.0)
    assert m['iae'] == pytest.approx(0.5 * 4.0)
    assert m['rms_error_outside_m'] == pytest.approx(0.5)
    assert m['control_effort'] == pytest.approx(5.0 * 4.0)
    assert m['wheel_effort'] == pytest.approx(25.0 * 4.0)
    assert m['max_wheel_speed'] == pytest.approx(4.0)
    assert m['wheel_total_variation'] == pytest.approx(0.0)


def test_rms_outside_d_ignores_samples_inside_d():
    y = np.array([0.5, 0.5, 0.2, 0.2, 0.3])  # l = R counts as outside D
    ex = np.array([1.0, 1.0, 9.0, 9.0, 1.0])
    m = metrics.compute_metrics(make_trace(np.arange(5.0), y=y, ex=ex), OBSTACLE)
    assert m['rms_error_outside_m'] == pytest.approx(1.0)
    inside = metrics.compute_metrics(make_trace(np.arange(2.0), y=0.2), OBSTACLE)
    assert inside['rms_error_outside_m'] is None


def test_saturation_fraction_and_wheel_limit():
    s = [1.0, 1.0 + 1e-13, 1.5, 2.0]
    wr = [1.0, 5.0, 10.0, 10.0 + 1e-3]
    m = metrics.compute_metrics(make_trace(np.arange(4.0), s=s, omega_R_cmd=wr), None,
                                omega_max=10.0)
    assert m['saturation_fraction'] == pytest.approx(0.5)
    assert m['wheel_limit_violations'] == 1
    assert m['wheel_total_variation'] == pytest.approx(9.001)


def test_u1_sign_changes_per_second():
    t = np.arange(0.0, 10.0, 0.001) + 0.0005  # avoid sampling the zeros exactly
    u1 = np.sin(2.0 * np.pi * 1.5 * t)
    m = metrics.compute_metrics(make_trace(t, u1=u1), None)
    assert m['u1_sign_changes_per_s'] == pytest.approx(3.0, abs=0.11)
    noise = 1e-4 * (-1.0) ** np.arange(t.size)
    quiet = metrics.compute_metrics(make_trace(t, u1=noise), None)
    assert quiet['u1_sign_changes_per_s'] == 0.0


def test_peak_w_norm():
    m = metrics.compute_metrics(make_trace(np.arange(3.0), w_norm=[0.0, 2.5, 1.0]), None)
    assert m['peak_w_norm'] == pytest.approx(2.5)


def test_no_obstacles_is_valid_json_with_summary_keys():
    m = metrics.compute_metrics(make_trace(np.arange(10.0), ex=0.001), np.zeros((0, 4)))
    assert m['min_clearance_m'] is None and m['min_clearance_per_obstacle_m'] == []
    assert m['time_in_gamma_s'] == 0.0 and m['collisions'] == 0
    json.dumps(m, allow_nan=False)
    assert set(metrics.summary_keys()) <= set(m)
    assert set(m) == set(metrics.METRIC_KEYS)


def test_missing_columns_give_none_and_nan_becomes_none():
    trace = {'t': np.arange(4.0), 'x': np.zeros(4), 'y': np.zeros(4),
             'ex': np.array([0.0, 0.0, 0.0, np.nan]), 'ey': np.zeros(4)}
    m = metrics.compute_metrics(trace, OBSTACLE)
    assert m['saturation_fraction'] is None and m['wheel_effort'] is None
    assert m['final_error_m'] is None
    json.dumps(m, allow_nan=False)
    trace['y'] = np.full(4, np.nan)            # no step had a pose: nothing to measure
    with pytest.raises(ValueError):
        metrics.compute_metrics(trace, OBSTACLE)


def test_empty_trace_is_refused():
    with pytest.raises(ValueError):
        metrics.compute_metrics(make_trace(np.zeros(0)), None)


def test_runs_and_intervals():
    mask = np.array([1, 1, 0, 1, 0, 0, 1], dtype=bool)
    assert metrics.runs(mask) == [(0, 2), (3, 4), (6, 7)]
    t = np.arange(7.0)
    assert metrics.intervals(t, mask) == [(0.0, 2.0), (3.0, 4.0), (6.0, 6.0)]


def test_format_table_is_aligned():
    a = metrics.compute_metrics(make_trace(np.arange(5.0), y=0.2), OBSTACLE)
    b = metrics.compute_metrics(make_trace(np.arange(5.0), y=0.5), OBSTACLE)
    text = metrics.format_table({'vfo': a, 'a_much_longer_label': b})
    lines = text.splitlines()
    assert 'vfo' in lines[0] and 'a_much_longer_label' in lines[0]
    assert len(lines) == len(metrics.METRIC_KEYS) + 2
    row = next(line for line in lines if line.startswith('rms_error_outside_m'))
    assert row.split()[1] == '-'  # undefined for run a, which never leaves D
    assert len({len(line) for line in lines[:2]}) == 1


points = st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2)), min_size=1, max_size=40)
obstacle_rows = st.lists(
    st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(0.01, 0.5), st.floats(0.0, 0.5)),
    min_size=1, max_size=4)


@settings(max_examples=60, deadline=None)
@given(points, obstacle_rows)
def test_min_clearance_matches_brute_force(pts, rows):
    obs = np.array([[x, y, r, r + dr] for x, y, r, dr in rows])
    xs, ys = np.array(pts).T
    m = metrics.compute_metrics(make_trace(np.arange(len(pts)), x=xs, y=ys), obs)
    brute = [min(math.hypot(px - ox, py - oy) - r for px, py in pts) for ox, oy, r, _ in obs]
    assert m['min_clearance_per_obstacle_m'] == pytest.approx(brute, abs=1e-12)
    assert m['min_clearance_m'] == pytest.approx(min(brute), abs=1e-12)
    inside = sum(any(math.hypot(px - ox, py - oy) <= r for ox, oy, r, _ in obs)
                 for px, py in pts)
    assert m['collisions'] == inside


@settings(max_examples=60, deadline=None)
@given(points, obstacle_rows, st.lists(st.floats(0.0, 1.0), min_size=40, max_size=40))
def test_time_in_gamma_is_bounded_by_duration(pts, rows, gaps):
    obs = np.array([[x, y, r, r + dr] for x, y, r, dr in rows])
    xs, ys = np.array(pts).T
    t = np.concatenate(([0.0], np.cumsum(gaps[:len(pts) - 1])))
    m = metrics.compute_metrics(make_trace(t, x=xs, y=ys), obs)
    assert 0.0 <= m['time_in_gamma_s'] <= m['duration_s'] + 1e-12
    assert m['gamma_entries'] <= (len(pts) + 1) // 2
    json.dumps(m, allow_nan=False)


def test_steps_without_a_pose_are_left_out():
    t = np.arange(10) * 0.1
    x = np.where(t < 0.25, np.nan, t)
    trace = {'t': t, 'x': x, 'y': np.zeros(10), 'ex': np.where(t < 0.25, np.nan, 0.5),
             'ey': np.zeros(10)}
    m = metrics.compute_metrics(trace, np.array([[0.5, 0.2, 0.1, 0.3]]))
    assert m['samples'] == 7 and m['min_clearance_m'] == pytest.approx(0.1)
    assert m['iae'] == pytest.approx(0.5 * 0.6)


def test_a_stopped_step_does_not_wipe_out_the_error_measures():
    t = np.arange(10) * 0.1
    ex = np.full(10, 0.5)
    ex[4] = np.nan                                  # a zero command on a stale pose
    stopped = np.zeros(10)
    stopped[4] = 1.0
    trace = {'t': t, 'x': t, 'y': np.zeros(10), 'ex': ex, 'ey': np.zeros(10),
             'stopped': stopped}
    m = metrics.compute_metrics(trace, np.zeros((0, 4)))
    assert m['rms_error_outside_m'] == pytest.approx(0.5)
    assert m['iae'] == pytest.approx(0.5 * 0.8)      # 9 intervals of 0.1 s, one unknown
    assert m['stopped_steps'] == 1
