"""Closed-loop behaviour of the offline simulator (paper Sec. 4 and 5)."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.experiment import Experiment
from vfo_avoid_ros.config.params import ControllerParams, ScenarioParams
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.controller_types import Controller
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.control.scene import check_scene
from vfo_avoid_ros.evaluation.metrics import compute_metrics
from vfo_avoid_ros.evaluation.random_scenes import random_experiment
from vfo_avoid_ros.plant.simulator import build_controller, simulate

CONFIG = Path(__file__).resolve().parents[2] / 'config'
REFERENCES = [('lissajous', (0.3, 0.8), (0.4, 0.2)), ('circle', (0.5, 0.0), (0.3, 0.0)),
              ('figure_eight', (0.6, 0.3), (0.2, 0.0)), ('line', (0.0, 0.0), (0.0, 0.0))]


def free_experiment(traj, amp, freq, direction, ideal_limits):
    wmax = 1e6 if ideal_limits else 10.0
    return Experiment(
        ControllerParams(omega_wheel_max=wmax),
        DriveParams(initial_pose=(0.1, -0.2, 0.5)),
        ScenarioParams(trajectory=traj, amplitude=amp, frequency=freq, direction=direction,
                       line_speed=0.1), duration=40.0)


@pytest.mark.parametrize('direction', [1, -1])
@pytest.mark.parametrize('traj,amp,freq', REFERENCES)
def test_obstacle_free_tracking_ideal_drive(traj, amp, freq, direction):
    """With no delay and no limits, ||e|| -> 0 to 1e-4 m and e_theta -> 0 (Sec. 4)."""
    result = simulate(free_experiment(traj, amp, freq, direction, True), ideal=True)
    e = np.hypot(result.trace['ex'], result.trace['ey'])
    assert e[-1] < 1e-4
    assert abs(result.trace['e_theta'][-1]) < 1e-2
    assert np.all(np.isfinite(result.trace['omega_R_cmd']))


@pytest.mark.parametrize('direction', [1, -1])
@pytest.mark.parametrize('traj,amp,freq', REFERENCES)
def test_obstacle_free_tracking_mtv3_drive(traj, amp, freq, direction):
    """Through the MTV3 drive (22 ms delay, 1 % loss, PI loops, 10 rad/s) it still converges."""
    result = simulate(free_experiment(traj, amp, freq, direction, False))
    tr = result.trace
    e = np.hypot(tr['ex'], tr['ey'])
    assert e[-1] < 5e-3 and np.max(e[-45:]) < 5e-3
    assert abs(tr['e_theta'][-1]) < 0.05
    assert np.max(np.abs(tr['omega_R_cmd'])) <= 10.0 + 1e-9


def test_finite_reference_ends_at_rest_without_spinning():
    exp = dataclasses.replace(free_experiment('line', (0, 0), (0, 0), 1, False),
                              scenario=ScenarioParams(trajectory='line', line_speed=0.1,
                                                      duration=5.0), duration=20.0)
    tr = simulate(exp).trace
    late = tr['t'] > 15.0
    assert np.all(tr['omega_R_cmd'][late] == 0.0) and np.all(tr['omega_L_cmd'][late] == 0.0)
    assert np.all(np.hypot(tr['ex'][late], tr['ey'][late]) < 0.01)
    assert np.all(np.isfinite(tr['theta_a']))


def test_two_hundred_random_scenes_never_enter_delta():
    """A1 and A3 hold, starts outside Delta, the paper's 22 ms delay: no sample in Delta."""
    rng = np.random.default_rng(2024)
    collisions, scenes, in_gamma = 0, 0, 0
    for k in range(200):
        mode = ('none', 'jump', 'resume')[k % 3]
        exp = random_experiment(rng, max_obstacles=3, duration=20.0, freeze_mode=mode)
        obstacles = Obstacles.from_array(np.asarray(exp.scenario.obstacles).reshape(-1, 4))
        issues = check_scene(obstacles, make_reference(exp.scenario), horizon=20.0)
        assert not [i for i in issues if i.code in ('A1', 'A3')]
        result = simulate(exp)
        truth = result.true_pose
        dist = np.hypot(truth[:, 1, None] - obstacles.x, truth[:, 2, None] - obstacles.y)
        collisions += int(np.sum(dist <= obstacles.r))
        in_gamma += int(np.any((dist > obstacles.r) & (dist < obstacles.R)))
        scenes += 1
    assert scenes == 200 and collisions == 0
    assert in_gamma >= 50  # the test exercises avoidance, not just free tracking


def test_experiment1_avoids_and_converges():
    exp = load_experiment(CONFIG / 'experiment1.yaml')
    result = simulate(exp)
    m = compute_metrics(result.trace, result.obstacles, omega_max=10.0)
    assert m['collisions'] == 0 and m['min_clearance_m'] > 0.0
    assert m['gamma_entries'] >= 1 and m['time_in_gamma_s'] > 1.0
    assert m['final_error_m'] < 0.01
    assert m['wheel_limit_violations'] == 0


def test_simulation_is_deterministic():
    exp = load_experiment(CONFIG / 'experiment1.yaml')
    a, b = simulate(exp, 5.0), simulate(exp, 5.0)
    assert np.array_equal(a.trace['omega_R_cmd'], b.trace['omega_R_cmd'])
    assert math.isclose(a.trace['x'][-1], b.trace['x'][-1])


@pytest.mark.parametrize('law', ['vfo', 'vfo_stop', 'kanayama'])
def test_every_law_is_a_controller_the_simulator_drives(law):
    exp = load_experiment(CONFIG / 'experiment3.yaml')
    exp = dataclasses.replace(exp, law=dataclasses.replace(exp.law, controller=law))
    controller = build_controller(exp, 5.0)
    assert isinstance(controller, Controller)
    assert len(controller.obstacles) == 2 and controller.schedule is not None
    result = simulate(exp, duration=5.0, controller=controller)
    assert len(result.trace['t']) == len(result.true_pose) > 200
    assert result.saddle_events == list(controller.saddle_events)
    if law != 'vfo':   # no APF: never a saddle escape
        assert controller.saddle_events == ()


def test_a_controller_without_a_reference_is_refused():
    exp = load_experiment(CONFIG / 'experiment1.yaml')
    with pytest.raises(ValueError, match='no reference'):
        simulate(exp, duration=1.0, controller=VfoController(exp.controller))
