"""The pieces beyond the paper, each on its own: identity while disabled, their effect on."""

from __future__ import annotations

import numpy as np
import pytest
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.advance import AdvanceOutOfD
from vfo_avoid_ros.control.apf import apf_terms, Obstacles
from vfo_avoid_ros.control.predictor import DelayCompensation
from vfo_avoid_ros.control.reference_types import ReferenceSample
from vfo_avoid_ros.control.references import Line
from vfo_avoid_ros.control.sampled import (
    sampled_gain_factor,
    SampledApfLimit,
    SampledThetaARate,
)
from vfo_avoid_ros.control.vfo import vfo_law
from vfo_avoid_ros.control.zones import (
    delta_mask,
    gamma_mask,
    in_d,
    in_delta,
    in_gamma,
    outside_d_mask,
)

OBSTACLES = Obstacles.from_array(np.array([[0.5, 0.0, 0.1, 0.3]]))
IN_GAMMA = (0.5, 0.15)          # 0.15 m from the centre: r < l < R
OUTSIDE = (0.0, 0.5)
P = ControllerParams()


def _ref(x: float = 0.0, y: float = 0.0) -> ReferenceSample:
    return ReferenceSample(x, y, 0.1, 0.0, 0.0, 0.0, 0.0, 1)


# -- zones -----------------------------------------------------------------------------
def test_zone_predicates_partition_the_plane():
    r, R = 0.1, 0.3
    dist = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    assert in_delta(dist, r).tolist() == [True, True, False, False, False]
    assert in_gamma(dist, r, R).tolist() == [False, False, True, False, False]
    assert in_d(dist, R).tolist() == [True, True, True, False, False]
    assert in_d(0.34, R, margin=0.05) and not in_d(0.34, R)
    assert in_gamma(0.2, r, R) and not in_gamma(0.05, r, R)    # floats work too


def test_zone_masks_over_points():
    table = OBSTACLES.as_array()
    x = np.array([0.5, 0.5, 0.0, np.nan])
    y = np.array([0.05, 0.15, 0.5, 0.0])
    assert delta_mask(x, y, table).tolist() == [True, False, False, False]
    assert gamma_mask(x, y, table).tolist() == [False, True, False, False]
    assert outside_d_mask(x, y, table).tolist() == [False, False, True, False]
    assert outside_d_mask(x, y, None).tolist() == [True, True, True, True]


# -- sampled-data APF limit ----------------------------------------------------------------
def test_apf_limit_is_one_when_disabled_or_outside_gamma():
    near = apf_terms(*IN_GAMMA, OBSTACLES)
    far = apf_terms(*OUTSIDE, OBSTACLES)
    assert near.in_gamma and not far.in_gamma
    assert SampledApfLimit(False).u2_factor(0.3, near, 1.0, 1 / 45) == 1.0
    assert SampledApfLimit(True).u2_factor(0.3, far, 1.0, 1 / 45) == 1.0
    on = SampledApfLimit(True).u2_factor(0.3, near, 1.0, 1 / 45)
    assert on == sampled_gain_factor(0.3, near, 1.0, 1 / 45)
    assert 0.0 < on <= 1.0


# -- sampled theta_a rate ----------------------------------------------------------------------
def _law_at(x: float, y: float, theta: float):
    apf = apf_terms(x, y, OBSTACLES)
    return apf, vfo_law(x, y, theta, _ref(), apf, P.k1, P.kp, None, P.h_epsilon)


@pytest.mark.parametrize('enabled, point', [(False, IN_GAMMA), (True, OUTSIDE)])
def test_theta_a_rate_returns_the_law_unchanged_when_off_or_outside_gamma(enabled, point):
    apf, law = _law_at(*point, 2.0)
    out = SampledThetaARate(enabled).refine(law, *point, 2.0, lambda dt: _ref(), apf,
                                            OBSTACLES, P, 1.0)
    assert out is law


def test_theta_a_rate_feeds_forward_the_mean_rate_when_aligned():
    apf, law = _law_at(*IN_GAMMA, 0.0)
    aligned = law.theta_a            # e_a = 0: the rollout follows theta_a
    apf, law = _law_at(*IN_GAMMA, aligned)
    out = SampledThetaARate(True).refine(law, *IN_GAMMA, aligned, lambda dt: _ref(), apf,
                                         OBSTACLES, P, 1.0)
    assert out.dtheta_a != law.dtheta_a
    assert out.u1 == pytest.approx(P.k1 * law.e_a + out.dtheta_a)
    assert (out.u2, out.theta_a) == (law.u2, law.theta_a)


# -- delay compensation ------------------------------------------------------------------
def test_delay_compensation_disabled_is_the_identity():
    hook = DelayCompensation(False, 0.05, P.wheel_radius, P.wheel_base)
    apf = apf_terms(*OUTSIDE, OBSTACLES)
    hook.record(0.0, 5.0, 5.0)
    assert hook.law_inputs(1.0, 1.2, (*OUTSIDE, 0.0), apf, OBSTACLES) == (
        1.0, (*OUTSIDE, 0.0), apf)
    assert len(hook.predictor._times) == 0


