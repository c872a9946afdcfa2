"""Scalar measures of one run, computed from a trace, the obstacles and the ground truth.

Geometry (clearance, Delta, Gamma, D of paper Sec. 2.2) is recomputed from positions and
the obstacles instead of trusting the logged flags. Where the run has a ground truth (the
simulator, the drive emulator) every measure is taken on it: the true pose at each
control step for the tracking errors and the zones, and the plant's drive-rate monitor
(``plant.ground_truth``) for the minimum clearance and the collisions
(``collisions`` = drive steps inside Delta, ``delta_entries`` = entries). Without one
(a real robot's bag) the measured pose is used; ``pose_source`` says which.

Two tracking errors are reported, both against the true (or measured) pose, never the
controller's predicted one: against the nominal reference p_d(t), what the user asked
for (``final_error_m``, ``rms_error_outside_m``, ``converged_nominal``), and against the
reference as scheduled by the freezing (A2), what the controller tracks
(``final_error_held_m``, ``converged``). A run counts as converged when the error stays
below ``converge_eps`` from some step after the last exit from Gamma to the end.
``turns_in_place`` counts the turns made on the spot (the integral of |omega| while the
centre moves slower than IN_PLACE_SPEED, on the true motion where there is one);
``progress_level`` is the worst level the progress monitor (control.progress, at its
defaults) reports over the run on the measured pose, as the controller node would: 0 OK,
1 WARN, 2 ERROR.

Time integrals use a zero-order hold: sample ``i`` lasts ``t[i+1] - t[i]`` and the
last sample lasts zero, so the durations add up to ``duration_s = t[-1] - t[0]``.
Every value returned is JSON-safe: undefined quantities are ``None``, never NaN/inf.
"""

from __future__ import annotations

import math
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
from vfo_avoid_ros.control.progress import ProgressLevel, ProgressMonitor, ProgressParams
from vfo_avoid_ros.control.zones import (
    delta_mask,
    gamma_mask,
    obstacle_table,
    outside_d_mask,
    point_distances,
)

#: Keys every summary.json must hold.
SUMMARY_KEYS: Tuple[str, ...] = (
    'min_clearance_m', 'collisions', 'time_in_gamma_s', 'final_error_m',
    'rms_error_outside_m', 'convergence_time_s', 'saturation_fraction', 'duration_s',
    'pose_source',
)

#: All keys of compute_metrics, in table order.
METRIC_KEYS: Tuple[str, ...] = (
    'pose_source', 'duration_s', 'samples', 'min_clearance_m', 'min_clearance_hull_m',
    'min_clearance_per_obstacle_m',
    'collisions', 'delta_entries', 'gamma_entries', 'time_in_gamma_s', 'ise', 'iae',
    'rms_error_outside_m', 'final_error_m', 'final_error_held_m', 'converged',
    'convergence_time_s', 'converged_nominal',
    'control_effort', 'wheel_effort', 'saturation_fraction', 'max_wheel_speed',
    'wheel_limit_violations', 'u1_sign_changes_per_s', 'wheel_total_variation',
    'peak_w_norm', 'stopped_steps', 'turns_in_place', 'progress_level',
)

#: Scaling factors above 1 + this count as saturated steps (eq. 39).
SATURATION_TOL = 1e-12
#: below this speed [m/s] of the centre the robot turns "in place" (turns_in_place)
IN_PLACE_SPEED = 0.01


def summary_keys() -> List[str]:
    """Return the keys a summary.json is required to contain."""
    return list(SUMMARY_KEYS)


def clearances(x: np.ndarray, y: np.ndarray, obstacles: Any) -> np.ndarray:
    """(N, M) clearances l_i - r_i (negative inside an obstacle)."""
    return point_distances(x, y, obstacles) - obstacle_table(obstacles)[:, 2]


def sample_durations(t: np.ndarray) -> np.ndarray:
    """Zero-order-hold duration of each sample; the last one lasts zero."""
    t = np.asarray(t, dtype=float)
    return np.append(np.diff(t), 0.0) if t.size else t.copy()


def runs(mask: np.ndarray) -> List[Tuple[int, int]]:
    """Index ranges [start, stop) of the maximal runs of True in ``mask``."""
    m = np.concatenate(([False], np.asarray(mask, dtype=bool), [False])).astype(np.int8)
    edges = np.flatnonzero(np.diff(m))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def intervals(t: np.ndarray, mask: np.ndarray) -> List[Tuple[float, float]]:
    """Time intervals of the runs of ``mask`` (a run holds until the next sample)."""
    t = np.asarray(t, dtype=float)
    return [(float(t[a]), float(t[min(b, t.size - 1)])) for a, b in runs(mask)]


