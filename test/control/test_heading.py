"""At most half a turn to go (control/heading.py): whole turns off theta_a, nothing else."""

from __future__ import annotations

import math

import numpy as np
import pytest
from vfo_avoid_ros.config.params import ControllerParams
from vfo_avoid_ros.control.controller import VfoController
from vfo_avoid_ros.control.heading import HeadingBound
from vfo_avoid_ros.control.references import Line
from vfo_avoid_ros.control.state_row import FIELD_INDEX
from vfo_avoid_ros.control.vfo import VfoOutput


def _law(e_a: float, theta: float = 0.3, dtheta_a: float = 0.4) -> VfoOutput:
    return VfoOutput(2.0 * e_a + dtheta_a, 0.1, theta + e_a, dtheta_a, e_a, 0.0, 0.1, 0.0,
                     0.1, 0.0)


@pytest.mark.parametrize('e_a', [0.0, 3.0, -3.5, math.pi + 0.49])
def test_within_pi_and_the_band_or_off_the_law_is_unchanged(e_a):
    assert HeadingBound(True).bound(_law(e_a), 2.0) == _law(e_a)
    assert HeadingBound(False).bound(_law(25.0), 2.0) == _law(25.0)


@pytest.mark.parametrize('e_a', [4.0, -4.0, 25.0, -25.0, 3 * math.pi])
def test_whole_turns_come_off_and_u1_follows(e_a):
    out = HeadingBound(True).bound(_law(e_a), 2.0)
    assert abs(out.e_a) <= math.pi
    turns = (e_a - out.e_a) / (2 * math.pi)
    assert turns == pytest.approx(round(turns)) and round(turns) != 0
    assert out.theta_a - out.e_a == pytest.approx(0.3)          # theta unchanged
    assert out.dtheta_a == 0.4 and out.u1 == pytest.approx(2.0 * out.e_a + 0.4)
    assert (out.u2, out.ex, out.h2) == (0.1, 0.1, 0.1)


def test_the_controller_never_has_more_than_half_a_turn_plus_the_band_to_go():
    """A reference at rest, the robot on it, noise: theta_a wanders, e_a stays bounded."""
    rng = np.random.default_rng(5)
    c = VfoController(ControllerParams(bounded_e_a=True))
    c.set_obstacles(np.zeros((0, 4)))
    c.set_reference(Line((0.0, 0.0), 0.0, 0.1, 1.0), start_time=100.0)   # waiting
    e_a = [c.step(0.02 * k, *rng.normal(0.0, 0.002, 2), 0.0).row[FIELD_INDEX['e_a']]
           for k in range(500)]
    assert max(abs(v) for v in e_a) <= math.pi + 0.5
    paper = VfoController(ControllerParams())
    paper.set_obstacles(np.zeros((0, 4)))
    paper.set_reference(Line((0.0, 0.0), 0.0, 0.1, 1.0), start_time=100.0)
    rng = np.random.default_rng(5)
    wound = [paper.step(0.02 * k, *rng.normal(0.0, 0.002, 2), 0.0).row[FIELD_INDEX['e_a']]
             for k in range(500)]
    assert max(abs(v) for v in wound) > 2 * math.pi   # the winding the bound removes
