"""Delay compensation on experiment 5: 22 ms and 60 ms delay, with and without it.

Also with the sampled-data limit of the APF gain (core.vfo.sampled_gain_factor), alone
and together with the compensation. Each row is the mean over 10 frame-loss realisations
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

from vfo_avoid_ros.core.experiment import load_experiment
from vfo_avoid_ros.core.metrics import compute_metrics
from vfo_avoid_ros.core.simulator import simulate

ROOT = Path(__file__).resolve().parents[1]
KEYS = ('min_clearance_m', 'peak_w_norm', 'u1_sign_changes_per_s', 'wheel_total_variation',
        'rms_error_outside_m', 'final_error_m')


def run_once(delay: float, compensate: bool, limit: bool, seed: int) -> dict:
    base = load_experiment(ROOT / 'config' / 'experiment5.yaml')
    exp = dataclasses.replace(
        base, drive=dataclasses.replace(base.drive, transport_delay=delay, seed=seed),
        controller=dataclasses.replace(base.controller, delay_compensation=compensate,
                                       expected_delay=delay, sampled_apf_limit=limit))
    result = simulate(exp)
    m = compute_metrics(result.trace, result.obstacles, omega_max=40.0)
    return {k: m[k] for k in KEYS}


def run(delay: float, compensate: bool, limit: bool = False, seeds: int = 10) -> dict:
    """Means over ``seeds`` realisations of the frame losses (the chattering measures
    are sensitive: one run alone can mislead); the min clearance is the worst one."""
    runs = [run_once(delay, compensate, limit, seed) for seed in range(1, seeds + 1)]
    out = {k: float(np.mean([r[k] for r in runs])) for k in KEYS}
    out['min_clearance_m'] = float(min(r['min_clearance_m'] for r in runs))
    return out


def main() -> None:
    rows = {f'{int(d * 1000)} ms, {"with" if c else "without"} compensation': run(d, c)
            for d in (0.022, 0.06) for c in (False, True)}
    for d in (0.022, 0.06):
        rows[f'{int(d * 1000)} ms, sampled-data limit only'] = run(d, False, True)
        rows[f'{int(d * 1000)} ms, compensation + sampled-data limit'] = run(d, True, True)
    print(f'{"run":<44}' + ''.join(f'{k:>24}' for k in KEYS))
    for label, row in rows.items():
        print(f'{label:<44}' + ''.join(f'{row[k]:>24.4g}' for k in KEYS))
    (ROOT / 'benchmarks' / 'beyond.json').write_text(json.dumps(rows, indent=2) + '\n')


if __name__ == '__main__':
    main()
