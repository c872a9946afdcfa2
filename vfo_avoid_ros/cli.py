"""The ``vfo_avoid`` command: simulate, run, record, analyse, compare, replay, recover."""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
from typing import List, Optional


def _progress_bar(total: float, label: str):
    """A tqdm bar over simulated seconds and its update callback."""
    from tqdm import tqdm

    bar = tqdm(total=round(total), unit='s', desc=label, leave=False,
               disable=not sys.stderr.isatty())
    state = {'done': 0}

    def update(t: float) -> None:
        step = int(t) - state['done']
        if step > 0:
            bar.update(step)
            state['done'] += step

    return bar, update


def cmd_simulate(args: argparse.Namespace) -> int:
    """Offline closed loop on a parameter file: summary.json and figures."""
    from vfo_avoid_ros.core.experiment import load_experiment
    from vfo_avoid_ros.core.simulator import simulate
    from vfo_avoid_ros.report import print_table, write_run

    experiment = load_experiment(args.config)
    duration = experiment.duration if args.duration is None else args.duration
    bar, update = _progress_bar(duration, 'simulate')
    try:
        result = simulate(experiment, duration, progress=update)
    finally:
        bar.close()
    for issue in result.issues:
        print(issue, file=sys.stderr)
    extra = {'saddle_events': [vars(e) for e in result.saddle_events],
             'frames_sent': result.frames_sent, 'frames_lost': result.frames_lost,
             'scene_issues': [str(i) for i in result.issues], 'source': 'offline simulator'}
    summary = write_run(Path(args.out), result.trace, result.obstacles,
                        experiment.controller.omega_wheel_max, Path(args.config).stem, extra)
    print_table(Path(args.config).stem, summary)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='vfo_avoid', description='VFO + APF trajectory tracking: experiments and tools')
    sub = parser.add_subparsers(dest='command', required=True)
    p = sub.add_parser('simulate', help='offline multi-rate simulation of a parameter file')
    p.add_argument('config', help='experiment parameter file (config/experimentN.yaml)')
    p.add_argument('--out', required=True, help='output folder')
    p.add_argument('--duration', type=float, help="simulated seconds (default: the file's)")
    p.set_defaults(func=cmd_simulate)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError) as err:
        print(f'vfo_avoid: error: {err}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
