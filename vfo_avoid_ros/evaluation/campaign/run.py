"""One run of a campaign: its experiment simulated and judged on the true pose.

``run_one`` returns the run's results row; ``window_flags`` judges convergence and deadlock
in the window after the robot last left Gamma.
"""

from __future__ import annotations

import time
from typing import Any, Dict, Mapping, Tuple

import numpy as np
from vfo_avoid_ros.control.zones import gamma_mask
from vfo_avoid_ros.evaluation.campaign.results import ROW_METRICS
from vfo_avoid_ros.evaluation.campaign.spec import Campaign, Run
from vfo_avoid_ros.evaluation.metrics import compute_metrics
from vfo_avoid_ros.plant.simulator import SimResult, simulate

#: ||e|| below this within ``CONVERGE_WINDOW`` s of the last exit from Gamma = converged.
CONVERGE_EPS = 0.01
CONVERGE_WINDOW = 20.0
#: a run that ends after this long without leaving Gamma is a deadlock [s]
DEADLOCK_TIME = 10.0


def window_flags(result: SimResult, m: Mapping[str, Any]) -> Tuple[bool, bool, bool]:
    """Return (converged, ends_in_gamma, deadlocked) of a run from its compute_metrics ``m``.

    Converged: the error to the scheduled reference stays below CONVERGE_EPS from a step
    within CONVERGE_WINDOW s of the last exit from Gamma to the end of the run (on the
    true pose). Deadlocked: in Gamma for the last DEADLOCK_TIME seconds.
    """
    truth = result.true_pose
    t = truth[:, 0]
    in_gamma = gamma_mask(truth[:, 1], truth[:, 2], result.obstacles)
    last = int(np.flatnonzero(in_gamma)[-1]) + 1 if in_gamma.any() else 0
    left_gamma = t[min(last, len(t) - 1)] - t[0]
    converged = bool(m['converged'] and m['convergence_time_s'] - left_gamma
                     <= CONVERGE_WINDOW)
    outside = np.flatnonzero(~in_gamma)
    stuck_since = t[outside[-1] + 1] if outside.size and outside[-1] + 1 < len(t) else t[0]
    deadlocked = bool(in_gamma[-1] and t[-1] - stuck_since >= DEADLOCK_TIME)
    return converged, bool(in_gamma[-1]), deadlocked


def run_one(campaign: Campaign, run: Run) -> Dict[str, Any]:
    """Simulate one run and return its results row (every metric from the true pose).

    The metrics are those ``vfo_avoid simulate`` writes to summary.json for the same
    experiment. An exception becomes the row's ``error``.
    """
    t0 = time.perf_counter()
    row: Dict[str, Any] = {'run': run.key, 'scene': run.scene, 'point': run.point,
                           'variant': run.variant, 'varied': campaign.varied[run.point],
                           'campaign_seed': campaign.seed}
    row.update(campaign.points[run.point])
    try:
        experiment = campaign.experiment(run)
        row.update(drive_seed=experiment.drive.seed, controller=experiment.law.controller,
                   freeze_mode=experiment.controller.freeze_mode)
        result = simulate(experiment)
        metrics = compute_metrics(result.trace, result.obstacles,
                                  omega_max=experiment.controller.omega_wheel_max,
                                  true_pose=result.true_pose, truth=result.truth.as_dict(),
                                  robot_radius=experiment.controller.robot_radius)
        converged, ends_in_gamma, deadlocked = window_flags(result, metrics)
        row.update({k: metrics[k] for k in ROW_METRICS})
        row.update(obstacles=len(result.obstacles), converged_in_window=converged,
                   ends_in_gamma=ends_in_gamma, deadlocked=deadlocked,
                   saddle_events=len(result.saddle_events), frames_lost=result.frames_lost,
                   scene_issues=len(result.issues))
    except Exception as err:  # a run that fails is a row, not the end of the campaign
        row['error'] = f'{type(err).__name__}: {err}'
    row['wall_s'] = round(time.perf_counter() - t0, 4)
    return row
