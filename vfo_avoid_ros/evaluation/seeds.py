"""Measures of one experiment averaged over random realisations (drive seeds).

The chattering measures swing widely from one realisation of the frame losses to the
next, so a comparison of controller options is made on the mean over several seeds; the
minimum clearance is the worst of them.
"""

from __future__ import annotations

import dataclasses
from typing import Dict, Iterable, Sequence

import numpy as np
from vfo_avoid_ros.evaluation.metrics import compute_metrics
from vfo_avoid_ros.plant.experiment import Experiment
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


def mean_over_seeds(experiment: Experiment, seeds: Iterable[int] = range(1, 11),
                    keys: Sequence[str] = OPTION_KEYS) -> Dict[str, float]:
    """Return the mean of each measure over the drive seeds; min clearance: the worst."""
    runs = []
    for seed in seeds:
        exp = dataclasses.replace(experiment,
                                  drive=dataclasses.replace(experiment.drive, seed=seed))
        result = simulate(exp)
        metrics = compute_metrics(result.trace, result.obstacles,
                                  omega_max=exp.controller.omega_wheel_max,
                                  true_pose=result.true_pose, truth=result.truth.as_dict())
        runs.append({k: metrics[k] for k in keys})
    out = {k: float(np.mean([r[k] for r in runs])) for k in keys}
    if 'min_clearance_m' in out:
        out['min_clearance_m'] = float(min(r['min_clearance_m'] for r in runs))
    return out
