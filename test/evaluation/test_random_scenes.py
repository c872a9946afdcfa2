"""Random scenes of campaigns: reproducible from (seed, index), and they satisfy A1 and A3."""

import numpy as np
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.control.scene import check_scene
from vfo_avoid_ros.control.zones import in_d
from vfo_avoid_ros.evaluation.random_scenes import crossing_experiment, scene_experiment


def test_scenes_are_reproducible_and_satisfy_a1_a3():
    for k in range(30):
        a, b = scene_experiment(5, k), scene_experiment(5, k)
        assert a == b
        obstacles = Obstacles.from_array(np.asarray(a.scenario.obstacles).reshape(-1, 4))
        assert 1 <= len(obstacles) <= 10
        issues = check_scene(obstacles, make_reference(a.scenario), a.drive.initial_pose,
                             horizon=a.duration)
        assert not [i for i in issues if i.code in ('A1', 'A3') or i.level == 'error']
    assert scene_experiment(5, 0) != scene_experiment(5, 1)
    assert scene_experiment(5, 0) != scene_experiment(6, 0)
    assert {scene_experiment(5, k).controller.freeze_mode for k in range(3)} == \
        {'none', 'jump', 'resume'}


def test_a_crossing_scene_puts_an_obstacle_on_the_reference():
    for k in range(6):
        exp = crossing_experiment(2, k)
        assert exp == crossing_experiment(2, k)
        rows = np.asarray(exp.scenario.obstacles).reshape(-1, 4)
        ref = make_reference(exp.scenario)
        x, y, r, R = rows[0]
        t = np.linspace(0.0, 20.0, 2001)
        samples = [ref.sample(float(s)) for s in t]
        dist = np.array([np.hypot(p.x - x, p.y - y) for p in samples])
        assert in_d(dist, r, R).any()   # A1 violated by the first obstacle
        assert exp.controller.freeze_mode == ('jump', 'resume')[k % 2]


def _rows(exp):
    return np.asarray(exp.scenario.obstacles).reshape(-1, 4)


def test_a_crossing_scene_never_starts_within_an_obstacles_r():
    """The obstacle put on the reference may fall on the start: the start is drawn again.

    So may the random scene's own start (behind an obstacle, often inside its D): a start
    within any R is drawn again, one outside every R is the random scene's.
    """
    redrawn = 0
    for k in range(300):
        exp = crossing_experiment(232, k, max_obstacles=6)
        rows = _rows(exp)
        x, y = exp.drive.initial_pose[:2]
        assert np.all(np.hypot(rows[:, 0] - x, rows[:, 1] - y) > rows[:, 3]), k
        own = scene_experiment(232, k, max_obstacles=6, duration=40.0).drive.initial_pose
        inside = np.any(np.hypot(rows[:, 0] - own[0], rows[:, 1] - own[1]) <= rows[:, 3])
        assert (exp.drive.initial_pose != own) == inside, k
        redrawn += inside
    assert redrawn > 0


def test_a_finite_reference_ends_at_rest_off_every_zone_d():
    """reference_duration ends the reference at rest; the robot can arrive at its end."""
    for k in range(100):
        for exp in (scene_experiment(3, k, duration=70.0, reference_duration=40.0),
                    crossing_experiment(3, k, duration=70.0, reference_duration=40.0)):
            ref = make_reference(exp.scenario)
            assert exp.scenario.duration == 40.0
            end = ref.sample(40.0)
            assert ref.sample(60.0).x == end.x and ref.sample(60.0).y == end.y
            rows = _rows(exp)
            assert np.all(np.hypot(rows[:, 0] - end.x, rows[:, 1] - end.y) > rows[:, 3]), k
    # the default stays periodic and the scenes of older campaigns unchanged
    assert scene_experiment(3, 0).scenario.duration == np.inf


def test_a_reference_ramp_slows_the_scene_to_its_rest_off_every_zone_d():
    """reference_ramp: the same end time, the speed falling to 0 over the last seconds."""
    for k in range(20):
        for exp in (scene_experiment(3, k, duration=70.0, reference_duration=40.0,
                                     reference_ramp=4.0),
                    crossing_experiment(3, k, duration=70.0, reference_duration=40.0,
                                        reference_ramp=4.0)):
            assert exp.scenario.end_ramp == 4.0
            ref = make_reference(exp.scenario)
            speeds = [np.hypot(ref.sample(t).dx, ref.sample(t).dy)
                      for t in np.linspace(36.0, 40.0, 41)]
            assert speeds[-1] == 0.0 and speeds[-2] < 1e-2 * speeds[0], k
            end = ref.sample(40.0)
            rows = _rows(exp)
            assert np.all(np.hypot(rows[:, 0] - end.x, rows[:, 1] - end.y) > rows[:, 3]), k
