"""The obstacle loads the benchmarks put on the controller: one idea, one helper."""

from __future__ import annotations

import numpy as np
from vfo_avoid_ros.config.experiment import Experiment, obstacle_table
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.evaluation.random_scenes import obstacle_field


def obstacle_load(experiment: Experiment, count: int) -> np.ndarray:
    """Return the experiment's first obstacle and count - 1 small ones packed round its path.

    The small ones (plant.random_scenes.obstacle_field) keep A1 and A3, the cells nearest
    the reference path first: the densest field the law is specified for.
    """
    first = obstacle_table(experiment.scenario)[:1]
    if count <= 1:
        return first
    return obstacle_field(make_reference(experiment.scenario), count - 1, 60.0, keep=first,
                          start=experiment.drive.initial_pose)
