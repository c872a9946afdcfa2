"""Moving obstacles in the law: the zones over time, dw/dt, d(theta_a)/dt, the held point."""

import math

from law_rig import closed_loop, Ramp
import numpy as np
import pytest
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.apf import apf_terms, Obstacles
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.freeze import ReferenceSchedule
from vfo_avoid_ros.control.moving import MovingObstacles, split_rows
from vfo_avoid_ros.control.state_row import FIELD_INDEX
from vfo_avoid_ros.control.vfo import vfo_law


def _run(controller, pose, steps, dt, sub=4):
    return closed_loop(controller, pose, steps, dt, sub)


def test_rows_of_4_or_6_columns_and_the_zones_at_t():
    table, velocity = split_rows(np.array([[1.0, 2.0, 0.1, 0.3]]))
    assert velocity.tolist() == [[0.0, 0.0]]
    motion = MovingObstacles.from_rows(np.array([[1.0, 2.0, 0.1, 0.3, 0.5, -0.25]]), t0=2.0)
    at = motion.at(4.0)
    assert (at.x[0], at.y[0], at.r[0], at.R[0]) == (2.0, 1.5, 0.1, 0.3)
    assert motion.rows(4.0)[0].tolist() == [2.0, 1.5, 0.1, 0.3, 0.5, -0.25]
    with pytest.raises(ValueError):
        split_rows(np.zeros((1, 5)))
    with pytest.raises(ValueError):
        split_rows(np.array([[1.0, 2.0, 0.1, 0.3, np.nan, 0.0]]))


def test_a_static_list_is_the_same_zones_at_every_time():
    motion = MovingObstacles.from_rows(np.array([[1.0, 2.0, 0.1, 0.3, 0.0, 0.0]]), t0=3.0)
    assert not motion.moving and motion.velocity is None
    assert motion.at(0.0) is motion.at(100.0) is motion.obstacles
    off = MovingObstacles.from_rows(np.array([[1.0, 2.0, 0.1, 0.3, 1.0, 0.0]]),
                                    use_velocity=False)
    assert off.velocity is None and off.at(10.0).x[0] == 1.0


@pytest.mark.parametrize('vx, vy', [(0.2, 0.0), (-0.1, 0.3), (0.0, -0.25)])
def test_dw_dt_matches_differences_of_w_over_time(vx, vy):
    motion = MovingObstacles.from_rows(np.array([[0.5, 0.1, 0.1, 0.4, vx, vy]]))
    x, y, t, h = 0.3, 0.25, 0.2, 1e-6

    def w(tt):
        terms = apf_terms(x, y, motion.at(tt))
        return np.array([terms.wx, terms.wy])

    terms = apf_terms(x, y, motion.at(t), motion.velocity)
    assert terms.in_gamma
    fd = (w(t + h) - w(t - h)) / (2 * h)
    assert np.allclose([terms.wtx, terms.wty], fd, rtol=1e-5, atol=1e-7)
    assert np.hypot(*fd) > 0.01   # a real term, not zero on both sides
    static = apf_terms(x, y, motion.at(t))
    assert (static.wtx, static.wty) == (0.0, 0.0)


def _crossing_controller(use_velocity=True):
    c = VfoController(ControllerParams(omega_wheel_max=1e9, saddle_escape=False,
                                       freeze_mode='none', obstacle_velocity=use_velocity))
    c.set_reference(Ramp(0.15))
    # crosses the ramp downwards: the robot passes through its Gamma while it moves
    c.set_obstacles(np.array([[0.75, 0.5, 0.1, 0.3, 0.0, -0.12]]), 0.0)
    return c


def test_exact_dtheta_a_with_moving_zones_matches_finite_difference_of_the_whole_law():
    c = _crossing_controller()
    dt = 1 / 1000
    rows = _run(c, (-0.2, 0.2, 1.0), 8000, dt)
    theta_a, d = rows[:, FIELD_INDEX['theta_a']], rows[:, FIELD_INDEX['dtheta_a']]
    gamma = rows[:, FIELD_INDEX['in_gamma']] > 0
    assert gamma.sum() > 500
    # along the run (zero-order hold: O(u1 dt) apart in Gamma), as the static test does
    fd = np.gradient(theta_a, dt)
    err = np.abs(fd[5:-5] - d[5:-5])
    assert np.max(err) < 0.05 * (1 + np.max(np.abs(d)))
    # at each state in Gamma: theta_a of the whole law (APF at the zones of t + s, the
    # reference at t + s, p moved by s p') differenced in s, with and without dw/dt
    x, y, th, u2 = (rows[:, FIELD_INDEX[k]] for k in ('x_law', 'y_law', 'theta_law', 'u2'))
    p, ramp, h = c.params, Ramp(0.15), 1e-6

    def law(k, s, apf=None):
        t = rows[k, 0] + s
        xs, ys = x[k] + s * u2[k] * math.cos(th[k]), y[k] + s * u2[k] * math.sin(th[k])
        terms = apf_terms(xs, ys, c.motion.at(t), c.motion.velocity) if apf is None else apf
        return vfo_law(xs, ys, th[k], ramp.sample(t), terms, p.k1, p.kp, theta_a[k - 1],
                       p.h_epsilon)

    rel, rel_without = [], []
    for k in np.flatnonzero(gamma)[1::25]:
        exact = law(k, 0.0)
        assert exact.dtheta_a == pytest.approx(d[k], rel=1e-12, abs=1e-12)   # the row
        diff = (law(k, h).theta_a - law(k, -h).theta_a) / (2 * h)
        apf = apf_terms(x[k], y[k], c.motion.at(rows[k, 0]), c.motion.velocity)
        without = law(k, 0.0, apf._replace(wtx=0.0, wty=0.0)).dtheta_a
        scale = 1.0 + abs(diff)
        rel.append(abs(exact.dtheta_a - diff) / scale)
        rel_without.append(abs(without - diff) / scale)
    assert max(rel) < 1e-5
    assert np.median(rel_without) > 1e-2   # the term is needed: without it the law is off


