"""Delay compensation on experiment 5: 22 ms and 60 ms delay, with and without it.

Also with the two sampled-data options (the APF gain limit, control.sampled.sampled_gain_factor,
and the mean theta_a rate, control.sampled.SampledThetaARate), alone and with the
compensation. Each row is the mean over 10 frame-loss realisations
(drive seeds 1-10); min clearance is the worst of the 10.

Prints a table and writes benchmarks/beyond.json: min clearance, peak ||w||, chattering
(sign changes of u1 per second, total variation of the wheel commands), RMS tracking
error outside D and final error. Run: python benchmarks/beyond.py
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from vfo_avoid_ros.conversion.params_file import load_experiment
from vfo_avoid_ros.evaluation.metrics import compute_metrics
from vfo_avoid_ros.plant.simulator import simulate

ROOT = Path(__file__).resolve().parents[1]
KEYS = ('min_clearance_m', 'peak_w_norm', 'u1_sign_changes_per_s', 'wheel_total_variation',
        'rms_error_outside_m', 'final_error_m')


def run_once(delay: float, compensate: bool, limit: bool, rate: bool, seed: int) -> dict:
    base = load_experiment(ROOT / 'config' / 'experiment5.yaml')
    exp = dataclasses.replace(
        base, drive=dataclasses.replace(base.drive, transport_delay=delay, seed=seed),
        controller=dataclasses.replace(base.controller, delay_compensation=compensate,
                                       expected_delay=delay, sampled_apf_limit=limit,
                                       sampled_theta_a_rate=rate))
    result = simulate(exp)
    m = compute_metrics(result.trace, result.obstacles, omega_max=40.0)
    return {k: m[k] for k in KEYS}


def run(delay: float, compensate: bool, limit: bool = False, rate: bool = False,
        seeds: int = 10) -> dict:
    """Return the means over ``seeds`` realisations of the frame losses.

    The chattering measures are sensitive: one run alone can mislead. The min clearance is
    the worst one.
    """
    runs = [run_once(delay, compensate, limit, rate, seed) for seed in range(1, seeds + 1)]
    out = {k: float(np.mean([r[k] for r in runs])) for k in KEYS}
    out['min_clearance_m'] = float(min(r['min_clearance_m'] for r in runs))
    return out


def label(delay: float, compensate: bool, limit: bool, rate: bool) -> str:
    """Return a row name such as '60 ms, compensation + sampled theta_a rate'."""
    parts = [name for name, on in (('compensation', compensate), ('sampled-data limit', limit),
                                   ('sampled theta_a rate', rate)) if on]
    return f'{int(delay * 1000)} ms, ' + (' + '.join(parts) if parts else "the paper's law")


def main() -> None:
    variants = [  # (delay, compensation, sampled-data limit, sampled theta_a rate)
        (0.022, False, False, False), (0.022, True, False, False),
        (0.06, False, False, False), (0.06, True, False, False),
        (0.022, False, True, False), (0.06, True, True, False),
        (0.022, False, False, True), (0.06, True, False, True)]
    rows = {label(*v): run(*v) for v in variants}
    print(f'{"run":<52}' + ''.join(f'{k:>24}' for k in KEYS))
    for name, row in rows.items():
        print(f'{name:<52}' + ''.join(f'{row[k]:>24.4g}' for k in KEYS))
    (ROOT / 'benchmarks' / 'beyond.json').write_text(json.dumps(rows, indent=2) + '\n')


if __name__ == '__main__':
    main()
