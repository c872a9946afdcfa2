"""Every benchmark in one command: prints a table, writes benchmarks/results.json.

Parts: the control core (benchmarks/core.py: step time with 1 and 10,000 obstacles,
offline simulator speed), the Monte-Carlo campaign (benchmarks/montecarlo.py; its fault
sweep and deadlock counts are taken from benchmarks/montecarlo.json, which
``python benchmarks/montecarlo.py`` writes), the controller fuzzer, and the ROS
benchmarks of benchmarks/ros.py (real-time rate under load, pose-to-command latency,
recorder losses, lockstep speed).

Run: python benchmarks/run.py [--scenes 1000] [--reuse-montecarlo] [--fuzz-inputs 5000]
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import platform
import sys
import time
from typing import Any, Callable, Dict, List, Optional

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
from benchmarks import core, montecarlo, ros  # noqa: E402

RESULTS = ROOT / 'benchmarks' / 'results.json'
MONTECARLO = ROOT / 'benchmarks' / 'montecarlo.json'
CAMPAIGN_KEYS = ('montecarlo_scenes', 'montecarlo_collisions', 'montecarlo_converged_fraction',
                 'montecarlo_min_clearance_m', 'montecarlo_deadlocks', 'montecarlo_seed')
#: (key, unit, what) of the printed table, in order
TABLE = (
    ('montecarlo_scenes', '', 'random scenes (A1, A3 hold; 22 ms delay, 1 % loss)'),
    ('montecarlo_collisions', '', 'scenes with a sample in Delta'),
    ('montecarlo_converged_fraction', '', 'scenes that converged'),
    ('fuzz_inputs', '', 'fuzz inputs to a live controller node'),
    ('fuzz_bad_outputs', '', 'bad commands, exceptions or wrong refusals'),
    ('step_us_m1', 'us', 'one control step, 1 obstacle (median)'),
    ('step_us_m10000', 'us', 'one control step, 10,000 obstacles (median)'),
    ('offline_rtf', 'x', '30 s of experiment 1 offline / wall time'),
    ('lockstep_rtf', 'x', '30 s of experiment 1 in the lockstep ROS graph / wall time'),
    ('rate_hz_1000_obstacles', 'Hz', 'wheel_velocities, 45 Hz timer, 1,000 obstacles'),
    ('rate_hz_10000_obstacles', 'Hz', 'wheel_velocities, 45 Hz timer, 10,000 obstacles'),
    ('realtime_period_p99_ms_1000_obstacles', 'ms', 'p99 inter-arrival, 1,000 obstacles'),
    ('realtime_period_p99_ms', 'ms', 'p99 inter-arrival, 10,000 obstacles'),
    ('pose_to_command_p50_ms', 'ms', 'pose published -> command received (p50)'),
    ('pose_to_command_p99_ms', 'ms', 'pose published -> command received (p99)'),
    ('recorder_rate_msg_s', 'msg/s', 'offered to the recorder process (5x experiment)'),
    ('recorder_lost_messages', '', 'sent but not in the bag'),
)


def machine() -> Dict[str, Any]:
    return {'cpus': os.cpu_count(), 'python': platform.python_version(),
            'platform': platform.platform(), 'machine': platform.machine()}


def run_parts(parts: List[tuple]) -> Dict[str, Any]:
    """Run (name, function) parts in order; their merged results and their wall times."""
    results: Dict[str, Any] = {}
    wall: Dict[str, float] = {}
    for name, part in parts:
        t0 = time.perf_counter()
        print(f'... {name}', file=sys.stderr, flush=True)
        results.update(part())
        wall[name] = round(time.perf_counter() - t0, 1)
    results['part_wall_s'] = wall
    return results


def campaign_part(scenes: int, reuse: bool) -> Callable[[], Dict[str, Any]]:
    def part() -> Dict[str, Any]:
        stored = json.loads(MONTECARLO.read_text()) if MONTECARLO.exists() else {}
        if reuse:
            out = {key: stored[key] for key in CAMPAIGN_KEYS if key in stored}
            out['montecarlo_source'] = str(MONTECARLO.relative_to(ROOT))
        else:
            out = montecarlo.campaign(scenes, int(stored.get('montecarlo_seed', 1)))
            out['montecarlo_source'] = 'run'
        out['montecarlo_fault_sweep'] = stored.get('fault_sweep', {})
        out['montecarlo_deadlock_free_freezing'] = stored.get('deadlock_free_freezing', {})
        return out
    return part


def core_part() -> Dict[str, Any]:
    return {'step_us_m1': round(core.step_time_us(1), 2),
            'step_us_m10000': round(core.step_time_us(10000, 5000), 2),
            'offline_rtf': round(30.0 / core.sim_time_s(), 1)}


def realtime_part(seconds: float) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for count in (1000, 10000):
        r = ros.realtime_rate(count, seconds)
        out[f'rate_hz_{count}_obstacles'] = r['rate_hz']
        out[f'realtime_period_p99_ms_{count}_obstacles'] = r['period_p99_ms']
        out[f'realtime_{count}_obstacles'] = r
    out['realtime_period_p99_ms'] = out.pop('realtime_period_p99_ms_10000_obstacles')
    return out


def print_table(results: Dict[str, Any]) -> None:
    print(f'{"metric":<40}{"value":>12}  {"unit":<6}what')
    for key, unit, what in TABLE:
        print(f'{key:<40}{results.get(key, "-")!s:>12}  {unit:<6}{what}')
    sweep = results.get('montecarlo_fault_sweep', {})
    if sweep:
        print(f'\nfault sweep ({MONTECARLO.name}){"collisions":>20}{"min clear [m]":>15}'
              f'{"converged":>11}')
        for level, row in sweep.items():
            print(f'  {level:<34}{row["collisions"]:>11}{row["min_clearance_m"]:>15}'
                  f'{row["converged_fraction"]:>11}')
    for key, row in results.get('montecarlo_deadlock_free_freezing', {}).items():
        print(f'A1 violated, {key} deadlock-free freezing: {row}')
    print('\nwall time per part [s]: ' + ', '.join(
        f'{k} {v}' for k, v in results['part_wall_s'].items()))


def main(argv: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenes', type=int, default=1000, help='Monte-Carlo scenes')
    parser.add_argument('--reuse-montecarlo', action='store_true',
                        help=f'take the campaign from {MONTECARLO.name} instead of running it')
    parser.add_argument('--fuzz-inputs', type=int, default=5000)
    parser.add_argument('--fuzz-seed', type=int, default=0)
    parser.add_argument('--seconds', type=float, default=10.0,
                        help='measuring window of the real-time runs [s]')
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    results = run_parts([
        ('core', core_part),
        ('lockstep', ros.lockstep_rtf),
        ('fuzz', lambda: ros.fuzz_controller(args.fuzz_inputs, args.fuzz_seed)),
        ('latency', ros.pose_to_command_latency),
        ('recorder', ros.recorder_loss),
        ('realtime', lambda: realtime_part(args.seconds)),
        ('montecarlo', campaign_part(args.scenes, args.reuse_montecarlo)),
    ])
    results['total_wall_s'] = round(time.perf_counter() - t0, 1)
    results['machine'] = machine()
    print_table(results)
    RESULTS.write_text(json.dumps(results, indent=2) + '\n')
    print(f'\nwrote {RESULTS.relative_to(ROOT)} in {results["total_wall_s"]} s')


if __name__ == '__main__':
    main()
