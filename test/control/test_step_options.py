"""The step reads its options and zones afresh: set_params and set_obstacles act at once.

The step asks a stateless option's hook only while its ControllerParams flag is on, a
static list is known by MovingObstacles.moving (decided when the list is made) and the
row's nominal p_d(t) is the schedule's own sample when that runs at the same time: none
of these may keep the answer of an earlier configuration.
"""

from __future__ import annotations

import dataclasses

from law_rig import closed_loop, Ramp
import numpy as np
import pytest
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.apf import apf_terms, Obstacles, ZERO_TERMS
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.state_row import FIELD_INDEX

ROWS = np.array([[0.6, 0.05, 0.1, 0.3]])
START = (-0.2, 0.2, 1.0)
OPTIONS = ('sampled_apf_limit', 'sampled_theta_a_rate', 'bounded_e_a', 'delay_compensation',
           'pose_filter')


def _controller(params: ControllerParams) -> VfoController:
    c = VfoController(params)
    c.set_reference(Ramp(0.15))
    c.set_obstacles(ROWS)
    return c


def _run(c: VfoController, steps: int = 400) -> np.ndarray:
    return closed_loop(c, START, steps, 1 / 45, 4)


@pytest.mark.parametrize('option', OPTIONS)
def test_an_option_switched_on_by_set_params_acts_as_if_on_from_the_start(option):
    on = dataclasses.replace(ControllerParams(), **{option: True})
    switched = _controller(ControllerParams())
    switched.set_params(on)
    assert np.array_equal(_run(switched), _run(_controller(on)), equal_nan=True)


def test_options_switched_off_again_give_the_paper_law():
    on = dataclasses.replace(ControllerParams(), **dict.fromkeys(OPTIONS, True))
    paper = _run(_controller(ControllerParams()))
    assert not np.array_equal(_run(_controller(on)), paper, equal_nan=True)
    switched = _controller(on)
    switched.set_params(ControllerParams())
    assert np.array_equal(_run(switched), paper, equal_nan=True)


def test_a_static_list_after_a_moving_one_is_static_and_back():
    moving = np.array([[0.6, 0.05, 0.1, 0.3, 0.0, -0.1]])
    c = _controller(ControllerParams())
    c.set_obstacles(moving)
    assert c.motion.moving and c.motion.velocity is not None
    c.set_obstacles(ROWS)
    assert not c.motion.moving and c.motion.velocity is None
    assert np.array_equal(_run(c), _run(_controller(ControllerParams())), equal_nan=True)
    c.set_obstacles(moving)
    assert c.motion.moving


def test_the_nominal_reference_is_p_d_t_whether_held_or_not():
    c = _controller(ControllerParams(freeze_mode='jump'))
    rows = _run(c, 800)
    frozen = rows[:, FIELD_INDEX['frozen']] == 1.0
    assert frozen.any() and (~frozen).any()
    t = rows[:, FIELD_INDEX['t']]
    expected = [Ramp(0.15).sample(tk) for tk in t]
    assert rows[:, FIELD_INDEX['xd_nominal']].tolist() == [s.x for s in expected]
    assert rows[:, FIELD_INDEX['yd_nominal']].tolist() == [s.y for s in expected]


def test_an_empty_list_has_no_apf_anywhere():
    empty = Obstacles.empty()
    for x, y in ((0.0, 0.0), (5.0, -3.0), (1e9, 1e9), (0.0, 0.0)):
        assert apf_terms(x, y, empty) == ZERO_TERMS
        assert empty.near(x, y) == ()
