"""Monte-Carlo robustness of the controller in the offline simulator (issue: robustness).

1. A campaign of random scenes (1 to 10 obstacles satisfying A3, references satisfying
   A1, starts outside Delta, freeze modes cycling none/jump/resume) with the paper's
   22 ms delay and 1 % frame loss: collisions, converged fraction, failures as seeds.
2. Fault sweeps: transport delay, frame loss, pose noise, pose latency, dropped pose
   frames; min clearance and convergence per level.
3. Deadlocks with and without deadlock-free freezing on scenes that violate A1.

Run: python benchmarks/montecarlo.py [--scenes 1000] [--sweep-scenes 60]
Writes benchmarks/montecarlo.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
import time
from typing import Any, Dict

import numpy as np
from tqdm import tqdm
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.evaluation.montecarlo import (
    evaluate,
    FAULT_LEVELS,
    run_campaign,
    scene_experiment,
    with_drive,
)
from vfo_avoid_ros.evaluation.provenance import stamp
from vfo_avoid_ros.plant.experiment import Experiment

ROOT = Path(__file__).resolve().parents[1]


def campaign(scenes: int, seed: int) -> Dict[str, Any]:
    bar = tqdm(total=scenes, desc='monte-carlo', leave=False, disable=None)
    t0 = time.perf_counter()
    report = run_campaign(scenes, seed, progress=lambda k: bar.update(1))
    bar.close()
    return {'montecarlo_scenes': report.scenes, 'montecarlo_collisions': report.collisions,
            'montecarlo_converged_fraction': round(report.converged_fraction, 4),
            'montecarlo_min_clearance_m': round(report.min_clearance, 4),
            'montecarlo_deadlocks': report.deadlocks,
            'montecarlo_failures': report.failures(), 'montecarlo_seed': seed,
            'montecarlo_wall_s': round(time.perf_counter() - t0, 1)}


def sweep(scenes: int, seed: int) -> Dict[str, Any]:
    rows = {}
    total = sum(len(tuple(v)) for v in FAULT_LEVELS.values()) * scenes
    bar = tqdm(total=total, desc='fault sweep', leave=False, disable=None)
    for name, levels in FAULT_LEVELS.items():
        for level in levels:
            report = run_campaign(scenes, seed, modify=with_drive(**{name: level}),
                                  duration=50.0, progress=lambda k: bar.update(1),
                                  start_outside_d=True)
            rows[f'{name}={level:g}'] = {
                'collisions': report.collisions, 'min_clearance_m': round(report.min_clearance, 4),
                'converged_fraction': round(report.converged_fraction, 3)}
    bar.close()
    return rows


def crossing_scene(seed: int, index: int) -> Experiment:
    """Build a random scene whose reference passes through one obstacle's zone (A1 violated)."""
    exp = scene_experiment(seed, index, max_obstacles=3, duration=40.0)
    rng = np.random.default_rng([seed, index, 7])
    ref = make_reference(exp.scenario)
    p = ref.sample(float(rng.uniform(5.0, 15.0)))
    rows = np.asarray(exp.scenario.obstacles).reshape(-1, 4)
    keep = [row for row in rows if np.hypot(row[0] - p.x, row[1] - p.y) > row[3] + 0.35]
    obstacles = np.vstack([[p.x, p.y, 0.1, 0.3]] + keep)
    scenario = dataclasses.replace(exp.scenario, obstacles=tuple(obstacles.ravel().tolist()))
    mode = ('jump', 'resume')[index % 2]
    return dataclasses.replace(exp, scenario=scenario, controller=dataclasses.replace(
        exp.controller, freeze_mode=mode))


def deadlocks(scenes: int, seed: int) -> Dict[str, Any]:
    out = {}
    for advance in (False, True):
        count = collisions = 0
        for k in range(scenes):
            exp = crossing_scene(seed, k)
            exp = dataclasses.replace(exp, controller=dataclasses.replace(
                exp.controller, advance_out_of_d=advance))
            outcome = evaluate(exp, seed, k)
            count += outcome.deadlocked
            collisions += outcome.collisions
        out['with' if advance else 'without'] = {'scenes': scenes, 'deadlocks': count,
                                                 'collisions': collisions}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenes', type=int, default=1000)
    parser.add_argument('--sweep-scenes', type=int, default=60)
    parser.add_argument('--deadlock-scenes', type=int, default=100)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--out', type=Path, default=ROOT / 'benchmarks' / 'montecarlo.json')
    parser.add_argument('--only-deadlocks', action='store_true',
                        help='rerun only the deadlock count and update montecarlo.json')
    args = parser.parse_args()
    path = args.out
    if args.only_deadlocks:
        results = json.loads(path.read_text())
        results['deadlock_free_freezing'] = deadlocks(args.deadlock_scenes, args.seed + 2)
        print(results['deadlock_free_freezing'])
        results['provenance'] = stamp(ROOT)
        path.write_text(json.dumps(results, indent=2) + '\n')
        return
    results = campaign(args.scenes, args.seed)
    results['fault_sweep'] = sweep(args.sweep_scenes, args.seed + 1)
    results['deadlock_free_freezing'] = deadlocks(args.deadlock_scenes, args.seed + 2)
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
    results['provenance'] = stamp(ROOT)
    path.write_text(json.dumps(results, indent=2) + '\n')


if __name__ == '__main__':
    main()
