"""Monte-Carlo robustness of the controller in the offline simulator (issue: robustness).

A thin wrapper around three campaign files, run by the same engine as
``vfo_avoid campaign`` (each can be rerun alone with that command):

1. config/campaigns/montecarlo.yaml: random scenes (1 to 10 obstacles satisfying A3,
   references satisfying A1, starts outside Delta, freeze modes cycling none/jump/resume)
   with the paper's 22 ms delay and 1 % frame loss: collisions, converged fraction,
   failures as seed files.
2. config/campaigns/fault_sweep.yaml: transport delay, frame loss, pose noise, pose
   latency, dropped pose frames, one at a time; min clearance and convergence per level.
3. config/campaigns/deadlocks.yaml: deadlocks with and without deadlock-free freezing on
   scenes that violate A1.

Run: python -m benchmarks.montecarlo [--scenes 1000] [--sweep-scenes 60]
     [--deadlock-scenes 100] [--workers N] [--campaign-dir runs/campaigns]
Writes benchmarks/results/montecarlo.json, and each campaign's folder (results.csv, summary.json,
figures, seed files) under --campaign-dir. The seeds are the campaign files' (1, 2, 3).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, Dict, Optional

from benchmarks.stamped import CONFIG, result_path, ROOT, write_stamped
from vfo_avoid_ros.evaluation.campaign import run_file

CAMPAIGNS = CONFIG / 'campaigns'


def _run(name: str, scenes: int, args: argparse.Namespace) -> Dict[str, Any]:
    """Run config/campaigns/NAME.yaml afresh into campaign_dir/NAME; return its summary."""
    return run_file(CAMPAIGNS / f'{name}.yaml', args.campaign_dir / name, scenes,
                    args.workers, overwrite=True).summary


def campaign(scenes: int, args: argparse.Namespace) -> Dict[str, Any]:
    s = _run('montecarlo', scenes, args)
    totals = s['totals']
    return {'montecarlo_scenes': totals['runs'],
            'montecarlo_collisions': totals['collision_steps'],
            'montecarlo_converged_fraction': round(totals['converged_fraction'], 4),
            'montecarlo_min_clearance_m': round(totals['min_clearance_m'], 4),
            'montecarlo_deadlocks': totals['deadlocks'],
            'montecarlo_failures': s['failures'], 'montecarlo_seed': s['seed'],
            'montecarlo_wall_s': round(s['wall_s'], 1),
            'montecarlo_campaign': 'config/campaigns/montecarlo.yaml'}


def sweep(scenes: int, args: argparse.Namespace) -> Dict[str, Any]:
    s = _run('fault_sweep', scenes, args)
    return {label: {'collisions': g['collision_steps'],
                    'min_clearance_m': round(g['min_clearance_m'], 4),
                    'converged_fraction': round(g['converged_fraction'], 3)}
            for label, g in s['groups'].items()}


def deadlocks(scenes: int, args: argparse.Namespace) -> Dict[str, Any]:
    s = _run('deadlocks', scenes, args)
    return {label: {'scenes': g['runs'], 'deadlocks': g['deadlocks'],
                    'collisions': g['collision_steps'],
                    'converged_fraction': round(g['converged_fraction'], 3)}
            for label, g in s['groups'].items()}


def guarantee(scenes: int, args: argparse.Namespace) -> Dict[str, Any]:
    """Run config/campaigns/guarantee.yaml: 1,000 runs, starts in Gamma, omega_max 10/40."""
    s = _run('guarantee', scenes, args)
    totals = s['totals']
    return {'runs': totals['runs'], 'collision_steps': totals['collision_steps'],
            'min_clearance_m': round(totals['min_clearance_m'], 4),
            'converged_fraction': round(totals['converged_fraction'], 4),
            'deadlocks': totals['deadlocks'], 'failures': s['failures'],
            'groups': {label: {'runs': g['runs'], 'collision_steps': g['collision_steps'],
                               'min_clearance_m': round(g['min_clearance_m'], 4),
                               'converged_fraction': round(g['converged_fraction'], 4)}
                       for label, g in s['groups'].items()},
            'campaign': 'config/campaigns/guarantee.yaml'}


def main(argv: Optional[list] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenes', type=int, default=1000)
    parser.add_argument('--sweep-scenes', type=int, default=60)
    parser.add_argument('--deadlock-scenes', type=int, default=100)
    parser.add_argument('--guarantee-scenes', type=int, default=500,
                        help='scenes of the guarantee campaign (each run at 2 wheel limits)')
    parser.add_argument('--workers', type=int, help='local processes (default: every core)')
    parser.add_argument('--campaign-dir', type=Path, default=ROOT / 'runs' / 'campaigns')
    parser.add_argument('--out', type=Path, default=result_path('montecarlo'))
    parser.add_argument('--only-deadlocks', action='store_true',
                        help='rerun only the deadlock count and update montecarlo.json')
    args = parser.parse_args(argv)
    path = args.out
    if args.only_deadlocks:
        results = json.loads(path.read_text())
        results['deadlock_free_freezing'] = deadlocks(args.deadlock_scenes, args)
        print(results['deadlock_free_freezing'])
        write_stamped(path, results)
        return
    results = campaign(args.scenes, args)
    results['fault_sweep'] = sweep(args.sweep_scenes, args)
    results['deadlock_free_freezing'] = deadlocks(args.deadlock_scenes, args)
    results['guarantee'] = guarantee(args.guarantee_scenes, args)
    print(f'guarantee: {results["guarantee"]["runs"]} runs, '
          f'{results["guarantee"]["collision_steps"]} collision steps, converged '
          f'{results["guarantee"]["converged_fraction"]:.4f}')
    print(f'scenes {results["montecarlo_scenes"]}  collisions '
          f'{results["montecarlo_collisions"]}  converged '
          f'{results["montecarlo_converged_fraction"]:.3f}  min clearance '
          f'{results["montecarlo_min_clearance_m"]} m  failures '
          f'{len(results["montecarlo_failures"])}')
    print(f'{"fault level":<26}{"collisions":>11}{"min clear [m]":>15}{"converged":>11}')
    for level, row in results['fault_sweep'].items():
        print(f'{level:<26}{row["collisions"]:>11}{row["min_clearance_m"]:>15}'
              f'{row["converged_fraction"]:>11}')
    for key, row in results['deadlock_free_freezing'].items():
        print(f'A1 violated, {key} deadlock-free freezing: {row}')
    results['campaign_dir'] = str(args.campaign_dir)
    write_stamped(path, results)


if __name__ == '__main__':
    main()
