"""control.footprint: the robot's radius inflates the obstacles; the metrics see the hull."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.control.footprint import inflate
from vfo_avoid_ros.evaluation.metrics import compute_metrics
from vfo_avoid_ros.plant.simulator import build_controller, simulate

CONFIG = Path(__file__).resolve().parents[2] / 'config'
TABLE = np.array([[0.5, 0.0, 0.1, 0.3], [3.0, 3.0, 0.2, 0.5]])


def test_inflate_grows_r_and_R_and_leaves_a_point_robot_alone():
    assert inflate(TABLE, 0.0) is TABLE   # the paper's experiments, bit for bit
    grown = inflate(TABLE, 0.105)
    np.testing.assert_allclose(grown[:, 2:], TABLE[:, 2:] + 0.105)
    np.testing.assert_array_equal(grown[:, :2], TABLE[:, :2])
    np.testing.assert_array_equal(TABLE[:, 2], [0.1, 0.2])   # the input is not changed
    with pytest.raises(ValueError, match='robot_radius'):
        inflate(TABLE, -0.01)


def test_the_law_avoids_the_inflated_obstacle_and_the_metrics_report_the_hull():
    exp = load_experiment(CONFIG / 'experiment1.yaml')
    wide = dataclasses.replace(exp, controller=dataclasses.replace(exp.controller,
                                                                   robot_radius=0.05))
    obstacle = exp.scenario.obstacles
    assert build_controller(wide).obstacles.r[0] == pytest.approx(obstacle[2] + 0.05)
    assert build_controller(wide).obstacles.R[0] == pytest.approx(obstacle[3] + 0.05)
    runs = {}
    for label, e in (('point', exp), ('wide', wide)):
        result = simulate(e, 12.0)
        runs[label] = compute_metrics(result.trace, result.obstacles, true_pose=result.true_pose,
                                      truth=result.truth.as_dict(),
                                      robot_radius=e.controller.robot_radius)
    point, wide_m = runs['point'], runs['wide']
    assert point['min_clearance_hull_m'] == point['min_clearance_m']
    assert wide_m['min_clearance_hull_m'] == pytest.approx(wide_m['min_clearance_m'] - 0.05)
    # the centre keeps farther from the true obstacle, the hull stays out of it
    assert wide_m['min_clearance_m'] > point['min_clearance_m'] + 0.03
    assert wide_m['min_clearance_hull_m'] > 0.0
