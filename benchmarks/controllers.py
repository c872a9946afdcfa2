"""Controllers compared on the same random scenes: the comparison table of docs/campaigns.md.

Runs config/campaigns/controllers.yaml (the paper's law, each option beyond the paper,
and the two baselines of control/baselines.py through the same plant) with the engine of
``vfo_avoid campaign``, and writes the measures of each controller to
benchmarks/results/controllers.json, from which benchmarks.tables fills the table.

Run: python -m benchmarks.controllers [--scenes 200] [--workers N]
         [--campaign-dir runs/campaigns]
     python -m benchmarks.controllers --reuse runs/campaigns/controllers
         (take a finished campaign folder as it is)
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, Dict, Optional

from benchmarks.stamped import CONFIG, result_path, ROOT
from vfo_avoid_ros.evaluation.campaign import run_file

CAMPAIGN = CONFIG / 'campaigns' / 'controllers.yaml'
#: the measures kept per controller (campaign_report.COMPARE_KEYS)
KEYS = ('runs', 'collision_runs', 'collision_steps', 'min_clearance_m',
        'mean_min_clearance_m', 'converged_fraction', 'deadlocks',
        'median_convergence_time_s', 'mean_rms_error_outside_m', 'mean_final_error_m',
        'mean_u1_sign_changes_per_s', 'mean_wheel_total_variation')


def from_summary(summary: Dict[str, Any], campaign: Path = CAMPAIGN) -> Dict[str, Any]:
    """Return controllers.json from a campaign's summary.json."""
    if not summary.get('complete'):
        raise SystemExit('the campaign is not complete: run it to the end first')
    return {'campaign': str(campaign.relative_to(ROOT)), 'scenes': summary['scenes'],
            'seed': summary['seed'], 'variants': summary['variants'],
            'groups': {label: {k: g[k] for k in KEYS} for label, g in
                       summary['groups'].items()},
            'wall_s': summary['wall_s'], 'provenance': summary['provenance']}


def main(argv: Optional[list] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenes', type=int, help="scenes (default: the file's, 200)")
    parser.add_argument('--workers', type=int, help='local processes (default: every core)')
    parser.add_argument('--campaign-dir', type=Path, default=ROOT / 'runs' / 'campaigns')
    parser.add_argument('--reuse', type=Path, help='a finished campaign folder to convert')
    parser.add_argument('--campaign', type=Path, default=CAMPAIGN,
                        help='the campaign file whose variants are compared (e.g. '
                             'config/campaigns/options.yaml)')
    parser.add_argument('--out', type=Path, default=result_path('controllers'))
    args = parser.parse_args(argv)
    if args.reuse:
        summary = json.loads((args.reuse / 'summary.json').read_text())
    else:
        campaign = args.campaign.resolve()
        summary = run_file(campaign, args.campaign_dir / campaign.stem, args.scenes,
                           args.workers, overwrite=True).summary
    results = from_summary(summary, args.campaign.resolve())
    for label, g in results['groups'].items():
        print(f'{label:<22} collisions {g["collision_runs"]:>3}  min clearance '
              f'{g["min_clearance_m"]:.4f} m  converged {g["converged_fraction"]:.3f}  '
              f'deadlocks {g["deadlocks"]:>3}  u1 sign changes/s '
              f'{g["mean_u1_sign_changes_per_s"]:.3f}')
    args.out.write_text(json.dumps(results, indent=2) + '\n')


if __name__ == '__main__':
    main()