def test_zero_velocities_and_four_columns_give_bit_identical_runs():
    runs = []
    for rows in (np.array([[0.6, 0.05, 0.1, 0.3]]), np.array([[0.6, 0.05, 0.1, 0.3, 0.0, 0.0]]),
                 Obstacles.from_array(np.array([[0.6, 0.05, 0.1, 0.3]]))):
        c = VfoController(ControllerParams())
        c.set_reference(Ramp(0.15))
        c.set_obstacles(rows, 5.0)
        runs.append(_run(c, (-0.2, 0.2, 1.0), 800, 1 / 45))
    assert np.array_equal(runs[0], runs[1], equal_nan=True)
    assert np.array_equal(runs[0], runs[2], equal_nan=True)


def test_obstacle_velocity_off_treats_the_list_as_static_at_its_positions():
    moving, static = _crossing_controller(True), _crossing_controller(False)
    assert static.motion.velocity is None and moving.motion.velocity is not None
    a = _run(moving, (-0.2, 0.2, 1.0), 6000, 1 / 1000)
    b = _run(static, (-0.2, 0.2, 1.0), 6000, 1 / 1000)
    assert not np.array_equal(a, b, equal_nan=True)


def _held_schedule():
    s = ReferenceSchedule(Ramp(0.1), 0.0, 'jump')
    s.advance.obstacles = Obstacles.from_array(np.array([[5.0, 5.0, 0.1, 0.3]]))  # far away
    s(0.0, False)
    held = s(2.0, True).sample           # frozen at p_d(2) = (0.2, 0)
    assert (held.x, held.y) == (pytest.approx(0.2), 0.0)
    return s


def test_a_moving_zone_that_covers_the_held_point_moves_it_forward_out_of_every_d():
    s = _held_schedule()
    # an obstacle has moved onto the held point: its D (R = 0.3, + 5 cm margin) holds it
    s.advance.obstacles = Obstacles.from_array(np.array([[0.25, 0.05, 0.1, 0.3]]))
    out = s(2.1, True, zones_move=True)
    assert out.frozen and out.sample.x > 0.2
    assert math.hypot(out.sample.x - 0.25, out.sample.y - 0.05) >= 0.35 - 1e-9
    assert not s.advance.inside_d(out.sample)
    assert (out.sample.dx, out.sample.dy) == (0.0, 0.0)   # still at rest
    # released before p_d(t) reaches the moved point, jump mode keeps holding it
    after = s(2.2, False, zones_move=True)
    assert after.frozen and after.sample.x == out.sample.x


def test_static_zones_do_not_retest_the_held_point():
    s = _held_schedule()
    s.advance.obstacles = Obstacles.from_array(np.array([[0.25, 0.05, 0.1, 0.3]]))
    assert s(2.1, True).sample.x == pytest.approx(0.2)   # the paper's A2: held where taken


def test_the_controller_moves_the_held_point_when_a_moving_obstacle_reaches_it():
    c = VfoController(ControllerParams(saddle_escape=False))   # jump, deadlock-free freezing
    c.set_reference(Ramp(0.1))
    # the robot sits in Gamma of a static obstacle A; B comes down onto the held point
    c.set_obstacles(np.array([[0.0, -0.25, 0.1, 0.3, 0.0, 0.0],
                              [0.5, 3.0, 0.1, 0.3, 0.0, -0.5]]), 0.0)
    frozen = FIELD_INDEX['frozen']
    first = c.step(5.0, 0.0, 0.0, 0.0).row
    assert first[frozen] == 1.0
    held = FIELD_INDEX['xd_held']
    assert first[held] == pytest.approx(0.5)
    later = [c.step(5.0 + k / 45, 0.0, 0.0, 0.0).row for k in range(1, 90)]
    moved = [row[held] for row in later]
    assert max(moved) > 0.5 + 0.3
    assert all(b >= a for a, b in zip(moved, moved[1:]))   # never backwards
