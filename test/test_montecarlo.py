"""Monte-Carlo campaigns: reproducible scenes that satisfy the assumptions."""

import numpy as np
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.control.scene import check_scene
from vfo_avoid_ros.evaluation.montecarlo import (
    evaluate,
    run_campaign,
    scene_experiment,
    with_drive,
)


def test_scenes_are_reproducible_and_satisfy_a1_a3():
    for k in range(30):
        a, b = scene_experiment(5, k), scene_experiment(5, k)
        assert a == b
        obstacles = Obstacles.from_array(np.asarray(a.scenario.obstacles).reshape(-1, 4))
        assert 1 <= len(obstacles) <= 10
        issues = check_scene(obstacles, make_reference(a.scenario), a.drive.initial_pose,
                             horizon=a.duration)
        assert not [i for i in issues if i.code in ('A1', 'A3') or i.level == 'error']
    assert {scene_experiment(5, k).controller.freeze_mode for k in range(3)} == \
        {'none', 'jump', 'resume'}


def test_small_campaign_has_no_collision_and_converges():
    report = run_campaign(12, seed=3, duration=40.0)
    assert report.scenes == 12 and report.collisions == 0
    assert report.converged_fraction == 1.0 and report.failures() == []


def test_a_failure_is_reported_with_its_seed():
    """A dead radio link (every frame lost) fails; the failure names its scene."""
    report = run_campaign(3, seed=4, duration=30.0, modify=with_drive(frame_loss=1.0))
    failures = report.failures()
    assert failures and {'seed', 'index'} <= set(failures[0])
    again = evaluate(with_drive(frame_loss=1.0)(
        scene_experiment(failures[0]['seed'], failures[0]['index'], duration=30.0)),
        failures[0]['seed'], failures[0]['index'])
    assert again.converged == failures[0]['converged']