def convergence_index(err: np.ndarray, eps: float, start: int = 0) -> Optional[int]:
    """First index k >= start with err[j] < eps for every j >= k, or None."""
    err = np.asarray(err, dtype=float)
    bad = np.flatnonzero(~(err[start:] < eps))
    k = start if bad.size == 0 else start + int(bad[-1]) + 1
    return k if k < err.size else None


def turns_in_place(t: np.ndarray, x: np.ndarray, y: np.ndarray, theta: np.ndarray,
                   speed: float = IN_PLACE_SPEED) -> float:
    """Return the turns on the spot: the integral of |omega| while |v| < ``speed``, / 2 pi.

    v and omega are the centre's speed and the heading's rate over each interval between
    samples (theta unwrapped); take them on the true motion, since the measured heading's
    noise adds up to a turn that was never made.
    """
    t, x, y = (np.asarray(a, dtype=float) for a in (t, x, y))
    if t.size < 2:
        return 0.0
    dt = np.diff(t)
    ok = dt > 0.0
    if not ok.any():
        return 0.0
    with np.errstate(over='ignore'):   # a vanishing dt: an infinite speed, no turn in place
        v = np.hypot(np.diff(x), np.diff(y))[ok] / dt[ok]
    turn = np.abs(np.diff(np.unwrap(np.asarray(theta, dtype=float))))[ok]
    return float(np.sum(turn[v < speed]) / (2.0 * math.pi))


def worst_progress(trace: Mapping[str, np.ndarray],
                   params: Optional[ProgressParams] = None) -> Optional[int]:
    """Return the worst level the progress monitor reports over a run (None: no columns).

    The monitor (control.progress) as the controller node runs it: on the measured pose
    and the reference as held of each row (rows without a held reference are skipped).
    """
    names = ('t', 'x', 'y', 'theta', 'xd_held', 'yd_held')
    cols = [_col(trace, name) for name in names]
    if any(c is None for c in cols):
        return None
    monitor = ProgressMonitor(ProgressParams() if params is None else params)
    worst = ProgressLevel.OK
    for t, x, y, theta, xd, yd in zip(*(c.tolist() for c in cols)):
        if xd == xd and yd == yd:
            worst = max(worst, monitor.update(t, x, y, theta, xd, yd).level)
    return int(worst)


def sign_changes(u: np.ndarray, deadband: float) -> int:
    """Sign changes of ``u`` between consecutive samples with |u| > deadband."""
    u = np.asarray(u, dtype=float)
    signs = np.sign(u[np.abs(u) > deadband])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))


def _num(value: Any) -> Optional[float]:
    """Return a plain float, or None when undefined (NaN, inf, missing)."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _col(trace: Mapping[str, np.ndarray], name: str) -> Optional[np.ndarray]:
    """Return the column as a float array, or None when the trace lacks it."""
    return np.asarray(trace[name], dtype=float) if name in trace else None


def _integral(values: Optional[np.ndarray], dt: np.ndarray) -> Optional[float]:
    return None if values is None else _num(np.sum(values * dt))


def _sum_sq(*cols: Optional[np.ndarray]) -> Optional[np.ndarray]:
    if any(c is None for c in cols):
        return None
    return np.sum([c ** 2 for c in cols], axis=0)


def tracking_errors(trace: Mapping[str, np.ndarray], x: np.ndarray,
                    y: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Return (nominal, held) error norms of the positions (x, y) at the trace's rows.

    Nominal: against p_d(t) (``xd_nominal``); held: against the reference as scheduled
    (``xd_held``). Traces from before those columns existed fall back on ``ex``, ``ey``.
    """
    def against(px: str, py: str) -> Optional[np.ndarray]:
        cx, cy = _col(trace, px), _col(trace, py)
        return None if cx is None or cy is None else np.hypot(cx - x, cy - y)

    logged = np.hypot(_col(trace, 'ex'), _col(trace, 'ey'))
    nominal = against('xd_nominal', 'yd_nominal')
    held = against('xd_held', 'yd_held')
    return (logged if nominal is None else nominal), (logged if held is None else held)


