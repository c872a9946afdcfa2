"""The run every ROS benchmark measures: experiment 1's file, its rates and its loads."""

from __future__ import annotations

import math
from typing import Any, Dict, Optional, Tuple

from benchmarks import scenes
from benchmarks.stamped import CONFIG as CONFIGS
import numpy as np
from scipy.spatial import cKDTree
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.control.scene import check_reference, overlapping_pairs
from vfo_avoid_ros.control.state_row import FIELD_INDEX

CONFIG = CONFIGS / 'experiment1.yaml'
EXPERIMENT = load_experiment(CONFIG)
REFERENCE = make_reference(EXPERIMENT.scenario)
RATE = EXPERIMENT.controller.control_rate          # 45 Hz: control and vision
PERIOD = 1.0 / RATE
SEC = 1_000_000_000
#: wall-clock seconds of poses discarded between "ready" and the measuring window
WARM_UP = 1.0
#: warm-up of the graph runs [s]: discovery between their six processes goes on after the
#: controller answers, and a reader matched late stalls its writer (the recorder matching
#: the emulator's topics 2-3 s after start held the pose stream for 0.27 s)
GRAPH_WARM_UP = 6.0
#: how long a node process may take to answer (start-up, 10,000 obstacles prepared) [s]
READY_TIMEOUT = 120.0
#: the nodes of the experiment file, by name
NODES = ('scenario', 'vfo_controller', 'mtv3_emulator', 'recorder')
STOPPED, T, X, Y, IN_DELTA = (FIELD_INDEX[k] for k in ('stopped', 't', 'x', 'y', 'in_delta'))


def rounded(value: Optional[float], digits: int = 3) -> Optional[float]:
    """Round a measure for the JSON file; None for a missing or non-finite one."""
    return None if value is None or not math.isfinite(value) else round(float(value), digits)


def obstacle_load(count: int) -> np.ndarray:
    """Experiment 1's obstacle and count - 1 small ones packed round its path (A1, A3)."""
    return scenes.obstacle_load(EXPERIMENT, count)


def field_summary(count: int) -> Dict[str, Any]:
    """Describe the large obstacle load: how it is made and that A1 and A3 hold."""
    table = obstacle_load(count)
    obstacles = Obstacles.from_array(table)
    centres = table[1:, :2]
    spacing = float(np.min(cKDTree(centres).query(centres, k=2)[0][:, 1])) if count > 2 \
        else None
    return {'obstacles': count, 'made_by': 'plant.random_scenes.obstacle_field: experiment '
            "1's obstacle, then a square grid of small zones packed round the reference "
            'path, the cells nearest the path first',
            'small_r_m': rounded(table[1:, 2].min()) if count > 1 else None,
            'small_R_m': rounded(table[1:, 3].min()) if count > 1 else None,
            'grid_spacing_m': rounded(spacing, 4),
            'A3_overlapping_pairs': int(len(overlapping_pairs(obstacles))),
            'A1_issues_60s': len(check_reference(obstacles, REFERENCE, 60.0)),
            'nearest_zone_to_path_m': rounded(float(np.min(
                cKDTree(REFERENCE.positions(np.arange(0.0, 60.0, 0.01))).query(table[:, :2])[0]
                - table[:, 3])), 4)}


def probe_pose(k: int) -> Tuple[float, float, float]:
    """Pose k of the probe: round obstacle 1 in its Gamma (the APF and A2 at work)."""
    a = 0.05 * k
    return 0.48 + 0.28 * math.cos(a), -0.3 + 0.28 * math.sin(a), 2.24 + 0.02 * k
