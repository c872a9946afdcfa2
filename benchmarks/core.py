"""Benchmark of the control core: one control step and an offline experiment.

Prints a table and writes benchmarks/results/core.json with
step_us_m1, step_us_m10000: microseconds of one control step (controller.step on a
    pose of experiment 1 in Gamma of its obstacle) with 1 and 10,000 obstacles: the
    lowest of ROUNDS medians, each over batches of 100 steps (the machine's other work
    only adds to a step's time: one stamp's single median was 18.8 us, the next three
    12.8-13.0, on the same commit);
sim_s_30s: seconds to simulate 30 s of experiment 1 offline (best of 5).
Run: python -m benchmarks.core [--out FILE]
"""

from __future__ import annotations

import argparse
from pathlib import Path
import statistics
import time

from benchmarks.scenes import obstacle_load
from benchmarks.stamped import CONFIG as CONFIGS
from benchmarks.stamped import result_path, write_stamped
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.plant.simulator import build_controller, simulate

CONFIG = CONFIGS / 'experiment1.yaml'
#: rounds of the step time, each its own median: the lowest is reported
ROUNDS = 5


def step_time_us(count: int, repeats: int = 20000) -> float:
    """Return the lowest of ROUNDS step-time medians [us] (``step_median_us``)."""
    return min(step_median_us(count, repeats) for _ in range(ROUNDS))


def step_median_us(count: int, repeats: int) -> float:
    """Median time of one control step over ``repeats`` calls, in microseconds."""
    experiment = load_experiment(CONFIG)
    controller = build_controller(experiment)
    controller.set_obstacles(obstacle_load(experiment, count))
    poses = [(0.70, -0.45 + 0.001 * (k % 50), 2.0) for k in range(repeats)]
    samples = []
    step = controller.step
    for batch in range(0, repeats, 100):
        t0 = time.perf_counter()
        for k in range(batch, batch + 100):
            step(k / 45.0, *poses[k])
        samples.append((time.perf_counter() - t0) / 100 * 1e6)
    return statistics.median(samples)


def sim_time_s(runs: int = 5) -> float:
    experiment = load_experiment(CONFIG)
    best = float('inf')
    for _ in range(runs):
        t0 = time.perf_counter()
        simulate(experiment, 30.0)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--out', type=Path, default=result_path('core'))
    args = parser.parse_args()
    results = {
        'step_us_m1': round(step_time_us(1), 2),
        'step_us_m10000': round(step_time_us(10000, 5000), 2),
        'sim_s_30s': round(sim_time_s(), 4),
    }
    goals = {'step_us_m1': 15.0, 'step_us_m10000': 500.0, 'sim_s_30s': 0.2}
    print(f'{"metric":<16}{"measured":>12}{"goal":>10}')
    for key, value in results.items():
        print(f'{key:<16}{value:>12}{goals[key]:>10}')
    write_stamped(args.out, results)


if __name__ == '__main__':
    main()