def test_delay_compensation_evaluates_at_the_predicted_pose():
    hook = DelayCompensation(True, 0.05, P.wheel_radius, P.wheel_base)
    hook.record(0.0, 5.0, 5.0)                       # straight ahead at 0.13 m/s
    apf = apf_terms(0.0, -0.5, OBSTACLES)
    t_law, pose, terms = hook.law_inputs(0.1, 0.1, (0.0, -0.5, 0.0), apf, OBSTACLES)
    assert t_law == pytest.approx(0.15)
    assert pose[0] == pytest.approx(5.0 * P.wheel_radius * (0.15 - 0.1))   # from t to t_law
    assert terms == apf_terms(pose[0], pose[1], OBSTACLES)


def test_delay_compensation_keeps_the_measured_pose_if_the_prediction_is_in_delta():
    hook = DelayCompensation(True, 0.5, P.wheel_radius, P.wheel_base)
    hook.record(0.0, 10.0, 10.0)                     # 0.26 m/s towards the obstacle
    start = (0.3, 0.0, 0.0)                          # in Gamma; 0.43 m is in Delta
    apf = apf_terms(0.3, 0.0, OBSTACLES)
    t_law, pose, terms = hook.law_inputs(0.5, 0.5, start, apf, OBSTACLES)
    assert (t_law, pose, terms) == (1.0, start, apf)


# -- deadlock-free freezing ------------------------------------------------------------------
def test_advance_is_the_identity_without_obstacles_or_outside_d():
    line = Line((0.0, 0.0), 0.0, 0.1)
    piece = AdvanceOutOfD()
    assert piece.held_time(line, 5.0) == 5.0            # disabled
    piece.obstacles = OBSTACLES
    assert piece.held_time(line, 0.0) == 0.0            # p_d(0) = (0, 0) is outside D
    assert piece.advances == 0


def test_advance_moves_a_held_point_to_the_first_one_outside_d_with_margin():
    line = Line((0.0, 0.0), 0.0, 0.1)                   # through the obstacle's centre
    piece = AdvanceOutOfD()
    piece.obstacles = OBSTACLES
    moved = piece.held_time(line, 5.0)                  # p_d(5) = (0.5, 0): the centre
    x = line.sample(moved).x
    assert x - 0.5 >= 0.3 + piece.margin - 1e-9         # beyond R + margin
    assert x - 0.5 < 0.3 + piece.margin + 0.1 * piece.search_step + 1e-9
    assert piece.advances == 1


def test_advance_holds_the_clearest_point_when_none_clears_the_margin():
    """A reference that ends within the margin of D: its end is held, not the point in D.

    Crossing scene 287 of robot_montecarlo_crossing.yaml: the Lissajous grazes a zone
    1.7 cm deep and ends 3.1 cm out of it; the held point stayed inside D (no point of
    the rest was ``margin`` out) and the robot rested in Gamma, turning to and fro.
    """
    line = Line((0.0, 0.0), 0.0, 0.1, duration=8.3)     # ends at x = 0.83: 3 cm out of R
    piece = AdvanceOutOfD()
    piece.obstacles = OBSTACLES
    assert piece.first_outside(line, 5.0) == 5.0        # nothing margin (5 cm) out of D
    moved = piece.held_time(line, 5.0)                  # p_d(5) = (0.5, 0): the centre
    assert moved == pytest.approx(8.3)
    assert line.sample(moved).x - 0.5 > 0.3             # outside D
    assert piece.advances == 1
    inside = Line((0.0, 0.0), 0.0, 0.1, duration=7.0)   # ends at x = 0.7, inside D
    assert piece.held_time(inside, 5.0) == pytest.approx(7.0)   # the least deep point
    assert piece.clearest(inside, 7.0) == 7.0           # nothing after the end


def _brute_first_outside(piece: AdvanceOutOfD, reference, tau: float) -> float:
    """Search one point at a time, each tested against every obstacle."""
    end = min(reference.duration, tau + piece.search_horizon)
    obs = piece.obstacles
    k = 1
    while tau + k * piece.search_step <= end:
        candidate = tau + k * piece.search_step
        p = reference.sample(candidate)
        if not np.any(np.hypot(p.x - obs.x, p.y - obs.y) < obs.R + piece.margin):
            return candidate
        k += 1
    return tau


@pytest.mark.parametrize('seed', range(6))
def test_advance_search_near_the_path_finds_what_testing_every_obstacle_finds(seed):
    """Thousands of zones along the path: the k-d tree batches change no answer."""
    rng = np.random.default_rng(seed)
    line = Line((0.0, 0.0), rng.uniform(-np.pi, np.pi), 0.1)
    t = rng.uniform(0.0, 60.0, 3000)
    along = np.column_stack([line.sample(ti).x for ti in t]), \
        np.column_stack([line.sample(ti).y for ti in t])
    side = rng.uniform(-0.08, 0.08, (2, t.size))
    r = rng.uniform(0.005, 0.02, t.size)
    table = np.column_stack([along[0][0] + side[0], along[1][0] + side[1], r,
                             r + rng.uniform(0.005, 0.04, t.size)])
    piece = AdvanceOutOfD(search_horizon=30.0)
    piece.obstacles = Obstacles.from_array(table)
    for tau in rng.uniform(0.0, 55.0, 8):
        assert piece.first_outside(line, tau) == _brute_first_outside(piece, line, tau)
