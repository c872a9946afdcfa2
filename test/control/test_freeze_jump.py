"""Jump mode tracks p_d(t) after a moved-forward held point is released (issue 23 item 5).

With deadlock-free freezing the point held on entry into Gamma is moved forward to
q_d(tau_f) out of every D. In ``jump`` the release must not shift the reference clock:
the moved point stays held until p_d(t) reaches it, then q_d = p_d(t) with no offset.
``resume`` keeps its pause (its reference is a time-shifted p_d by design).
"""

import dataclasses

import numpy as np
import pytest
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.experiment import Experiment
from vfo_avoid_ros.config.params import ControllerParams, ScenarioParams
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.freeze import ReferenceSchedule
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.plant.simulator import simulate

#: a circle of radius 0.5 m at 0.1 rad/s (0.05 m/s, period 63 s): slow enough that the
#: robot goes round the obstacle and leaves Gamma long before p_d(t) gets past it
CIRCLE = ScenarioParams(trajectory='circle', amplitude=(0.5, 0.0), frequency=(0.1, 0.0))
#: the obstacle sits on p_d(10 s): the circle runs through its zone D (A1 violated)
T_OBSTACLE = 10.0


def _circle_scene(mode: str) -> tuple:
    reference = make_reference(CIRCLE, 60.0)
    p = reference.sample(T_OBSTACLE)
    obstacle = np.array([[p.x, p.y, 0.1, 0.3]])
    schedule = ReferenceSchedule(reference, 0.0, mode)
    schedule.advance.obstacles = Obstacles.from_array(obstacle)
    return reference, schedule, obstacle


@pytest.mark.parametrize('mode', ['jump', 'resume'])
def test_a_release_before_the_moved_point_keeps_it_in_jump_and_skips_to_it_in_resume(mode):
    reference, schedule, _ = _circle_scene(mode)
    t_in = T_OBSTACLE - 0.5                   # p_d(t_in) lies inside D
    schedule(t_in - 0.1, False)
    held = schedule(t_in, True)
    tau_f = schedule.moved_point_time
    assert held.frozen and tau_f is not None and tau_f > t_in + 0.5
    ref_f = reference.sample(tau_f)
    assert (held.sample.x, held.sample.y) == (ref_f.x, ref_f.y)
    t_out = t_in + 1.0                        # released well before p_d reaches tau_f
    released = schedule(t_out, False)
    if mode == 'jump':
        assert released.frozen and released.sample == held.sample   # still the moved point
        assert released.tau == pytest.approx(t_out)                 # no pause
        later = schedule(tau_f + 0.01, False)                        # p_d(t) passed it
        assert not later.frozen and later.tau == pytest.approx(tau_f + 0.01)
        assert later.sample == reference.sample(tau_f + 0.01)
        assert schedule.reference_time(30.0) == pytest.approx(30.0)  # no offset left
    else:
        assert not released.frozen and released.tau == pytest.approx(tau_f)
        # resume's clock skipped to the moved point: its offset is by design
        assert schedule.reference_time(30.0) == pytest.approx(30.0 + tau_f - t_out)


def test_reentering_gamma_while_waiting_keeps_the_same_moved_point():
    _, schedule, _ = _circle_scene('jump')
    first = schedule(T_OBSTACLE - 0.5, True).sample
    assert schedule(T_OBSTACLE, False).sample == first
    assert schedule(T_OBSTACLE + 0.2, True).sample == first
    assert schedule(T_OBSTACLE + 0.4, False).sample == first


def _circle_run(mode: str, duration: float = 30.0):
    reference, _, obstacle = _circle_scene(mode)
    start = reference.sample(0.0)
    scenario = dataclasses.replace(CIRCLE, obstacles=tuple(obstacle.ravel()))
    exp = Experiment(ControllerParams(freeze_mode=mode, advance_out_of_d=True),
                     DriveParams(initial_pose=(start.x, start.y, start.theta)), scenario,
                     duration=duration)
    return simulate(exp)


@pytest.mark.parametrize('mode', ['jump', 'none'])
def test_on_a_circle_through_d_the_robot_converges_to_p_d_of_t(mode):
    """The nominal error (to p_d(t) itself) goes to ~0 once the moved point is released."""
    result = _circle_run(mode)
    tr = result.trace
    nominal = np.hypot(tr['x'] - tr['xd_nominal'], tr['y'] - tr['yd_nominal'])
    late = tr['t'] > 26.0                     # past the obstacle, before it comes back
    assert np.max(nominal[late]) < 5e-3
    assert result.truth.delta_entries == 0
    if mode == 'jump':
        held = (tr['frozen'] == 1.0) & (tr['in_gamma'] == 0.0)
        assert held.any()                     # the release case happened: held outside Gamma
        assert np.max(np.hypot(tr['ex'], tr['ey'])[late]) < 5e-3
