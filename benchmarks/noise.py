"""Camera noise (beyond the paper, part 2): the pose filter and the zone hysteresis.

1. The goal table: experiments 1 and 5 with 22 ms delay, each row the mean over 10 drive
   seeds (frame losses and vision noise; min clearance the worst of the 10), every measure
   on the true pose and the drive-rate ground truth. Rows: the noise-free run of today's
   law (the reference) and with the options on (pose_filter with zone_hysteresis
   0.01 m), then 5 mm / 0.01 rad and 10 mm / 0.02 rad of noise with the options off and
   on (the filter told the camera's noise levels), and at 10 mm the filter left at its
   5 mm defaults. Each goal
   is written with its measured value, its limit and a pass flag. Convergence is
   judged twice: every run converged (true error below 1 cm to the reference as the
   freezing scheduled it, from the last exit from Gamma to the end, as the Monte-Carlo
   judges it) and every run ends within 1 cm of the nominal p_d(t); the second fails
   where deadlock-free freezing has moved a held point forward, which shifts the
   reference ahead in time for good.
2. config/campaigns/noise_sweep.yaml: the noise rows of the fault sweep (its 60 random
   scenes, starts outside every D, x/y noise and heading noise one level at a time) with
   the options off and on.
3. config/campaigns/noise_montecarlo.yaml: the Monte-Carlo campaign's 1000 scenes with
   5 mm / 0.01 rad of noise, options off and on.

The campaigns run on the engine of ``vfo_avoid campaign`` (each can be rerun alone with
that command; their folders go under --campaign-dir).

Run: python -m benchmarks.noise [--jobs 2] [--sweep-scenes 60] [--mc-scenes 1000]
Writes benchmarks/results/noise.json (stamped with evaluation.provenance.stamp).
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

from benchmarks.stamped import CONFIG, result_path, ROOT, write_stamped
import numpy as np
from vfo_avoid_ros.config.experiment import Experiment
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.evaluation.campaign import run_file
from vfo_avoid_ros.evaluation.seeds import runs_over_seeds, with_noise_options

KEYS = ('u1_sign_changes_per_s', 'wheel_total_variation', 'final_error_m',
        'final_error_held_m', 'min_clearance_m', 'collisions', 'converged',
        'gamma_entries', 'time_in_gamma_s', 'rms_error_outside_m')
LEVELS = ((0.005, 0.01), (0.01, 0.02))


def experiment(n: int) -> Experiment:
    return load_experiment(CONFIG / f'experiment{n}.yaml')


def summarise(runs: List[Dict[str, Any]]) -> Dict[str, Any]:
    """Return the mean of each measure; clearance: the worst; collisions: the total."""
    out: Dict[str, Any] = {k: float(np.mean([r[k] for r in runs])) for k in KEYS}
    out['min_clearance_m'] = float(min(r['min_clearance_m'] for r in runs))
    out['collisions'] = int(sum(r['collisions'] for r in runs))
    out['converged'] = int(sum(bool(r['converged']) for r in runs))
    out['final_error_max_m'] = float(max(r['final_error_m'] for r in runs))
    out['final_error_under_1cm'] = int(sum(r['final_error_m'] < 0.01 for r in runs))
    out['seeds'] = len(runs)
    return out


def row_job(args: Tuple[int, float, float, Optional[bool], bool, Sequence[int]]) -> Dict:
    n, xy, theta, filtered, told, seeds = args
    exp = experiment(n)
    if filtered is not None:
        exp = with_noise_options(exp, xy, theta, filtered, told)
    return summarise(runs_over_seeds(exp, seeds, KEYS))


def goals(ref: Dict[str, Any], row: Dict[str, Any], level: float) -> Dict[str, Dict]:
    """Return each goal of the issue with its measured value, limit and pass flag."""
    def goal(value: float, limit: float, ok: bool) -> Dict[str, Any]:
        return {'measured': value, 'limit': limit, 'pass': bool(ok)}

    runs = row['seeds']
    out = {'collisions': goal(row['collisions'], 0, row['collisions'] == 0),
           'converged_runs': goal(row['converged'], runs, row['converged'] == runs),
           'final_error_under_1cm_runs': goal(row['final_error_under_1cm'], runs,
                                              row['final_error_under_1cm'] == runs)}
    if level <= 0.005:
        for key in ('u1_sign_changes_per_s', 'wheel_total_variation'):
            out[key] = goal(row[key] / ref[key], 1.5, row[key] <= 1.5 * ref[key])
            out[key]['unit'] = "ratio to the noise-free run of the paper's law"
        out['final_error_m'] = goal(row['final_error_m'], 0.003, row['final_error_m'] < 0.003)
        limit = ref['min_clearance_m'] - 0.005
        out['min_clearance_m'] = goal(row['min_clearance_m'], limit,
                                      row['min_clearance_m'] >= limit)
    return out


def goal_table(seeds: Sequence[int], jobs: int) -> Dict[str, Any]:
    specs: Dict[str, Tuple] = {}
    for n in (1, 5):
        specs[f"experiment {n}, no noise, the paper's law"] = (n, 0.0, 0.0, None, True)
        specs[f'experiment {n}, no noise, options on'] = (n, 0.0, 0.0, True, True)
        for xy, theta in LEVELS:
            tag = f'experiment {n}, {xy * 1000:g} mm / {theta:g} rad'
            specs[f'{tag}, options off'] = (n, xy, theta, False, True)
            specs[f'{tag}, options on'] = (n, xy, theta, True, True)
        specs[f'experiment {n}, 10 mm / 0.02 rad, options on, filter left at 5 mm'] = (
            n, 0.01, 0.02, True, False)
    with ProcessPoolExecutor(jobs) as pool:
        rows = dict(zip(specs, pool.map(row_job, [(*s, tuple(seeds)) for s in specs.values()]),
                        strict=True))
    for name, (n, xy, _theta, filtered, _) in specs.items():
        if filtered is not None and xy > 0.0:
            ref = rows[f"experiment {n}, no noise, the paper's law"]
            rows[name]['goals'] = goals(ref, rows[name], xy)
            rows[name]['all_goals_met'] = all(g['pass'] for g in rows[name]['goals'].values())
    return rows


def _run(name: str, scenes: int, args: argparse.Namespace) -> Dict[str, Any]:
    return run_file(ROOT / 'config' / 'campaigns' / f'{name}.yaml', args.campaign_dir / name,
                    scenes, args.jobs, overwrite=True).summary


def sweep(scenes: int, args: argparse.Namespace) -> Dict[str, Any]:
    """Return the noise rows of the fault sweep, options off and on."""
    s = _run('noise_sweep', scenes, args)
    return {label: {'collisions': g['collision_steps'],
                    'min_clearance_m': round(g['min_clearance_m'], 4),
                    'converged_fraction': round(g['converged_fraction'], 3),
                    'u1_sign_changes_per_s': round(g['mean_u1_sign_changes_per_s'], 3),
                    'wheel_total_variation': round(g['mean_wheel_total_variation'], 1)}
            for label, g in s['groups'].items()}


def montecarlo(scenes: int, args: argparse.Namespace) -> Dict[str, Any]:
    """Return the noisy Monte-Carlo campaign's totals, options off and on."""
    s = _run('noise_montecarlo', scenes, args)
    out: Dict[str, Any] = {'campaign': 'config/campaigns/noise_montecarlo.yaml',
                           'noise': '5 mm / 0.01 rad', 'seed': s['seed'],
                           'wall_s': round(s['wall_s'], 1),
                           'goal': {'collisions': 0, 'converged_fraction': 0.99}}
    for label, g in s['groups'].items():
        out[label] = {'scenes': g['runs'], 'collisions': g['collision_steps'],
                      'collision_runs': g['collision_runs'],
                      'converged_fraction': round(g['converged_fraction'], 4),
                      'min_clearance_m': round(g['min_clearance_m'], 4),
                      'deadlocks': g['deadlocks'], 'failures': g['failures'],
                      'pass': bool(g['collision_steps'] == 0
                                   and g['converged_fraction'] >= 0.99)}
    out['failures'] = s['failures']
    return out


