"""Every benchmark in one command: prints a table, writes benchmarks/results.json.

Each part is its own script, run in its own process, writing its own stamped JSON file:
benchmarks/core.py (core.json: control step with 1 and 10,000 obstacles, offline
simulator speed), benchmarks/ros.py (ros.json: the lockstep graph, the controller fuzzer,
pose-to-command latency, recorder losses, the real-time rate under load) and
benchmarks/montecarlo.py (montecarlo.json: the random-scene campaign, the fault sweep,
deadlock-free freezing, from config/campaigns/) and benchmarks/campaign.py (campaign.json:
campaign scenes per second on 1 and 2 local workers and a 2-worker Dask LocalCluster).
results.json merges them, each under its own key with the
provenance of its file.

Run: python benchmarks/run.py [--scenes 1000] [--fuzz-inputs 10000] [--seconds 10]
     [--reuse-montecarlo]   (take benchmarks/montecarlo.json as it is; results.json says so)
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import subprocess
import sys
import time
from typing import Any, Dict, List, Optional

from vfo_avoid_ros.evaluation.provenance import stamp

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / 'benchmarks'
RESULTS = BENCH / 'results.json'


def run_script(name: str, *args: str) -> float:
    """Run benchmarks/<name>.py with ``args``; return its wall time [s]."""
    t0 = time.perf_counter()
    print(f'... {name} {" ".join(args)}', file=sys.stderr, flush=True)
    subprocess.run([sys.executable, str(BENCH / f'{name}.py'), *args], check=True, cwd=ROOT)
    return round(time.perf_counter() - t0, 1)


def main(argv: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenes', type=int, default=1000, help='Monte-Carlo scenes')
    parser.add_argument('--reuse-montecarlo', action='store_true',
                        help='do not rerun the campaign: take benchmarks/montecarlo.json')
    parser.add_argument('--fuzz-inputs', type=int, default=10_000)
    parser.add_argument('--seconds', type=float, default=10.0,
                        help='measuring window of the real-time runs [s]')
    args = parser.parse_args(argv)
    wall: Dict[str, Any] = {}
    wall['core'] = run_script('core')
    wall['ros'] = run_script('ros', '--fuzz-inputs', str(args.fuzz_inputs),
                             '--seconds', str(args.seconds))
    if args.reuse_montecarlo:
        wall['montecarlo'] = 'reused'
    else:
        wall['montecarlo'] = run_script('montecarlo', '--scenes', str(args.scenes))
    wall['campaign'] = run_script('campaign')
    results: Dict[str, Any] = {name: json.loads((BENCH / f'{name}.json').read_text())
                               for name in ('core', 'ros', 'montecarlo', 'campaign')}
    results['montecarlo_source'] = ('reused benchmarks/montecarlo.json'
                                    if args.reuse_montecarlo else 'run')
    results['part_wall_s'] = wall
    results['provenance'] = stamp(ROOT)
    RESULTS.write_text(json.dumps(results, indent=2) + '\n')
    print(f'wrote {RESULTS.relative_to(ROOT)}; wall time per part [s]: {wall}')


if __name__ == '__main__':
    main()
