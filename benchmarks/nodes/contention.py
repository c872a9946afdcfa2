"""Mixed load for benchmarks.ros's contention part: busy cores, process churn, graph joins.

Until SIGINT or SIGTERM, at normal priority, as a robot's other programs run beside the
controller (issue 25):
- ``--busy`` CPU-bound processes (``while True: pass``);
- a churn of short Python processes, one every ``--churn-period`` s (once the one before
  ended), each importing numpy and matplotlib and writing a figure file (the start-ups of
  tools and scripts);
- every ``--join-period`` s a short-lived ROS node process joins the graph of this
  process's ROS_DOMAIN_ID (as ``ros2 topic echo`` / ``ros2 topic hz`` do): it subscribes
  to the controller's commands, /diagnostics and the latched obstacle_markers for
  ``--join-seconds``, then leaves (the next one joins once it has left); it starts with
  Fast DDS's default transports (FASTDDS_BUILTIN_TRANSPORTS unset), as from a shell;
- with ``--experiment-period`` > 0, a loop of ``vfo_avoid experiment
  config/experiment1.yaml --duration 6`` on another domain id (``--experiment-domain``):
  a whole graph of processes, its own controller under SCHED_FIFO, starting and stopping;
- with ``--simulate-period`` > 0, a loop of ``vfo_avoid simulate config/experiment5.yaml``
  (offline, CPU-bound, writing a folder).
The last two are the mixed load of issue 25 (its stalls of 340 ms came back under it).
On exit it writes what it started to ``--out`` (JSON): the counts of each kind.

Run: python -m benchmarks.nodes.contention --out FILE.json [--busy 2] [--churn-period 0.5]
     [--join-period 3] [--join-seconds 1.5] [--namespace /ns] [--experiment-period 0]
     [--experiment-domain 231] [--simulate-period 0]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time
from typing import Callable, Dict, List, Optional

from benchmarks.stamped import CONFIG
from vfo_avoid_ros.nodes.runtime import stop_on_signals

BUSY = 'while True: pass'
CHURN = ('import sys, numpy, matplotlib; matplotlib.use("Agg"); '
         'import matplotlib.pyplot as plt; plt.plot(numpy.arange(100)); '
         'plt.savefig(sys.argv[1])')
JOIN = """
import sys, time
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import MarkerArray
from vfo_avoid_ros.nodes import qos
rclpy.init()
node = rclpy.create_node('joiner', namespace=sys.argv[1])
node.create_subscription(Float64MultiArray, 'wheel_velocities', lambda m: None, qos.RELIABLE)
node.create_subscription(DiagnosticArray, '/diagnostics', lambda m: None, qos.RELIABLE)
node.create_subscription(MarkerArray, 'obstacle_markers', lambda m: None, qos.LATCHED,
                         raw=True)
end = time.monotonic() + float(sys.argv[2])
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.05)
node.destroy_node()
rclpy.shutdown()
"""


#: the command line of the package's CLI, as the installed ``vfo_avoid`` runs it
CLI = [sys.executable, '-c', 'import sys; from vfo_avoid_ros.app.cli import main; '
       'sys.exit(main())']


def _cli(tmp: Path, *args: str) -> List[str]:
    return CLI + list(args) + ['--out', str(tmp / args[0]), '--overwrite']


def main(argv: Optional[List[str]] = None) -> int:
    """Run the mixed load until SIGINT or SIGTERM; write the counts to --out."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--out', type=Path, required=True)
    parser.add_argument('--busy', type=int, default=2)
    parser.add_argument('--churn-period', type=float, default=0.5)
    parser.add_argument('--join-period', type=float, default=3.0)
    parser.add_argument('--join-seconds', type=float, default=1.5)
    parser.add_argument('--namespace', default='/')
    parser.add_argument('--experiment-period', type=float, default=0.0)
    parser.add_argument('--experiment-domain', type=int, default=231)
    parser.add_argument('--simulate-period', type=float, default=0.0)
    args = parser.parse_args(argv)
    stop = stop_on_signals()
    counts: Dict[str, int] = {'busy': args.busy, 'churn': 0, 'joins': 0, 'experiments': 0,
                              'simulations': 0}
    python = sys.executable
    busy = [subprocess.Popen([python, '-c', BUSY]) for _ in range(args.busy)]
    # one of each kind at a time: on a slow machine the load must not pile up
    short: Dict[str, subprocess.Popen] = {}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        periods = {'churn': args.churn_period, 'joins': args.join_period,
                   'experiments': args.experiment_period,
                   'simulations': args.simulate_period}
        due = {kind: time.monotonic() for kind in periods}
        commands: Dict[str, Callable[[], List[str]]] = {
            'churn': lambda: [python, '-c', CHURN, str(work / 'churn.png')],
            'joins': lambda: [python, '-c', JOIN, args.namespace, str(args.join_seconds)],
            'experiments': lambda: _cli(work, 'experiment', str(CONFIG / 'experiment1.yaml'),
                                        '--duration', '6'),
            'simulations': lambda: _cli(work, 'simulate', str(CONFIG / 'experiment5.yaml'))}
        # a joining node starts as from a user's shell: Fast DDS's default transports
        env = {'experiments': dict(os.environ, ROS_DOMAIN_ID=str(args.experiment_domain)),
               'joins': {k: v for k, v in os.environ.items()
                         if k != 'FASTDDS_BUILTIN_TRANSPORTS'}}
        try:
            while not stop.requested:
                now = time.monotonic()
                for kind, period in periods.items():
                    running = short.get(kind)
                    if period <= 0 or now < due[kind] or (running and running.poll() is None):
                        continue
                    short[kind] = subprocess.Popen(commands[kind](), env=env.get(kind),
                                                   stdout=subprocess.DEVNULL,
                                                   stderr=subprocess.DEVNULL,
                                                   start_new_session=True)
                    counts[kind] += 1
                    due[kind] = now + period
                time.sleep(0.05)
        finally:
            for proc in busy:
                proc.kill()
            for proc in short.values():   # with its children (an experiment's input process)
                with contextlib.suppress(ProcessLookupError):   # ended meanwhile
                    os.killpg(proc.pid, signal.SIGKILL)
            for proc in busy + list(short.values()):
                proc.wait()
    args.out.write_text(json.dumps(counts))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