def print_table(rows: Dict[str, Any]) -> None:
    cols = ('u1_sign_changes_per_s', 'wheel_total_variation', 'final_error_m',
            'min_clearance_m', 'collisions', 'converged', 'gamma_entries')
    print(f'{"run":<62}' + ''.join(f'{c[:18]:>20}' for c in cols) + '  goals')
    for name, row in rows.items():
        met = '' if 'all_goals_met' not in row else (
            'met' if row['all_goals_met'] else 'missed: ' + ', '.join(
                k for k, g in row['goals'].items() if not g['pass']))
        print(f'{name:<62}' + ''.join(f'{row[c]:>20.4g}' for c in cols) + f'  {met}')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, default=10)
    parser.add_argument('--sweep-scenes', type=int, default=60, help='0: no sweep')
    parser.add_argument('--mc-scenes', type=int, default=1000, help='0: no campaign')
    parser.add_argument('--jobs', type=int, default=1, help='worker processes')
    parser.add_argument('--campaign-dir', type=Path, default=ROOT / 'runs' / 'campaigns')
    parser.add_argument('--out', type=Path, default=result_path('noise'))
    args = parser.parse_args()
    results: Dict[str, Any] = {'goal_table': goal_table(range(1, args.seeds + 1), args.jobs)}
    print_table(results['goal_table'])
    if args.sweep_scenes:
        results['fault_sweep'] = sweep(args.sweep_scenes, args)
        for level, row in results['fault_sweep'].items():
            print(f'{level:<40}{row}')
    if args.mc_scenes:
        results['montecarlo'] = montecarlo(args.mc_scenes, args)
        for key in ('options_off', 'options_on'):
            row = results['montecarlo'][key]
            print(f'Monte-Carlo, {key}:', {k: v for k, v in row.items() if k != 'failures'})
    write_stamped(args.out, results)


if __name__ == '__main__':
    main()
