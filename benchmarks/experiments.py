"""The paper's five experiments, offline and through the ROS nodes, measured on the truth.

For each config/experimentN.yaml: ``vfo_avoid simulate`` (the offline simulator) and
``vfo_avoid experiment`` (scenario, controller, emulator and recorder in lockstep, the
metrics computed from the recorded bag's ground truth), each with its wall clock. Writes
benchmarks/results/experiments.json (stamped with the commit, command and machine), from
which the experiment tables of docs/results.md are generated (benchmarks.tables).

Run: python -m benchmarks.experiments [--only 1,5]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import tempfile
import time
from typing import Any, Dict

from benchmarks.stamped import CONFIG, result_path, write_stamped
from vfo_avoid_ros.app.cli import main as vfo_avoid

OUT = result_path('experiments')


def run(n: int, tmp: Path) -> Dict[str, Any]:
    """Return the offline and ROS summaries of experiment ``n`` with their wall clocks."""
    config = str(CONFIG / f'experiment{n}.yaml')
    out: Dict[str, Any] = {}
    for verb in ('simulate', 'experiment'):
        folder = tmp / f'{verb}{n}'
        t0 = time.perf_counter()
        if vfo_avoid([verb, config, '--out', str(folder)]) != 0:
            raise RuntimeError(f'vfo_avoid {verb} {config} failed')
        summary = json.loads((folder / 'summary.json').read_text())
        summary['wall_clock_s'] = round(time.perf_counter() - t0, 3)
        out['offline' if verb == 'simulate' else 'ros'] = summary
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--only', default='1,2,3,4,5', help='experiments to run')
    parser.add_argument('--out', type=Path, default=OUT)
    args = parser.parse_args()
    results: Dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(k) for k in args.only.split(',')):
            results[f'experiment{n}'] = run(n, Path(tmp))
    write_stamped(args.out, results)
    print(f'wrote {args.out}')


if __name__ == '__main__':
    main()
