"""Beyond the paper, part 2: the pose filter and the zone hysteresis against camera noise.

Each piece alone (the filter converges, rejects an outlier, handles dropped, late and
repeated frames, is the identity while off; the latch does not toggle on a pose jittering
across the rim), then the closed loop: the noise goal on experiment 1 (benchmarks/noise.py
measures it on experiments 1 and 5 with 10 seeds).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.pose_filter import MAX_REJECTED, PoseFilter
from vfo_avoid_ros.control.predictor import DelayPredictor
from vfo_avoid_ros.control.references import Lissajous
from vfo_avoid_ros.control.zones import GammaLatch, in_gamma, in_gamma_hysteresis
from vfo_avoid_ros.evaluation.seeds import runs_over_seeds, with_noise_options
from vfo_avoid_ros.plant.simulator import build_controller, simulate

CONFIG = Path(__file__).resolve().parents[2] / 'config'
P = ControllerParams()
PERIOD = 1.0 / 45.0
DELAY = 0.033


def _filter(commands: DelayPredictor, gate: float = 16.3) -> PoseFilter:
    f = PoseFilter(commands)
    f.configure(True, DELAY, P.pose_filter_process_xy, P.pose_filter_process_theta,
                P.pose_filter_process_step, P.pose_filter_noise_xy, P.pose_filter_noise_theta,
                gate, 1.0)
    return f


def _drive(frames: int, seed: int = 0, noise: float = 0.005):
    """Return the commands, the true poses and noisy frames of a robot turning gently.

    The truth follows the filter's own model (commands acting ``DELAY`` after sending),
    so the filter's error is the noise it lets through.
    """
    rng = np.random.default_rng(seed)
    commands = DelayPredictor(DELAY, P.wheel_radius, P.wheel_base, history=100.0)
    truth = DelayPredictor(DELAY, P.wheel_radius, P.wheel_base, history=100.0)
    pose, poses, measured = (0.0, 0.0, 0.3), [], []
    for k in range(frames):
        t = k * PERIOD
        if k:
            pose = truth.predict((k - 1) * PERIOD, pose, t)
        poses.append(pose)
        n = rng.standard_normal(3)
        measured.append((t, (pose[0] + noise * n[0], pose[1] + noise * n[1],
                             pose[2] + 2.0 * noise * n[2])))
        wheels = (6.0 + math.sin(0.5 * t), 5.0)
        commands.record(t, *wheels)
        truth.record(t, *wheels)
    return commands, poses, measured


def _error(estimate, true) -> float:
    return math.hypot(estimate[0] - true[0], estimate[1] - true[1])


# -- the filter alone --------------------------------------------------------------------
def test_filter_converges_below_the_measurement_noise():
    commands, poses, measured = _drive(400)
    f = _filter(commands)
    errors, raw = [], []
    for (t, z), true in zip(measured, poses, strict=True):
        _, est = f.estimate(t, z)
        errors.append(_error(est, true))
        raw.append(_error(z, true))
    late = slice(100, None)
    assert np.sqrt(np.mean(np.square(errors[late]))) < 0.4 * np.sqrt(np.mean(
        np.square(raw[late])))
    assert f.rejected <= 2 and f.starts == 1


def test_filter_rejects_an_outlier_and_restarts_after_several():
    commands, poses, measured = _drive(120)
    f = _filter(commands)
    for t, z in measured[:100]:
        f.estimate(t, z)
    t, z = measured[100]
    _, est = f.estimate(t, (z[0] + 0.3, z[1], z[2]))          # a 30 cm misdetection
    assert _error(est, poses[100]) < 0.005 and f.rejected == 1
    for k in range(101, 101 + MAX_REJECTED - 1):               # the robot really moved
        t, z = measured[k]
        _, est = f.estimate(t, (z[0] + 0.3, z[1], z[2]))
    assert f.starts == 2 and est[0] == pytest.approx(poses[k][0] + 0.3, abs=0.02)


def test_filter_averages_a_camera_noisier_than_it_was_told():
    """20 mm of noise against the 5 mm default: persistent disagreement is down-weighted."""
    commands, poses, measured = _drive(400, seed=4, noise=0.02)
    f = _filter(commands)
    errors, raw = [], []
    for (t, z), true in zip(measured, poses, strict=True):
        errors.append(_error(f.estimate(t, z)[1], true))
        raw.append(_error(z, true))
    assert f.rejected > 50                                       # the gate disagrees often
    assert np.sqrt(np.mean(np.square(errors[100:]))) < 0.5 * np.sqrt(np.mean(
        np.square(raw[100:])))
    assert f.starts <= 2


def test_filter_without_gate_fuses_every_frame():
    commands, _, measured = _drive(50)
    f = _filter(commands, gate=0.0)
    for t, z in measured:
        f.estimate(t, (z[0] + 0.3, z[1], z[2]) if t > 0.5 else z)
    assert f.rejected == 0 and f.fused == len(measured) - 1


def test_filter_predicts_over_dropped_frames():
    commands, poses, measured = _drive(200)
    f = _filter(commands)
    for t, z in measured[:150]:
        f.estimate(t, z)
    t, z = measured[160]                                         # 9 frames lost: 0.2 s
    stamp, est = f.estimate(t, z)
    assert _error(poses[149], poses[160]) > 0.02                 # the robot moved 2.8 cm
    assert stamp == t and _error(est, poses[160]) < 0.004
    assert f.rejected == 0


def test_filter_fuses_a_late_frame_as_if_it_came_in_order():
    commands, _, measured = _drive(60)
    in_order, shuffled = _filter(commands), _filter(commands)
    for t, z in measured:
        in_order.estimate(t, z)
    late = measured[55]
    for t, z in measured[:55] + measured[56:]:
        shuffled.estimate(t, z)
    stamp, est = shuffled.estimate(*late)                         # 4 frames late
    assert stamp == measured[-1][0]                               # the newest estimate
    assert est == pytest.approx(in_order.latest.pose, abs=1e-12)
    assert shuffled.late == 1
    shuffled.estimate(-200.0, late[1])                            # the clock jumped back
    assert shuffled.latest.pose == late[1] and shuffled.starts == 2   # a restart


def test_filter_drops_a_frame_older_than_everything_kept():
    commands, _, measured = _drive(120)
    f = _filter(commands)
    f.horizon = 0.5
    for t, z in measured:
        f.estimate(t, z)
    before = f.latest
    f.estimate(measured[50][0], measured[50][1])                 # 1.5 s late, kept: 0.5 s
    assert f.latest == before and f.too_late == 1


def test_filter_fuses_a_repeated_frame_once():
    commands, _, measured = _drive(30)
    f = _filter(commands)
    for t, z in measured:
        f.estimate(t, z)
    fused, latest = f.fused, f.latest
    assert f.estimate(*measured[-1]) == (latest.stamp, latest.pose)
    assert f.fused == fused


def test_filter_disabled_is_the_identity():
    f = PoseFilter(DelayPredictor(DELAY, P.wheel_radius, P.wheel_base))
    assert f.estimate(1.0, (0.1, 0.2, 0.3)) == (1.0, (0.1, 0.2, 0.3))
    assert f.latest is None


# -- the hysteresis alone ----------------------------------------------------------------
def test_hysteresis_band_zero_is_the_paper():
    dist = np.linspace(0.05, 0.35, 61)
    for inside in (False, True):
        assert np.array_equal(in_gamma_hysteresis(dist, 0.1, 0.3, inside, 0.0),
                              in_gamma(dist, 0.1, 0.3))


def test_a_pose_jittering_across_the_rim_does_not_toggle_the_latch():
    r, R = np.array([0.1]), np.array([0.3])
    rng = np.random.default_rng(3)
    jitter = R[0] + 0.003 * rng.standard_normal(200)              # 3 mm about the rim
    for band, toggles in ((0.0, None), (0.02, 0)):
        latch = GammaLatch(band)
        flags = [latch.update(bool(in_gamma(d, r[0], R[0])), np.array([d]), r, R)
                 for d in jitter]
        changes = int(np.count_nonzero(np.diff(flags)))
        if toggles is None:
            assert changes > 50                                   # the paper's test chatters
        else:
            assert changes == toggles
    latch = GammaLatch(0.02)
    assert latch.update(True, lambda: np.array([0.295]), r, R) is False   # not deep enough
    assert latch.update(True, lambda: np.array([0.28]), r, R) is True     # entered
    assert latch.update(False, lambda: np.array([0.305]), r, R) is True   # within the band
    assert latch.update(False, lambda: np.array([0.311]), r, R) is False  # left


@pytest.mark.parametrize('band', [0.0, 0.02])
def test_the_latch_at_a_point_is_the_latch_on_its_distances(band):
    zones = Obstacles.from_array(np.array([[0.0, 0.0, 0.1, 0.3], [1.0, 0.0, 0.1, 0.3]]))
    at_point, on_distances = GammaLatch(band), GammaLatch(band)
    for x in np.linspace(0.25, 0.35, 41).tolist() + np.linspace(0.35, 0.2, 31).tolist():
        now = bool(np.any(in_gamma(zones.distances(x, 0.0), zones.r, zones.R)))
        assert at_point.update_at(now, zones, x, 0.0) is on_distances.update(
            now, zones.distances(x, 0.0), zones.r, zones.R)


# -- in the controller -------------------------------------------------------------------
def _controller(**changes) -> VfoController:
    c = VfoController(dataclasses.replace(P, **changes))
    c.set_reference(Lissajous((0.0, 0.0), (0.3, 0.8), (0.4, 0.2)))
    c.set_obstacles(np.array([[0.48, -0.3, 0.1, 0.3]]))
    return c


def test_controller_options_off_are_the_paper():
    paper, off = _controller(), _controller(pose_filter=False, zone_hysteresis=0.0)
    rng = np.random.default_rng(1)
    for k in range(50):
        pose = (0.0 + 0.005 * rng.standard_normal(), -0.2, 0.5)
        assert paper.step(k * PERIOD, *pose).row == off.step(k * PERIOD, *pose).row
    assert len(off.delay.predictor) == 0                 # no history kept


def test_controller_runs_the_law_on_the_estimate_and_keeps_the_measured_pose():
    base = load_experiment(CONFIG / 'experiment1.yaml')
    exp = with_noise_options(base, 0.005, 0.01, True)
    controller = build_controller(exp)
    result = simulate(exp, duration=10.0, controller=controller)
    trace, true = result.trace, result.true_pose
    measured = np.hypot(trace['x'] - true[:, 1], trace['y'] - true[:, 2])
    estimated = np.hypot(trace['x_law'] - true[:, 1], trace['y_law'] - true[:, 2])
    assert 0.004 < np.sqrt(np.mean(measured ** 2)) < 0.01         # the row: the frame
    assert np.sqrt(np.mean(estimated ** 2)) < 0.4 * np.sqrt(np.mean(measured ** 2))
    assert len(controller.delay.predictor) > 0            # the commands it fused
    assert controller.pose_filter.fused > 0.9 * len(true)


def test_experiment_1_under_noise_meets_the_goal_with_the_options():
    """The noise goal of benchmarks/noise.py on experiment 1, with 4 seeds for speed."""
    base = load_experiment(CONFIG / 'experiment1.yaml')
    keys = ('u1_sign_changes_per_s', 'wheel_total_variation', 'final_error_m',
            'min_clearance_m', 'collisions', 'converged')
    seeds = range(1, 5)
    ref = runs_over_seeds(base, seeds, keys)
    noisy = runs_over_seeds(with_noise_options(base, 0.005, 0.01, True), seeds, keys)

    def mean(runs, key):
        return float(np.mean([r[key] for r in runs]))

    for key in ('u1_sign_changes_per_s', 'wheel_total_variation'):
        assert mean(noisy, key) <= 1.5 * mean(ref, key), key
    assert mean(noisy, 'final_error_m') < 0.003
    assert min(r['min_clearance_m'] for r in noisy) >= min(
        r['min_clearance_m'] for r in ref) - 0.005
    assert all(r['collisions'] == 0 and r['converged'] for r in noisy)
    raw = runs_over_seeds(with_noise_options(base, 0.005, 0.01, False), seeds, keys)
    assert mean(raw, 'u1_sign_changes_per_s') > 1.5 * mean(ref, 'u1_sign_changes_per_s')


def test_noise_does_not_toggle_the_freezing_with_the_hysteresis():
    base = load_experiment(CONFIG / 'experiment1.yaml')
    toggles = {}
    for filtered in (False, True):
        exp = with_noise_options(base, 0.005, 0.01, filtered)
        exp = dataclasses.replace(exp, drive=dataclasses.replace(exp.drive, seed=2))
        controller = build_controller(exp)
        frozen = simulate(exp, controller=controller).trace['frozen']
        toggles[filtered] = int(np.count_nonzero(np.diff(frozen)))
    assert toggles[True] == 2 and toggles[False] >= toggles[True]   # one hold, one release
