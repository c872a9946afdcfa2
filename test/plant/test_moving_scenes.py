"""Moving obstacles in the plant: the scene's motion, the true clearance, the simulator."""

import dataclasses

import numpy as np
import pytest
from vfo_avoid_ros.config.params import ScenarioParams
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.plant.ground_truth import ClearanceMonitor
from vfo_avoid_ros.plant.obstacle_motion import ObstacleMotion, scene_motion
from vfo_avoid_ros.plant.simulator import build_controller, scene_issues, simulate

CROSSING = 'config/robot_crossing.yaml'


def test_bouncing_obstacles_stay_in_their_box_and_reflect_at_the_walls():
    scenario = ScenarioParams(obstacles=(0.0, 0.0, 0.1, 0.3, 1.0, 0.5, 0.1, 0.3),
                              obstacle_motion='bounce',
                              obstacle_velocities=(0.3, 0.2, -0.25, 0.1),
                              obstacle_box=(-1.0, -0.5, 1.5, 1.0))
    motion = scene_motion(scenario)
    t = np.linspace(0.0, 60.0, 6001)
    x, y, vx, vy = motion.positions(t)
    assert x.min() >= -1.0 and x.max() <= 1.5 and y.min() >= -0.5 and y.max() <= 1.0
    assert np.all(np.abs(np.diff(x, axis=0)) <= 0.3 * 0.01 + 1e-12)   # continuous
    assert set(np.unique(vx[:, 0])) == {-0.3, 0.3}                    # reflected
    # between samples the velocity says where the centre goes
    inner = (np.sign(vx[1:]) == np.sign(vx[:-1])) & (np.sign(vy[1:]) == np.sign(vy[:-1]))
    np.testing.assert_allclose(np.diff(x, axis=0)[inner], (vx[:-1] * 0.01)[inner], atol=1e-12)
    rows = motion.rows(12.3)
    assert rows.shape == (2, 6) and np.all(rows[:, 2:4] == [[0.1, 0.3], [0.1, 0.3]])


@pytest.mark.parametrize('kind', ['crossing', 'head_on'])
def test_crossing_and_head_on_obstacles_are_on_the_row_when_p_d_passes(kind):
    scenario = ScenarioParams(trajectory='line', line_speed=0.2, line_heading=0.5,
                              duration=30.0, obstacles=(1.2, 0.9, 0.1, 0.3),
                              obstacle_motion=kind, obstacle_speed=0.15)
    motion = scene_motion(scenario)
    ref = make_reference(scenario)
    tau = np.hypot(1.2, 0.9) / 0.2 * np.cos(0.5 - np.arctan2(0.9, 1.2))   # closest approach
    x, y, vx, vy = motion.positions(np.float64(tau))
    p = ref.sample(tau)
    assert np.hypot(x[0] - 1.2, y[0] - 0.9) < 0.15 * 0.01 + 1e-9
    tangent = np.array([p.dx, p.dy]) / np.hypot(p.dx, p.dy)
    v = np.array([vx[0], vy[0]])
    assert np.linalg.norm(v) == pytest.approx(0.15)
    if kind == 'crossing':
        assert abs(v @ tangent) < 1e-12
    else:
        assert v @ tangent == pytest.approx(-0.15)


def test_a_static_scene_has_no_motion_and_constant_needs_velocities():
    assert scene_motion(ScenarioParams(obstacles=(1.0, 0.0, 0.1, 0.3))) is None
    with pytest.raises(ValueError):
        ScenarioParams(obstacles=(1.0, 0.0, 0.1, 0.3), obstacle_motion='constant')


def test_true_clearance_follows_the_moving_zone_at_every_drive_step():
    monitor = ClearanceMonitor()
    monitor.set_motion(ObstacleMotion.from_rows(np.array([[-1.0, 0.0, 0.1, 0.3, 1.0, 0.0]])))
    n = 1024
    monitor.observe(0.0, 2.0 / n, np.zeros(n), np.zeros(n))   # a robot at rest at 0
    s = monitor.summary()
    assert s.delta_entries == 1
    assert s.delta_steps == pytest.approx(0.2 / (2.0 / n), abs=2)   # |x_o| <= r for 0.2 s
    assert s.min_clearance == pytest.approx(-0.1, abs=1e-2)
    assert s.first_delta_time == pytest.approx(0.9, abs=2.0 / n)


def test_the_velocity_law_avoids_a_crossing_obstacle_measured_on_the_truth():
    exp = load_experiment(CROSSING)
    result = simulate(exp)
    assert result.motion is not None
    assert result.truth.delta_steps == 0 and result.truth.min_clearance > 0.05
    assert result.trace['in_gamma'].any()   # it did have to avoid


def test_the_scene_check_warns_of_an_obstacle_as_fast_as_the_robot():
    exp = load_experiment(CROSSING)
    top = exp.controller.omega_wheel_max * exp.controller.wheel_radius
    for speed, warned in ((0.5 * top, False), (1.01 * top, True)):
        e = dataclasses.replace(exp, scenario=dataclasses.replace(exp.scenario,
                                                                  obstacle_speed=speed))
        codes = [i.code for i in scene_issues(e, build_controller(e), e.duration)]
        assert ('faster-obstacle' in codes) == warned
