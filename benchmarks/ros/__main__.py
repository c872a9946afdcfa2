"""``python -m benchmarks.ros``: run the parts asked for, write ros.json, print the table."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import sys
import time
from typing import Any, Callable, Dict, List, Mapping, Optional, Tuple

from benchmarks.ros.experiment import field_summary
from benchmarks.ros.goals import goals_of
from benchmarks.ros.parts import (
    contention_part,
    cpu_part,
    fuzz_controller,
    jitter_part,
    latency_part,
    load_part,
    lockstep_rtf,
    recorder_loss,
)
from benchmarks.stamped import result_path, write_stamped


def print_table(results: Mapping[str, Any]) -> None:
    """Print the parts' main numbers and the goals."""
    rows: List[Tuple[str, ...]] = []
    for key, run in results.get('latency', {}).items():
        rows.append((f'latency {key}', f'p50 {run["latency_p50_ms"]} / p99 '
                     f'{run["latency_p99_ms"]} / max {run["latency_max_ms"]} ms',
                     f'{run["answered"]}/{run["poses"]} answered, '
                     f'{run["answered_fresh"]} fresh'))
    for part in ('load', 'jitter', 'cpu'):
        for key, run in results.get(part, {}).items():
            s = run['stream']
            rows.append((f'{part} {key}', f'{s["fresh_rate_hz"]} Hz fresh, gap '
                         f'{s["largest_gap_ms"]} ms, jitter p99 {s["jitter_at_listener_p99_ms"]}'
                         f' (listener) / {s["jitter_at_controller_p99_ms"]} ms (controller)',
                         f'non-zero {s["nonzero_fraction"]}'
                         + (f', latency p50/p99 {run["latency_p50_ms"]}/'
                            f'{run["latency_p99_ms"]} ms' if 'latency_p50_ms' in run else '')))
            if 'cpu_share' in run:
                rows.append((f'{part} {key} CPU', ', '.join(
                    f'{n} {v}' for n, v in run['cpu_share'].items()), 'of one core'))
    for key in ('lockstep_rtf', 'fuzz_inputs', 'fuzz_bad_outputs', 'recorder_lost_messages'):
        if key in results:
            rows.append((key, str(results[key]), ''))
    for g in results.get('goals', []):
        verdict = {True: 'met', False: 'NOT MET', None: 'n/a'}[g['met']]
        rows.append((f'goal {g["name"]}', f'{g["measured"]} (goal {g["goal"]})',
                     verdict + (' (derived)' if g['derived'] else '')))
    width = max(len(r[0]) for r in rows) if rows else 0
    for row in rows:
        print(f'{row[0]:<{width}}  {row[1]}  {row[2]}')


PARTS = ('lockstep', 'fuzz', 'latency', 'load', 'contention', 'jitter', 'cpu', 'recorder')


def main(argv: Optional[List[str]] = None) -> None:
    """Run the parts asked for; write the JSON file and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--parts', default=','.join(PARTS),
                        help=f'comma-separated subset of {",".join(PARTS)}')
    parser.add_argument('--fuzz-inputs', type=int, default=10_000)
    parser.add_argument('--fuzz-seed', type=int, default=0)
    parser.add_argument('--seconds', type=float, default=10.0,
                        help='measuring window of the load and cpu parts [s]')
    parser.add_argument('--jitter-seconds', type=float, default=60.0,
                        help='measuring window of the jitter part [s]')
    parser.add_argument('--samples', type=int, default=800,
                        help='poses per latency measurement')
    parser.add_argument('--obstacles', type=int, default=10_000,
                        help='the large obstacle count')
    parser.add_argument('--republish-hz', type=float, default=10.0,
                        help='obstacle republication rate of the load and jitter parts')
    parser.add_argument('--tuned-controller', action='store_true',
                        help='run benchmarks.nodes.tuned_controller (an experiment: GC frozen, '
                        '0.5 ms switch interval) instead of the package controller')
    parser.add_argument('--out', type=Path, default=result_path('ros'))
    args = parser.parse_args(argv)
    tuned = args.tuned_controller
    parts = [p for p in args.parts.split(',') if p]
    unknown = sorted(set(parts) - set(PARTS))
    if unknown:
        parser.error(f'unknown parts {unknown}; choose from {",".join(PARTS)}')
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'   # this process's nodes too
    run: Dict[str, Callable[[], Dict[str, Any]]] = {
        'lockstep': lockstep_rtf,
        'fuzz': lambda: fuzz_controller(args.fuzz_inputs, args.fuzz_seed),
        'latency': lambda: {'latency': latency_part(args.samples, args.obstacles,
                                                    tuned=tuned)},
        'load': lambda: {'load': load_part(args.seconds, args.obstacles, args.republish_hz,
                                           tuned=tuned)},
        'contention': lambda: {'contention': contention_part(
            args.seconds, args.obstacles, args.republish_hz, tuned=tuned)},
        'jitter': lambda: {'jitter': jitter_part(args.jitter_seconds, args.obstacles,
                                                 args.republish_hz, tuned=tuned)},
        'cpu': lambda: {'cpu': cpu_part(args.seconds, tuned=tuned)},
        'recorder': recorder_loss,
    }
    results: Dict[str, Any] = {}
    if {'latency', 'load', 'contention', 'jitter'} & set(parts):
        results['obstacle_field'] = field_summary(args.obstacles)
    wall: Dict[str, float] = {}
    for part in parts:
        print(f'... {part}', file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        results.update(run[part]())
        wall[part] = round(time.perf_counter() - t0, 1)
    results['controller_variant'] = 'tuned' if tuned else 'package'
    results['goals'] = goals_of(results, args.obstacles)
    results['part_wall_s'] = wall
    print_table(results)
    write_stamped(args.out, results)
    print(f'wrote {args.out}', file=sys.stderr)


if __name__ == '__main__':
    main()
