"""On a robot by default (issue 23): the options measured, and the noisy Monte-Carlo.

Two measurements on the generic diff-drive plant (config/robot_scenes.yaml), each a thin
wrapper round campaign files run by the engine of ``vfo_avoid campaign`` (a folder that
already holds the same campaign is resumed, so a campaign run with that command is
judged here without running it again):

- ``options``: config/campaigns/robot_options.yaml, every option beyond the paper alone
  and config/robot.yaml's set, at 0, 2 and 5 mm of odometry noise (item 6). Writes
  benchmarks/results/robot_options.json.
- ``montecarlo``: config/campaigns/robot_montecarlo.yaml (A1 kept) and
  robot_montecarlo_crossing.yaml (an obstacle on the reference: head-on, A1 violated)
  with robot.yaml's options at 2 and 5 mm (item 7). Writes
  benchmarks/results/robot_montecarlo.json.

Every run is judged on the true motion (``judge``): collisions (drive steps in Delta),
the end within 1 cm (of p_d in the freeze modes none and jump, of the held reference in
resume, whose time shift is by design), turns in place (``turns_in_place``: the
integral of |omega| while the centre moves slower than 1 cm/s) and whether the progress
monitor, run on the measured pose as the node runs it, reached ERROR (``flagged``) or
WARN (``warned``). A run that does not end within 1 cm is "stuck"; the goal is that every
stuck run is flagged. Runs that start inside Delta (``never_moved``) are counted apart
(the crossing generator now draws such a start again: a check that stays at 0).

The Monte-Carlo's references end at rest at 40 s and the runs last 60 s: the end of a
periodic reference is a moment of its way, and one that falls while the robot goes round
an obstacle it meets again made a miss of a run that was not stuck; at rest, the end is
where the robot is to arrive, a robot still going round at 40 s has 20 s more, and one
that stalled before 40 s has been stalled twice progress_timeout by the end.

Run: python -m benchmarks.robot options|montecarlo [--scenes N] [--workers N]
     [--campaign-dir runs]
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional

from benchmarks.stamped import CONFIG, result_path, ROOT, write_stamped
from vfo_avoid_ros.control.progress import ProgressLevel
from vfo_avoid_ros.evaluation.campaign import run_file

CAMPAIGNS = CONFIG / 'campaigns'
#: the campaign files of each measurement
MEASUREMENTS = {'options': ('robot_options',),
                'montecarlo': ('robot_montecarlo', 'robot_montecarlo_crossing')}
#: ending within this of the reference counts as arrived [m]
END_TOLERANCE = 0.01
#: at most this many turns in place in a run
MAX_TURNS = 1.0


def end_error(row: Mapping[str, Any]) -> Optional[float]:
    """Return a run's final error: to p_d (none, jump), to the held reference (resume)."""
    key = 'final_error_held_m' if row.get('freeze_mode') == 'resume' else 'final_error_m'
    return row.get(key)


def arrived(row: Mapping[str, Any]) -> bool:
    """Tell whether a run ended within END_TOLERANCE of its reference."""
    error = end_error(row)
    return error is not None and error <= END_TOLERANCE


def flagged(row: Mapping[str, Any]) -> bool:
    """Tell whether the progress monitor reached ERROR in a run."""
    return (row.get('progress_level') or 0) >= ProgressLevel.ERROR


def warned(row: Mapping[str, Any]) -> bool:
    """Tell whether the progress monitor reached WARN (or ERROR) in a run."""
    return (row.get('progress_level') or 0) >= ProgressLevel.WARN


def never_moved(row: Mapping[str, Any]) -> bool:
    """Tell whether a run started inside Delta: every command a stop, drive steps in Delta.

    The crossing generator places its obstacle on the reference after the start was
    drawn, and once put it over the start (the law stops inside Delta from the first pose
    on and the robot never moves); it now draws such a start again. Counted apart.
    """
    return ((row.get('collisions') or 0) > 0
            and row.get('stopped_steps') == row.get('samples'))


def _fraction(count: int, total: int) -> Optional[float]:
    return None if total == 0 else round(count / total, 4)


def judge(rows: Iterable[Mapping[str, Any]]) -> Dict[str, Any]:
    """Return the measures of a group of runs (rows of results.csv without an error)."""
    rows = [r for r in rows if not r.get('error')]
    started_in_delta = sum(1 for r in rows if never_moved(r))
    rows = [r for r in rows if not never_moved(r)]
    n = len(rows)
    turns = [r.get('turns_in_place') or 0.0 for r in rows]
    stuck = [r for r in rows if not arrived(r)]
    errors = [end_error(r) for r in rows if end_error(r) is not None]
    return {
        'runs': n,
        'collision_runs': sum(1 for r in rows if (r.get('collisions') or 0) > 0),
        'min_clearance_m': (round(min(r['min_clearance_m'] for r in rows), 4)
                            if n else None),
        'arrived_fraction': _fraction(n - len(stuck), n),
        'median_end_error_m': (round(sorted(errors)[len(errors) // 2], 5)
                               if errors else None),
        'at_most_one_turn_fraction': _fraction(sum(1 for t in turns if t <= MAX_TURNS), n),
        'max_turns_in_place': round(max(turns), 3) if turns else None,
        'mean_turns_in_place': round(sum(turns) / n, 3) if n else None,
        'stuck_runs': len(stuck),
        'stuck_flagged_fraction': _fraction(sum(1 for r in stuck if flagged(r)), len(stuck)),
        'stuck_warned_fraction': _fraction(sum(1 for r in stuck if warned(r)), len(stuck)),
        'stuck_in_gamma_at_end': sum(1 for r in stuck if r.get('ends_in_gamma')),
        'started_in_delta': started_in_delta,
        'flagged_arrived_runs': sum(1 for r in rows if flagged(r) and arrived(r)),
        'errors': sum(1 for r in rows if r.get('error')),
    }


def by_variant(rows: List[Mapping[str, Any]]) -> Dict[str, Dict[str, Any]]:
    """Return ``judge`` per variant, in the order the variants first appear."""
    names = list(dict.fromkeys(r['variant'] for r in rows))
    return {name: judge(r for r in rows if r['variant'] == name) for name in names}


def measure(name: str, args: argparse.Namespace) -> Dict[str, Any]:
    """Run (or resume) the campaign files of a measurement; return its stamped content."""
    out: Dict[str, Any] = {'campaigns': {}, 'plant': 'config/robot_scenes.yaml'}
    every: List[Mapping[str, Any]] = []
    for campaign in MEASUREMENTS[name]:
        result = run_file(CAMPAIGNS / f'{campaign}.yaml', args.campaign_dir / campaign,
                          args.scenes, args.workers)
        every += result.rows
        out['campaigns'][campaign] = {
            'file': f'config/campaigns/{campaign}.yaml', 'scenes': result.campaign.scenes,
            'seed': result.campaign.seed, 'complete': result.complete,
            'variants': by_variant(result.rows)}
    out['variants'] = by_variant(every)
    out['total'] = judge(every)
    return out


def main(argv: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('measurement', choices=sorted(MEASUREMENTS))
    parser.add_argument('--scenes', type=int, help="scenes per campaign (default: the files')")
    parser.add_argument('--workers', type=int, help='local processes (default: every core)')
    parser.add_argument('--campaign-dir', type=Path, default=ROOT / 'runs')
    args = parser.parse_args(argv)
    results = measure(args.measurement, args)
    for variant, row in results['variants'].items():
        print(variant, row)
    write_stamped(result_path(f'robot_{args.measurement}'), results)


if __name__ == '__main__':
    main()
