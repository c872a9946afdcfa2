"""The progress monitor (issue 23 item 4, pure part): stuck and spinning robots are named.

control.progress.ProgressMonitor: neither 0.5 m closer to the reference as held nor 0.5 m
moved within 10 s (at rest, rocking, crawling), or a net turn on the spot beyond
max_turn_in_place, gives WARN then ERROR with the reason; tracking, approaching, going
round an obstacle while the reference waits, driving round a curve and pose noise do not.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.control.progress import (
    ProgressLevel,
    ProgressMonitor,
    ProgressParams,
    StuckReason,
)
from vfo_avoid_ros.plant.simulator import simulate

RATE = 50.0
CONFIG = Path(__file__).resolve().parents[2] / 'config'


def _run(monitor, poses, refs, t0=0.0):
    """Feed (x, y, theta) and (xd, yd) at RATE; return the statuses."""
    return [monitor.update(t0 + k / RATE, *pose, *ref)
            for k, (pose, ref) in enumerate(zip(poses, refs))]


def test_a_robot_at_rest_away_from_its_held_reference_goes_warn_then_error():
    """A constructed deadlock: the robot rests 0.4 m before an obstacle, q_d held beyond it."""
    monitor = ProgressMonitor()
    n = int(12 * RATE)
    statuses = _run(monitor, [(0.0, 0.0, 0.0)] * n, [(1.0, 0.0)] * n)
    levels = np.array([s.level for s in statuses])
    t = np.arange(n) / RATE
    assert np.all(levels[t <= 5.0] == ProgressLevel.OK)
    assert np.all(levels[(t > 5.0) & (t <= 10.0)] == ProgressLevel.WARN)
    assert np.all(levels[t > 10.0] == ProgressLevel.ERROR)
    last = statuses[-1]
    assert last.reason is StuckReason.NO_PROGRESS and last.stalled_for == pytest.approx(t[-1])
    assert last.message == 'no progress towards the reference for 12.0 s'
    assert levels[-1] == 2                    # the diagnostic_msgs level


def test_tracking_approaching_and_a_new_mission_are_progress():
    monitor = ProgressMonitor()
    n = int(30 * RATE)
    t = np.arange(n) / RATE
    # on a moving reference (within the tolerance): no progress is needed
    moving = [(0.1 * tk, 0.0) for tk in t]
    statuses = _run(monitor, [(x + 0.01, y, 0.0) for x, y in moving], moving)
    assert all(s.level is ProgressLevel.OK for s in statuses)
    # approaching a far, held point at 0.1 m/s: 0.5 m closer every 5 s
    monitor.reset()
    statuses = _run(monitor, [(0.1 * tk, 0.0, 0.0) for tk in t], [(10.0, 0.0)] * n)
    assert all(s.level is ProgressLevel.OK for s in statuses)
    # too slow (0.04 m/s: 0.5 m in 12.5 s) is flagged
    monitor.reset()
    statuses = _run(monitor, [(0.04 * tk, 0.0, 0.0) for tk in t], [(10.0, 0.0)] * n)
    assert statuses[int(11 * RATE)].level is ProgressLevel.ERROR
    assert statuses[int(13 * RATE)].level is ProgressLevel.OK   # 0.5 m reached: reset


def test_turning_on_the_spot_goes_warn_then_error_and_noise_does_not():
    monitor = ProgressMonitor(ProgressParams(max_turn_in_place=2.0 * math.pi))
    rng = np.random.default_rng(1)
    n = int(4 * RATE)
    t = np.arange(n) / RATE
    xy = rng.normal(0.0, 0.002, (n, 2))          # 2 mm / 0.005 rad pose noise
    theta = [float(math.remainder(2.6 * tk + rng.normal(0.0, 0.005), 2.0 * math.pi))
             for tk in t]                        # 2.6 rad/s, as seen in issue 23
    statuses = _run(monitor, [(x, y, th) for (x, y), th in zip(xy, theta)],
                    [(0.0, 0.0)] * n)
    levels = np.array([s.level for s in statuses])
    assert np.all(levels[2.6 * t < math.pi - 0.05] == ProgressLevel.OK)
    assert np.all(levels[(2.6 * t > math.pi + 0.05) & (2.6 * t < 2 * math.pi - 0.05)]
                  == ProgressLevel.WARN)
    assert np.all(levels[2.6 * t > 2 * math.pi + 0.05] == ProgressLevel.ERROR)
    assert statuses[-1].reason is StuckReason.TURNING_IN_PLACE
    assert statuses[-1].message == 'turning in place: 1.6 turns'   # 2.6 rad/s x 3.98 s
    # the same noise without the spin, for a minute: OK all along
    monitor.reset()
    n = int(60 * RATE)
    noise = rng.normal(0.0, [0.002, 0.002, 0.005], (n, 3))
    statuses = _run(monitor, [tuple(p) for p in noise], [(0.0, 0.0)] * n)
    assert all(s.level is ProgressLevel.OK for s in statuses)
    assert max(abs(s.turned) for s in statuses) < 0.05


def test_driving_round_a_circle_is_not_turning_in_place():
    monitor = ProgressMonitor()
    n = int(60 * RATE)
    t = np.arange(n) / RATE
    poses = [(0.5 * math.cos(0.4 * tk), 0.5 * math.sin(0.4 * tk),
              math.remainder(0.4 * tk + math.pi / 2, 2 * math.pi)) for tk in t]
    statuses = _run(monitor, poses, [p[:2] for p in poses])
    assert all(s.level is ProgressLevel.OK for s in statuses)   # 3.8 turns, none in place


def _go_round(speed, radius=0.35):
    """Poses going round an obstacle at the origin (R 0.3) from (-radius, 0) to q_d.

    The held reference q_d = (radius, 0) waits behind the obstacle; the robot drives the
    upper half circle at ``speed`` and then rests on q_d.
    """
    n = int((math.pi * radius / speed + 5.0) * RATE)
    phi = np.minimum(np.arange(n) / RATE * speed / radius, math.pi)
    return [(-radius * math.cos(a), radius * math.sin(a),
             math.remainder(math.pi / 2 - a, 2 * math.pi)) for a in phi]


def test_going_round_an_obstacle_while_the_reference_waits_is_not_a_stall():
    """A go-round that arrives: 1.1 m at 0.08 m/s, q_d held 0.7 m away behind the obstacle.

    ||p - q_d|| = 0.7 cos(phi / 2) shrinks by 0.5 m only after 11 s: the distance alone
    would call this detour a stall. The robot moves 0.5 m within 7 s, and arrives.
    """
    poses = _go_round(0.08)
    statuses = _run(ProgressMonitor(), poses, [(0.35, 0.0)] * len(poses))
    assert max(s.level for s in statuses) < ProgressLevel.ERROR
    assert statuses[-1].level is ProgressLevel.OK
    assert math.hypot(poses[-1][0] - 0.35, poses[-1][1]) < 1e-9     # it arrived


def test_rocking_or_crawling_within_a_small_circle_is_a_stall():
    """Moving without getting anywhere: rocking 0.4 m to and fro, q_d held 1.5 m away."""
    n = int(15 * RATE)
    t = np.arange(n) / RATE
    poses = [(0.2 * math.sin(1.5 * tk), 0.0, 0.0 if math.cos(1.5 * tk) > 0 else math.pi)
             for tk in t]
    statuses = _run(ProgressMonitor(), poses, [(1.5, 0.0)] * n)
    levels = np.array([s.level for s in statuses])
    assert np.all(levels[t <= 5.0] == ProgressLevel.OK)
    assert np.all(levels[t > 10.0] == ProgressLevel.ERROR)
    assert statuses[-1].reason is StuckReason.NO_PROGRESS
    # the same go-round as above, too slow (0.02 m/s: 0.5 m takes 28 s), is flagged
    poses = _go_round(0.02)
    statuses = _run(ProgressMonitor(), poses, [(0.35, 0.0)] * len(poses))
    assert statuses[int(11 * RATE)].level is ProgressLevel.ERROR


@pytest.mark.parametrize('bad', [{'progress_timeout': 0.0}, {'progress_distance': -1.0},
                                 {'max_turn_in_place': math.inf}, {'warn_fraction': 1.5}])
def test_bad_thresholds_are_refused(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        ProgressParams(**bad)


def test_the_deadlock_scene_is_flagged_and_its_escape_is_not():
    """Deadlock scene: resting for ever in Gamma goes ERROR, the escape never does.

    config/deadlock.yaml with advance_out_of_d off rests in Gamma; on, the held point is
    moved out of D and the robot goes round, then tracks p_d(t) again.
    """
    exp = load_experiment(CONFIG / 'deadlock.yaml')
    worst = {}
    for advance in (False, True):
        e = dataclasses.replace(exp, controller=dataclasses.replace(
            exp.controller, advance_out_of_d=advance))
        tr = simulate(e, 30.0).trace
        monitor = ProgressMonitor()
        statuses = [monitor.update(*row) for row in zip(
            tr['t'], tr['x'], tr['y'], tr['theta'], tr['xd_held'], tr['yd_held'])]
        worst[advance] = max(statuses, key=lambda s: s.level)
        final = statuses[-1]
        if not advance:
            assert final.level is ProgressLevel.ERROR
            assert final.reason is StuckReason.NO_PROGRESS
    assert worst[False].level is ProgressLevel.ERROR
    assert worst[True].level is ProgressLevel.OK
