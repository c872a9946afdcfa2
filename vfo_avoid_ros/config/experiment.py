"""One experiment: the controller, the plant and the scenario it runs, and for how long."""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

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


#: the longest run a file or ``--duration`` may ask for [s]: an hour at 45 Hz is 162,000
#: control steps (tens of MB of trace); longer runs are split into several
MAX_DURATION = 3600.0


def checked_duration(value: Any, name: str = 'duration') -> float:
    """Return ``value`` as a run duration in (0, MAX_DURATION] s; ValueError otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f'{name} must be a number of seconds, got {value!r}')
    seconds = float(value)
    if not (math.isfinite(seconds) and 0.0 < seconds <= MAX_DURATION):
        raise ValueError(f'{name} must be in (0, {MAX_DURATION:g}] s, got {value!r}')
    return seconds


def obstacle_table(scenario: ScenarioParams) -> np.ndarray:
    """Return the scenario's flat obstacle list as an (M, 4) array of rows [x, y, r, R]."""
    return np.asarray(scenario.obstacles, dtype=float).reshape(-1, 4)
