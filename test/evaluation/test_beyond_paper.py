"""Beyond the paper: the delay predictor and deadlock-free freezing."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.control.apf import apf_terms, Obstacles
from vfo_avoid_ros.control.kinematics import integrate_unicycle
from vfo_avoid_ros.control.predictor import DelayPredictor
from vfo_avoid_ros.control.sampled import sampled_gain_factor
from vfo_avoid_ros.control.scene import check_scene
from vfo_avoid_ros.control.wheels import wheels_to_unicycle
from vfo_avoid_ros.evaluation.seeds import mean_over_seeds, OPTION_KEYS, with_delay_options
from vfo_avoid_ros.plant.simulator import build_controller, simulate

CONFIG = Path(__file__).resolve().parents[2] / 'config'


def test_predictor_rolls_the_pose_through_commands_in_flight():
    """Against an ideal drive that applies each command exactly ``delay`` after sending."""
    delay, r, b = 0.05, 0.026, 0.066
    pred = DelayPredictor(delay, r, b)
    commands = [(0.00, 5.0, 5.0), (0.02, 8.0, 4.0), (0.04, -3.0, 6.0), (0.06, 2.0, 2.0)]
    for t, wr, wl in commands:
        pred.record(t, wr, wl)
    # reference: piecewise exact integration over the times each command acts
    pose, t = (0.1, 0.2, 0.3), 0.03
    t_act = 0.06 + delay
    acts = [(c[0] + delay, c[1], c[2]) for c in commands] + [(math.inf, 0, 0)]
    x, y, th = pose
    for (t0, wr, wl), (t1, _, _) in zip(acts[:-1], acts[1:]):
        lo, hi = max(t0, t), min(t1, t_act)
        if hi > lo:
            u1, u2 = wheels_to_unicycle(wr, wl, r, b)
            x, y, th = integrate_unicycle(x, y, th, u1, u2, hi - lo)
    assert pred.predict(t, pose, t_act) == pytest.approx((x, y, th), abs=1e-12)
    # nothing in flight: the pose stays
    assert DelayPredictor(delay, r, b).predict(0.0, pose, 0.1) == pose


def test_delay_compensation_reduces_the_close_approach_at_60ms():
    base = load_experiment(CONFIG / 'experiment5.yaml')
    clearance = {}
    for comp in (False, True):
        exp = dataclasses.replace(
            base, drive=dataclasses.replace(base.drive, transport_delay=0.06),
            controller=dataclasses.replace(base.controller, delay_compensation=comp,
                                           expected_delay=0.06))
        result = simulate(exp)
        truth, obs = result.true_pose, result.obstacles
        gap = np.hypot(truth[:, 1, None] - obs[:, 0], truth[:, 2, None] - obs[:, 1]) - obs[:, 2]
        clearance[comp] = gap.min()
    assert clearance[True] > clearance[False] + 0.02


def test_deadlock_scene_is_reported_and_escaped():
    exp = load_experiment(CONFIG / 'deadlock.yaml')
    controller = build_controller(exp)
    issues = check_scene(controller.obstacles, controller.schedule.reference, horizon=36.0)
    assert [i.code for i in issues] == ['A1']
    ends = {}
    for advance in (False, True):
        e = dataclasses.replace(exp, controller=dataclasses.replace(
            exp.controller, advance_out_of_d=advance))
        tr = simulate(e, 30.0).trace   # 30 s: before the reference comes back (33 s)
        ends[advance] = (tr['in_gamma'][-1], np.hypot(tr['x'][-1] - tr['xd_nominal'][-1],
                                                      tr['y'][-1] - tr['yd_nominal'][-1]),
                         np.mean(tr['in_gamma']))
    stuck, escaped = ends[False], ends[True]
    assert stuck[0] == 1.0 and stuck[2] > 0.8       # rests in Gamma for the rest of the run
    assert escaped[0] == 0.0 and escaped[1] < 0.01 and escaped[2] < 0.2  # on p_d(t) itself


def test_advance_has_no_effect_when_the_reference_keeps_clear_of_every_zone():
    exp = load_experiment(CONFIG / 'experiment1.yaml')  # reference 7.4 cm outside R
    runs = [simulate(dataclasses.replace(exp, controller=dataclasses.replace(
        exp.controller, advance_out_of_d=a)), 20.0).trace for a in (False, True)]
    assert np.array_equal(runs[0]['omega_R_cmd'], runs[1]['omega_R_cmd'])


def test_sampled_gain_limit_caps_the_one_sample_gain():
    obs = Obstacles.from_array(np.array([[0.0, 0.0, 0.1, 0.3]]))
    near = apf_terms(0.105, 0.0, obs)             # stiff: V'' is huge next to r
    theta = 0.0                                    # heading along the gradient
    gain = (1.0 / 45.0) * 1.0 * (1.0 + near.hxx)
    assert gain > 1.0
    assert sampled_gain_factor(theta, near, 1.0, 1.0 / 45.0) == pytest.approx(1.0 / gain)
    far = apf_terms(0.29, 0.0, obs)                # soft: the law is untouched
    assert sampled_gain_factor(theta, far, 1.0, 1.0 / 45.0) == 1.0


def _over_seeds(delay: float, compensation: bool = False, apf_limit: bool = False,
                theta_a_rate: bool = False) -> dict:
    base = load_experiment(CONFIG / 'experiment5.yaml')
    return mean_over_seeds(with_delay_options(base, delay, compensation, apf_limit,
                                              theta_a_rate))


def test_compensation_at_60ms_beats_the_paper_at_22ms_on_clearance_w_and_error():
    """Experiment 5, means over 10 frame-loss realisations (benchmarks/beyond.py).

    Chattering is not asserted: averaged over seeds, compensation (with or without the
    sampled-data limit) at 60 ms still chatters more than the paper's law at 22 ms.
    """
    paper = _over_seeds(0.022)
    for ours in (_over_seeds(0.06, True), _over_seeds(0.06, True, True)):
        assert ours['min_clearance_m'] > paper['min_clearance_m']
        assert ours['peak_w_norm'] < paper['peak_w_norm']
        assert ours['rms_error_outside_m'] < paper['rms_error_outside_m']
        assert ours['final_error_m'] < paper['final_error_m']


def _step_with(option: bool, theta: float, x: float = 0.325, y: float = -0.105):
    from vfo_avoid_ros.config.params import ControllerParams
    from vfo_avoid_ros.control.controller import VfoController
    from vfo_avoid_ros.control.references import Lissajous

    c = VfoController(ControllerParams(sampled_theta_a_rate=option))
    c.set_reference(Lissajous((0.0, 0.0), (0.3, 0.8), (0.4, 0.2)))
    c.set_obstacles(np.array([[0.48, -0.3, 0.1, 0.3]]))
    return c.step(0.0, x, y, theta)


def test_sampled_theta_a_rate_acts_only_when_aligned_in_gamma():
    theta_a = _step_with(False, 2.0).row[11]
    aligned = (_step_with(False, theta_a), _step_with(True, theta_a))
    assert aligned[0].row[23] == 1.0 and aligned[0].row[13] != aligned[1].row[13]
    misaligned = (_step_with(False, theta_a + 1.0), _step_with(True, theta_a + 1.0))
    assert misaligned[0].row == misaligned[1].row        # |e_a| > max_theta_a_step
    outside = (_step_with(False, 0.3, 0.0, 0.3), _step_with(True, 0.3, 0.0, 0.3))
    assert outside[0].row[23] == 0.0 and outside[0].row == outside[1].row


def test_compensation_with_sampled_rate_at_60ms_beats_the_paper_at_22ms():
    """Check the goal of the delay-compensation work: at least as good on every measure.

    On experiment 5, means over 10 frame-loss realisations (benchmarks/beyond.py).
    """
    paper = _over_seeds(0.022)
    ours = _over_seeds(0.06, True, theta_a_rate=True)
    assert ours['min_clearance_m'] >= paper['min_clearance_m']
    for key in OPTION_KEYS[1:]:                                  # smaller is better for the rest
        assert ours[key] <= paper[key], key