def _converged_index(err: np.ndarray, gamma: np.ndarray, eps: float) -> Optional[int]:
    inside = np.flatnonzero(gamma)
    start = int(inside[-1]) + 1 if inside.size else 0
    return convergence_index(err, eps, start)


def _geometry_metrics(x: np.ndarray, y: np.ndarray, obs: np.ndarray, err: np.ndarray,
                      dt: np.ndarray) -> Dict[str, Any]:
    clear = clearances(x, y, obs)
    per_obstacle = [_num(v) for v in clear.min(axis=0)] if clear.shape[1] else []
    finite = [v for v in per_obstacle if v is not None]
    gamma = gamma_mask(x, y, obs)
    delta = delta_mask(x, y, obs)
    outside = outside_d_mask(x, y, obs)
    known = np.isfinite(err)   # stopped steps (stale pose, Delta) carry no error
    return {
        'min_clearance_per_obstacle_m': per_obstacle,
        'min_clearance_m': min(finite) if finite else None,
        'collisions': int(np.count_nonzero(delta)),
        'delta_entries': len(runs(delta)),
        'gamma_entries': len(runs(gamma)),
        'time_in_gamma_s': float(np.sum(dt[gamma])),
        'rms_error_outside_m': (_num(np.sqrt(np.mean(err[outside & known] ** 2)))
                                if (outside & known).any() else None),
        '_gamma': gamma,
    }


def _wheel_metrics(trace: Mapping[str, np.ndarray], dt: np.ndarray,
                   omega_max: Optional[float]) -> Dict[str, Any]:
    wr, wl = _col(trace, 'omega_R_cmd'), _col(trace, 'omega_L_cmd')
    s = _col(trace, 's')
    peak = None if wr is None or wl is None else _num(np.max(np.abs([wr, wl])))
    violations = None
    if omega_max is not None and peak is not None:
        violations = int(np.count_nonzero(np.maximum(np.abs(wr), np.abs(wl))
                                          > omega_max * (1.0 + 1e-9)))
    tv = None if peak is None else _num(np.sum(np.abs(np.diff(wr))) +
                                        np.sum(np.abs(np.diff(wl))))
    return {
        'wheel_effort': _integral(_sum_sq(wr, wl), dt),
        'saturation_fraction': (None if s is None else
                                float(np.mean(s > 1.0 + SATURATION_TOL))),
        'max_wheel_speed': peak,
        'wheel_limit_violations': violations,
        'wheel_total_variation': tv,
    }


