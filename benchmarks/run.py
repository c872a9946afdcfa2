"""Every benchmark in one command: prints a table, writes benchmarks/results/results.json.

Each part is its own module, run in its own process, writing its own stamped JSON file
into benchmarks/results/: benchmarks.core (core.json: control step with 1 and 10,000
obstacles, offline simulator speed), benchmarks.ros (ros.json: the lockstep graph, the
controller fuzzer, pose-to-command latency, the real-time rate under load, jitter, CPU,
recorder losses), benchmarks.montecarlo (montecarlo.json: the random-scene campaign, the
fault sweep, deadlock-free freezing, the guarantee, from config/campaigns/) and
benchmarks.campaign (campaign.json: campaign scenes per second on 1 and 2 local workers
and a 2-worker Dask LocalCluster). results.json merges them, each under its own key with
the provenance of its file.

Run (from the repository root):
     python -m benchmarks.run [--scenes 1000] [--fuzz-inputs 10000] [--seconds 10]
     [--reuse-montecarlo]   (take benchmarks/results/montecarlo.json as it is; results.json
                             says so)
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from typing import Any, Dict, List, Optional

from benchmarks.stamped import result_path, ROOT, write_stamped

PARTS = ('core', 'ros', 'montecarlo', 'campaign')


def run_part(name: str, *args: str) -> float:
    """Run ``python -m benchmarks.<name>`` with ``args``; return its wall time [s]."""
    t0 = time.perf_counter()
    print(f'... {name} {" ".join(args)}', file=sys.stderr, flush=True)
    subprocess.run([sys.executable, '-m', f'benchmarks.{name}', *args], check=True, cwd=ROOT)
    return round(time.perf_counter() - t0, 1)


def main(argv: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenes', type=int, default=1000, help='Monte-Carlo scenes')
    parser.add_argument('--reuse-montecarlo', action='store_true',
                        help='do not rerun the campaign: take benchmarks/results/montecarlo.json')
    parser.add_argument('--fuzz-inputs', type=int, default=10_000)
    parser.add_argument('--seconds', type=float, default=10.0,
                        help='measuring window of the real-time runs [s]')
    args = parser.parse_args(argv)
    wall: Dict[str, Any] = {}
    wall['core'] = run_part('core')
    wall['ros'] = run_part('ros', '--fuzz-inputs', str(args.fuzz_inputs),
                           '--seconds', str(args.seconds))
    if args.reuse_montecarlo:
        wall['montecarlo'] = 'reused'
    else:
        wall['montecarlo'] = run_part('montecarlo', '--scenes', str(args.scenes))
    wall['campaign'] = run_part('campaign')
    results: Dict[str, Any] = {name: json.loads(result_path(name).read_text())
                               for name in PARTS}
    results['montecarlo_source'] = ('reused benchmarks/results/montecarlo.json'
                                    if args.reuse_montecarlo else 'run')
    results['part_wall_s'] = wall
    out = result_path('results')
    write_stamped(out, results)
    print(f'wrote {out.relative_to(ROOT)}; wall time per part [s]: {wall}')


if __name__ == '__main__':
    main()
