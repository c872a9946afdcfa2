"""The floor of the control period jitter for benchmarks.ros: a bare loop of ticks.

A Python process that sleeps to each tick of a fixed rate (absolute times on
CLOCK_MONOTONIC, as an rcl timer keeps them) and does nothing else: no ROS, no step, no
message. Run beside the controller in the jitter's graph, its period jitter is what the
machine alone costs any loop at that rate (the scheduler's wake-up latency, the virtual
machine's timers); with ``--priority`` it runs under SCHED_FIFO, set by the call the
controller's realtime_priority makes (nodes.runtime.realtime_priority; importing it loads
rclpy, which the loop never uses). On SIGINT or SIGTERM it writes the time.perf_counter() times
(CLOCK_MONOTONIC, comparable across processes) of its ticks to ``--out`` (JSON).

Run: python -m benchmarks.nodes.tick_floor --out FILE.json [--rate 45] [--priority 50]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
import time
from typing import List, Optional

from vfo_avoid_ros.nodes.runtime import realtime_priority, stop_on_signals


def main(argv: Optional[List[str]] = None) -> int:
    """Tick until SIGINT or SIGTERM, then write the tick times."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rate', type=float, default=45.0, help='ticks per second')
    parser.add_argument('--priority', type=int, default=0,
                        help='SCHED_FIFO priority (0: normal scheduling)')
    parser.add_argument('--out', type=Path, required=True)
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    refused = realtime_priority(args.priority)   # the controller's own call
    if refused:
        print(f'priority {args.priority} refused: {refused}', file=sys.stderr)
    granted = bool(args.priority) and refused is None
    stop = stop_on_signals()
    period = 1.0 / args.rate
    ticks: List[float] = []
    due = time.perf_counter() + period
    while not stop.requested:
        wait = due - time.perf_counter()
        if wait > 0.0:
            time.sleep(wait)    # a signal wakes it: the loop ends at the next test
        ticks.append(time.perf_counter())
        due += period
    args.out.write_text(json.dumps({'rate_hz': args.rate, 'priority': args.priority,
                                    'granted': granted, 'ticks': ticks}) + '\n')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
