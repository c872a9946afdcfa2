"""Head-on approaches under pose noise (issue 23 item 2): the saddle escape applied early.

The mechanism: with the held reference straight behind the obstacle, the robot runs into
the saddle of Remark 4.1 at the rim of Gamma, where the APF's radial stiffness (its
Hessian, ~100 / s) turns millimetres of pose noise into ||h*|| of tenths of m/s. The
paper's detection (||h*|| < saddle_speed for saddle_time) never fires, and the direction
of h*, hence theta_a, flips with the noise between towards and away from the obstacle:
the robot turns on the spot. ``saddle_preempt`` shifts the reference as soon as the
robot is on the saddle's line.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.control.apf import apf_terms, Obstacles
from vfo_avoid_ros.control.saddle import on_saddle_line, PREEMPT_ANGLE, SaddleEscape, STAY_TIME
from vfo_avoid_ros.evaluation.metrics import turns_in_place
from vfo_avoid_ros.plant.simulator import simulate

LINE = 'config/robot_line_obstacle.yaml'     # omega_wheel_max 15 rad/s (0.5 m/s)
TURTLE = 'config/robot_scenes.yaml'          # TurtleBot-class: 0.22 m/s
OPTIONS = {'saddle_preempt': True, 'rest_hold': True, 'bounded_e_a': True,
           'pose_filter': True, 'pose_filter_delay': 0.05}
#: the MTV3 plant and the paper's wheel geometry and limit
MTV3 = {'plant': 'mtv3', 'wheel_radius': 0.026, 'wheel_base': 0.066, 'drive_rate': 512.0,
        'transport_delay': 0.022, 'command_timeout': 0.0}
MTV3_CONTROLLER = {'wheel_radius': 0.026, 'wheel_base': 0.066, 'omega_wheel_max': 10.0}


def test_saddle_line_is_behind_the_obstacle_seen_from_the_reference():
    # reference at (2, 0), obstacle at (1, 0): the line runs on through x < 1
    assert on_saddle_line(0.7, 0.01, 1.0, 0.0, 2.0, 0.0, 0.05)
    assert not on_saddle_line(0.7, 0.08, 1.0, 0.0, 2.0, 0.0, 0.05)    # off the line
    assert not on_saddle_line(1.3, 0.0, 1.0, 0.0, 2.0, 0.0, 0.05)     # on the near side
    assert not on_saddle_line(0.7, 0.0, 1.0, 0.0, 1.0, 0.0, 0.05)     # no line at all


def test_the_noise_at_the_saddle_swamps_the_paper_detection():
    """||h*|| from 2 mm of position noise at the rim saddle is far above saddle_speed."""
    obstacles = Obstacles.from_array(np.array([[1.5, 0.0, 0.1, 0.3]]))
    rng = np.random.default_rng(1)
    held = (1.85, 0.0)
    # the saddle on the line: where e = w (E = 0), found on a fine grid
    xs = np.linspace(1.205, 1.29, 2000)
    E = [held[0] - x - apf_terms(x, 0.0, obstacles).wx for x in xs]
    saddle = xs[int(np.argmin(np.abs(E)))]
    h = []
    for _ in range(200):
        x, y = saddle + rng.normal(0, 0.002), rng.normal(0, 0.002)
        a = apf_terms(x, y, obstacles)
        h.append(np.hypot(held[0] - x - a.wx, held[1] - y - a.wy))
    assert np.median(h) > 10 * 0.01   # saddle_speed 0.01 m/s


def test_preempt_shifts_at_once_on_the_line_and_not_off_it():
    escape = SaddleEscape(preempt=True)
    shift = escape.update(0.0, 1.22, 0.001, True, 0.3, (0, 1.5, 0.0), 1.85, 0.0)
    # at least PREEMPT_ANGLE x ||e||: 0.63 m from the reference, more than the 5 cm offset
    assert np.hypot(*shift) == pytest.approx(PREEMPT_ANGLE * np.hypot(1.85 - 1.22, 0.001))
    assert len(escape.events) == 1
    off = SaddleEscape(preempt=True)
    assert off.update(0.0, 1.22, 0.2, True, 0.3, (0, 1.5, 0.0), 1.85, 0.0) == (0.0, 0.0)
    paper = SaddleEscape()
    assert paper.update(0.0, 1.22, 0.001, True, 0.3, (0, 1.5, 0.0), 1.85, 0.0) == (0.0, 0.0)


def test_preempt_takes_a_stay_in_gamma_for_a_saddle_whatever_h_says():
    escape = SaddleEscape(preempt=True)
    # off the line (20 cm), ||h*|| large (noise): only the stay within 5 cm counts
    for k in range(int(STAY_TIME / 0.02)):
        assert escape.update(0.02 * k, 1.2, 0.2 + 0.001 * (k % 3), True, 0.3,
                             (0, 1.5, 0.0), 1.85, 0.0) == (0.0, 0.0)
    shift = escape.update(STAY_TIME + 0.02, 1.2, 0.2, True, 0.3, (0, 1.5, 0.0), 1.85, 0.0)
    assert np.hypot(*shift) > escape.offset
    moving = SaddleEscape(preempt=True)   # a robot going round is not staying
    for k in range(int(2 * STAY_TIME / 0.02)):
        a = 0.05 * 0.02 * k / 0.3   # 5 cm/s along a 0.3 m circle round the obstacle
        assert moving.update(0.02 * k, 1.5 - 0.3 * np.cos(a), 0.3 * np.sin(a) + 0.2, True,
                             0.3, (0, 1.5, 0.0), 1.85, 0.0) == (0.0, 0.0)


def _run(path, seed, noise, speed, controller=None, drive=None):
    e = load_experiment(path)
    e = dataclasses.replace(
        e, duration=3.0 / speed + 15.0,   # the Path, then 15 s to arrive
        controller=dataclasses.replace(e.controller, **(controller or {})),
        drive=dataclasses.replace(e.drive, seed=seed, pose_noise_xy=noise,
                                  pose_noise_theta=2.0 * noise, **(drive or {})),
        scenario=dataclasses.replace(e.scenario, line_speed=speed, duration=3.0 / speed))
    r = simulate(e)
    t, x, y, theta = r.true_pose.T
    return turns_in_place(t, x, y, theta), float(np.hypot(x[-1] - 3.0, y[-1])), r


@pytest.mark.parametrize('path, speed', [(LINE, 0.05), (LINE, 0.1), (LINE, 0.2),
                                         (TURTLE, 0.1)])
@pytest.mark.parametrize('noise', [0.002, 0.005])
def test_head_on_with_noise_at_most_one_turn_and_ends_within_1cm(path, speed, noise):
    for seed in (1, 2):
        turns, end, r = _run(path, seed, noise, speed, OPTIONS)
        assert turns <= 1.0 and end <= 0.01
        assert r.truth.delta_entries == 0 and len(r.saddle_events) >= 1


def test_head_on_on_the_mtv3_plant():
    for seed in (1, 2):
        turns, end, r = _run(LINE, seed, 0.005, 0.1, dict(OPTIONS, **MTV3_CONTROLLER), MTV3)
        assert turns <= 1.0 and end <= 0.01 and r.truth.delta_entries == 0


def test_the_paper_law_turns_on_the_spot_at_the_same_scene():
    """What the options remove (issue 23: 8-14 turns): the paper's law, the same runs."""
    paper = {'saddle_preempt': False, 'rest_hold': False}
    turns = [_run(TURTLE, seed, 0.005, 0.1, paper)[0] for seed in (1, 2)]
    assert max(turns) > 2.0