def compute_metrics(trace: Mapping[str, np.ndarray], obstacles: Any,
                    converge_eps: float = 0.01, omega_max: Optional[float] = None,
                    deadband: float = 1e-3, true_pose: Optional[np.ndarray] = None,
                    truth: Optional[Mapping[str, Any]] = None,
                    robot_radius: float = 0.0) -> Dict[str, Any]:
    """Return the scalar measures of one run (see the module docstring for conventions).

    Clearances are l_i - r_i from the robot's centre to the true obstacles (the paper's);
    ``min_clearance_hull_m`` is the least clearance of the hull, a circle of
    ``robot_radius`` around the centre (control.footprint): the centre's less that radius.

    ``true_pose`` is an (N, 4) array [t, x, y, theta] of the true pose at each of the
    trace's N rows; ``truth`` the drive-rate summary (``TruthSummary.as_dict()``), whose
    clearance and Delta counts then replace those of the rows. ``control_effort`` is the
    integral of u1^2 + u2^2 over time, adding rad^2/s and m^2/s numerically (a unitless
    comparison figure); ``wheel_effort`` is the integral of omega_R_cmd^2 + omega_L_cmd^2
    [rad^2/s]. ``convergence_time_s`` is measured from the start of the run.
    ``wheel_limit_violations`` (only with ``omega_max``) counts steps whose commanded
    wheel speed exceeds omega_max. Columns missing from the trace give None. Steps taken
    without a pose (measured x or y not finite: the controller's zero commands before
    the first pose) carry no geometry and are left out. Stopped steps with a pose but no
    reference (stale pose, inside Delta) count for the geometry and in
    ``stopped_steps``, add nothing to ISE, IAE and the RMS, and do not count as converged.
    """
    x = _col(trace, 'x')
    if true_pose is not None:
        true_pose = np.asarray(true_pose, dtype=float).reshape(-1, 4)
        if x is not None and len(true_pose) != len(x):
            raise ValueError(f'true_pose has {len(true_pose)} rows, the trace {len(x)}')
    if x is not None:
        known = np.isfinite(x) & np.isfinite(_col(trace, 'y'))
        if true_pose is not None:   # rows the truth does not cover carry no geometry
            known &= np.isfinite(true_pose[:, 1]) & np.isfinite(true_pose[:, 2])
        if not known.all():
            trace = {k: np.asarray(v)[known] for k, v in trace.items()}
            true_pose = None if true_pose is None else true_pose[known]
    t = _col(trace, 't')
    if t is None or t.size == 0:
        raise ValueError('compute_metrics needs a non-empty trace with a t column')
    if true_pose is not None:
        x, y = true_pose[:, 1], true_pose[:, 2]
    else:
        x, y = _col(trace, 'x'), _col(trace, 'y')
    err, err_held = tracking_errors(trace, x, y)
    dt = sample_durations(t)
    duration = float(t[-1] - t[0])
    out: Dict[str, Any] = {'duration_s': duration, 'samples': int(t.size),
                           'pose_source': 'true' if true_pose is not None else 'measured'}
    out.update(_geometry_metrics(x, y, obstacle_table(obstacles), err, dt))
    if truth is not None:
        out['min_clearance_m'] = truth.get('min_clearance_m')
        out['collisions'] = int(truth.get('delta_steps', 0))
        out['delta_entries'] = int(truth.get('delta_entries', 0))
    centre = out['min_clearance_m']
    out['min_clearance_hull_m'] = None if centre is None else _num(centre - robot_radius)
    gamma = out.pop('_gamma')
    k = _converged_index(err_held, gamma, converge_eps)
    k_nominal = _converged_index(err, gamma, converge_eps)
    out.update({
        'ise': _integral(np.where(np.isfinite(err), err, 0.0) ** 2, dt),
        'iae': _integral(np.where(np.isfinite(err), err, 0.0), dt),
        'final_error_m': _num(err[-1]),
        'final_error_held_m': _num(err_held[-1]),
        'converged': k is not None,
        'convergence_time_s': None if k is None else float(t[k] - t[0]),
        'converged_nominal': k_nominal is not None,
        'control_effort': _integral(_sum_sq(_col(trace, 'u1'), _col(trace, 'u2')), dt),
    })
    out.update(_wheel_metrics(trace, dt, omega_max))
    u1 = _col(trace, 'u1')
    out['u1_sign_changes_per_s'] = (None if u1 is None or duration <= 0.0 else
                                    sign_changes(u1, deadband) / duration)
    w_norm = _col(trace, 'w_norm')
    out['peak_w_norm'] = None if w_norm is None else _num(np.nanmax(w_norm))
    stopped = _col(trace, 'stopped')
    out['stopped_steps'] = None if stopped is None else int(np.count_nonzero(stopped == 1.0))
    theta = _col(trace, 'theta') if true_pose is None else true_pose[:, 3]
    out['turns_in_place'] = None if theta is None else turns_in_place(t, x, y, theta)
    out['progress_level'] = worst_progress(trace)
    return {key: out[key] for key in METRIC_KEYS}


def _cell(value: Any) -> str:
    if value is None:
        return '-'
    if isinstance(value, (bool, np.bool_)):
        return 'yes' if value else 'no'
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (list, tuple)):
        return ', '.join(_cell(v) for v in value) or '-'
    if isinstance(value, (float, np.floating)):
        return f'{float(value):.4g}'
    return str(value)


def format_table(rows: Mapping[str, Mapping[str, Any]],
                 keys: Optional[Sequence[str]] = None) -> str:
    """Format an aligned text table: one line per metric, one column per labelled run."""
    labels = list(rows)
    if keys is None:
        present = {k for metrics in rows.values() for k in metrics}
        keys = [k for k in METRIC_KEYS if k in present]
        keys += sorted(present - set(keys))
    table = [['metric'] + labels]
    table += [[k] + [_cell(rows[label].get(k)) for label in labels] for k in keys]
    widths = [max(len(line[i]) for line in table) for i in range(len(table[0]))]
    lines = ['  '.join([line[0].ljust(widths[0])] + [
        c.rjust(w) for c, w in zip(line[1:], widths[1:], strict=True)]).rstrip()
        for line in table]
    lines.insert(1, '  '.join('-' * w for w in widths))
    return '\n'.join(lines)
