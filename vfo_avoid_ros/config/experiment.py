"""One experiment: the controller, the plant and the scenario it runs, and for how long."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from vfo_avoid_ros.config.drive import DriveParams
from vfo_avoid_ros.config.params import ControllerParams, LawParams, ScenarioParams


@dataclass(frozen=True)
class Experiment:
    """Everything one experiment file holds (one section per node).

    ``law`` (the file's ``law`` section) selects the law the offline simulator runs: the
    paper's VFO + APF by default, or a baseline of ``control.baselines``.
    """

    controller: ControllerParams
    drive: DriveParams
    scenario: ScenarioParams
    duration: float = 30.0
    law: LawParams = LawParams()


def obstacle_table(scenario: ScenarioParams) -> np.ndarray:
    """Return the scenario's flat obstacle list as an (M, 4) array of rows [x, y, r, R]."""
    return np.asarray(scenario.obstacles, dtype=float).reshape(-1, 4)
