"""Measures of one experiment averaged over random realisations (drive seeds).

The chattering measures swing widely from one realisation of the frame losses to the
next, so a comparison of controller options is made on the mean over several seeds; the
minimum clearance is the worst of them.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Dict, Iterable, List, Sequence

import numpy as np
from vfo_avoid_ros.config.experiment import Experiment
from vfo_avoid_ros.evaluation.metrics import compute_metrics
from vfo_avoid_ros.plant.simulator import simulate

#: the measures compared across controller options
OPTION_KEYS = ('min_clearance_m', 'peak_w_norm', 'u1_sign_changes_per_s',
               'wheel_total_variation', 'rms_error_outside_m', 'final_error_m')


def with_delay_options(experiment: Experiment, delay: float, compensation: bool = False,
                       apf_limit: bool = False, theta_a_rate: bool = False) -> Experiment:
    """Return the experiment at transport delay ``delay`` with the options beyond the paper.

    The delay compensation, when on, assumes the true delay.
    """
    return dataclasses.replace(
        experiment, drive=dataclasses.replace(experiment.drive, transport_delay=delay),
        controller=dataclasses.replace(
            experiment.controller, delay_compensation=compensation, expected_delay=delay,
            sampled_apf_limit=apf_limit, sampled_theta_a_rate=theta_a_rate))


#: the zone hysteresis that goes with the pose filter in the noise comparisons [m]
NOISE_HYSTERESIS = 0.01


def with_noise_options(experiment: Experiment, noise_xy: float, noise_theta: float,
                       filtered: bool, filter_noise: bool = True) -> Experiment:
    """Return the experiment with vision noise and, if ``filtered``, the options against it.

    The options are the pose filter and a zone hysteresis of NOISE_HYSTERESIS. With
    ``filter_noise`` the filter is told the camera's noise levels (where non-zero);
    otherwise it keeps its defaults.
    """
    controller = experiment.controller
    if filtered:
        told = {}
        if filter_noise and noise_xy > 0.0:
            told['pose_filter_noise_xy'] = noise_xy
        if filter_noise and noise_theta > 0.0:
            told['pose_filter_noise_theta'] = noise_theta
        controller = dataclasses.replace(controller, pose_filter=True,
                                         zone_hysteresis=NOISE_HYSTERESIS, **told)
    return dataclasses.replace(
        experiment, controller=controller, drive=dataclasses.replace(
            experiment.drive, pose_noise_xy=noise_xy, pose_noise_theta=noise_theta))


def runs_over_seeds(experiment: Experiment, seeds: Iterable[int] = range(1, 11),
                    keys: Sequence[str] = OPTION_KEYS) -> List[Dict[str, Any]]:
    """Return the measures of each drive seed's run, on the ground truth."""
    runs = []
    for seed in seeds:
        exp = dataclasses.replace(experiment,
                                  drive=dataclasses.replace(experiment.drive, seed=seed))
        result = simulate(exp)
        metrics = compute_metrics(result.trace, result.obstacles,
                                  omega_max=exp.controller.omega_wheel_max,
                                  true_pose=result.true_pose, truth=result.truth.as_dict(),
                                  robot_radius=exp.controller.robot_radius)
        runs.append({k: metrics[k] for k in keys})
    return runs


def mean_over_seeds(experiment: Experiment, seeds: Iterable[int] = range(1, 11),
                    keys: Sequence[str] = OPTION_KEYS) -> Dict[str, float]:
    """Return the mean of each measure over the drive seeds; min clearance: the worst."""
    runs = runs_over_seeds(experiment, seeds, keys)
    out = {k: float(np.mean([r[k] for r in runs])) for k in keys}
    if 'min_clearance_m' in out:
        out['min_clearance_m'] = float(min(r['min_clearance_m'] for r in runs))
    return out
