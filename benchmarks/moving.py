"""Moving obstacles (issue 27): the law with velocities against static lists, and a figure.

Three parts, each from the campaign engine of ``vfo_avoid campaign``:

1. config/campaigns/moving_crossing.yaml and moving_head_on.yaml: one obstacle crossing
   the path or coming along it against the robot (the diff-drive plant of
   config/robot_crossing.yaml: lag, odometry noise, a drawn command delay), each scene
   run with the law that takes the velocities and with the same law treating every list
   as static. Collisions and the true clearance at every drive step, per variant, and per
   condition: the obstacle's speed against the reference's, and the distance the robot
   and the obstacle close in one delay (command delay + plant lag + one odometry period)
   against the zone width R - r.
2. Beyond the robot's top speed: head-on obstacles faster than omega_max r_w (the scene
   check warns of every one), with velocities: where avoidance is not possible.
3. docs/figures/moving_crossing.png: a crossing run of config/robot_crossing.yaml, the
   paths of both laws and the zones over time.

Run: python -m benchmarks.moving [--scenes 1000] [--fast-scenes 50] [--workers N]
     [--campaign-dir runs]
Writes benchmarks/results/moving.json and the figure; the campaign folders go to
--campaign-dir/moving_crossing and moving_head_on (a run of the same file there resumes).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
import tempfile
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from benchmarks.stamped import CONFIG, result_path, ROOT, write_stamped
import matplotlib
import numpy as np
from vfo_avoid_ros.config.params_file import load_experiment
from vfo_avoid_ros.evaluation.campaign import load_campaign, run_campaign
from vfo_avoid_ros.evaluation.campaign.spec import Campaign, parse_campaign
from vfo_avoid_ros.plant.simulator import simulate
import yaml

matplotlib.use('Agg')
from matplotlib import pyplot as plt  # noqa: E402,I100 (after the backend is chosen)

CAMPAIGNS = ('moving_crossing', 'moving_head_on')
FIGURE = ROOT / 'docs' / 'figures' / 'moving_crossing.png'
CROSSING = CONFIG / 'robot_crossing.yaml'
#: of the plant of config/robot_crossing.yaml: first-order lag and odometry period [s]
LAG = 0.05
ODOMETRY_PERIOD = 0.02
#: closing distance in one delay against R - r: the scene check's STOPPING_MARGIN
MARGIN_SHARE = 1.0 / 3.0
#: bins of the obstacle's speed over the reference's, and of the time the obstacle takes
#: to sweep the zone width [s]
SPEED_RATIO_BINS = (0.0, 1.0, 1.5, 2.0)
SWEEP_BINS = (0.0, 1.0, 2.0)


def _clearance(rows: Sequence[Mapping[str, Any]]) -> Dict[str, Any]:
    values = np.array([float(r['min_clearance_m']) for r in rows if r.get('min_clearance_m')
                       not in (None, '')])
    collided = [r for r in rows if int(r.get('collisions') or 0) > 0]
    return {'runs': len(rows), 'collision_runs': len(collided),
            'collision_steps': int(sum(int(r.get('collisions') or 0) for r in rows)),
            'min_clearance_m': float(values.min()) if values.size else None,
            'p5_clearance_m': float(np.percentile(values, 5)) if values.size else None,
            'median_clearance_m': float(np.median(values)) if values.size else None,
            'errors': sum(1 for r in rows if r.get('error'))}


def _bin(value: float, edges: Sequence[float], unit: str, name: str) -> str:
    """Return the label of the bin of ``edges`` that holds ``value``."""
    low = max([e for e in edges if e <= value], default=edges[0])
    higher = [e for e in edges if e > value]
    if not higher:
        return f'{name} >= {low:g}{unit}'
    return f'{low:g}{unit} <= {name} < {higher[0]:g}{unit}'


def condition_keys(robot_speed: float, obstacle_speed: float, delay: float,
                   zone_width: float) -> Tuple[str, ...]:
    """Return the condition bins a scene belongs to (docs/moving_obstacles.md)."""
    closing = (robot_speed + obstacle_speed) * (delay + LAG + ODOMETRY_PERIOD)
    return (_bin(obstacle_speed / robot_speed, SPEED_RATIO_BINS, '', '‖v_o‖ / v_r'),
            _bin(zone_width / obstacle_speed, SWEEP_BINS, ' s', '(R - r) / ‖v_o‖'),
            'closing in one delay < (R - r) / 3' if closing < MARGIN_SHARE * zone_width
            else 'closing in one delay >= (R - r) / 3')


def _conditions(campaign: Campaign, rows: Sequence[Mapping[str, Any]]) -> Dict[str, Any]:
    """Group the runs by the conditions of docs/moving_obstacles.md."""
    groups: Dict[str, Dict[str, List[Mapping[str, Any]]]] = {}
    for row in rows:
        s = campaign.moving_scene(int(row['scene']))
        for key in condition_keys(s.robot_speed, s.obstacle_speed, s.delay, s.zone_width):
            groups.setdefault(key, {}).setdefault(row['variant'], []).append(row)
    order = [_bin(e, SPEED_RATIO_BINS, '', '‖v_o‖ / v_r') for e in SPEED_RATIO_BINS]
    order += [_bin(e, SWEEP_BINS, ' s', '(R - r) / ‖v_o‖') for e in SWEEP_BINS]
    order += ['closing in one delay < (R - r) / 3', 'closing in one delay >= (R - r) / 3']
    return {key: {variant: _clearance(rs) for variant, rs in groups[key].items()}
            for key in order if key in groups}


def measure(name: str, scenes: Optional[int], workers: Optional[int],
            folder: Path) -> Dict[str, Any]:
    path = CONFIG / 'campaigns' / f'{name}.yaml'
    campaign = load_campaign(path, scenes)
    result = run_campaign(campaign, folder / name, workers,
                          spec_text=path.read_text(encoding='utf-8'))
    rows = [r for r in result.rows if int(r['scene']) < campaign.scenes]
    by_variant: Dict[str, List[Mapping[str, Any]]] = {}
    for row in rows:
        by_variant.setdefault(row['variant'], []).append(row)
    return {'campaign': f'config/campaigns/{name}.yaml', 'scenes': campaign.scenes,
            'complete': result.complete,
            'groups': {v: _clearance(rs) for v, rs in by_variant.items()},
            'conditions': _conditions(campaign, rows)}


def faster_than_robot(scenes: int, workers: Optional[int]) -> Dict[str, Any]:
    """Head-on obstacles faster than the robot's top speed, with velocities."""
    base = load_experiment(CROSSING)
    top = base.controller.omega_wheel_max * base.controller.wheel_radius
    doc = yaml.safe_load((CONFIG / 'campaigns' / 'moving_head_on.yaml').read_text())
    doc.update(scenes=scenes, description='head-on, faster than the robot')
    doc['scene']['obstacle_speed'] = [1.05 * top, 1.5 * top]
    doc['variants'] = {'velocity': {'vfo_controller.obstacle_velocity': True}}
    doc.pop('base')
    campaign = parse_campaign(doc, 'moving_faster', base=base)
    with tempfile.TemporaryDirectory() as tmp:
        result = run_campaign(campaign, Path(tmp), workers)
    rows = result.rows
    warned = sum(1 for r in rows if int(r.get('scene_issues') or 0) > 0)
    return {'scenes': scenes, 'robot_top_speed_m_s': top,
            'obstacle_speed_m_s': [1.05 * top, 1.5 * top], 'scene_check_warned': warned,
            **_clearance(rows)}


def figure(path: Path) -> Dict[str, Any]:
    """Draw a crossing run: both laws' paths and the zone every 2 s, coloured by time."""
    exp = load_experiment(CROSSING)
    runs = {}
    for use in (True, False):
        e = dataclasses.replace(exp, controller=dataclasses.replace(
            exp.controller, obstacle_velocity=use))
        runs['velocity' if use else 'static'] = simulate(e)
    motion = runs['velocity'].motion
    fig, ax = plt.subplots(figsize=(8, 4.5))
    times = np.arange(6.0, 26.0, 2.0)
    colours = plt.cm.viridis(np.linspace(0.0, 1.0, len(times)))
    ox, oy, _, _ = motion.positions(times)
    r, R = motion.table[0, 2], motion.table[0, 3]
    for k in range(len(times)):
        for radius, style in ((r, '-'), (R, ':')):
            ax.add_patch(plt.Circle((ox[k, 0], oy[k, 0]), radius, fill=False,
                                    color=colours[k], linestyle=style, linewidth=1.0))
    for label, style in (('velocity', '-'), ('static', '--')):
        truth = runs[label].true_pose
        ax.plot(truth[:, 1], truth[:, 2], style, color='black' if label == 'velocity'
                else 'tab:red', linewidth=1.5,
                label=f'robot, {"law with velocities" if label == "velocity" else "static lists"}')
        at = np.searchsorted(truth[:, 0], times).clip(0, len(truth) - 1)
        ax.scatter(truth[at, 1], truth[at, 2], c=colours, s=18, zorder=3,
                   marker='o' if label == 'velocity' else 's')
    ref = runs['velocity'].trace
    ax.plot(ref['xd_nominal'], ref['yd_nominal'], color='0.6', linewidth=0.8,
            label='p_d(t)')
    sm = plt.cm.ScalarMappable(cmap='viridis',
                               norm=matplotlib.colors.Normalize(times[0], times[-1]))
    fig.colorbar(sm, ax=ax, label='t [s] (zones r solid, R dotted; robot markers)')
    ax.set_aspect('equal')
    ax.set_xlim(0.0, 3.2)
    ax.set_ylim(-1.0, 0.8)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_title('An obstacle crossing the path at 0.1 m/s (config/robot_crossing.yaml)')
    ax.legend(loc='lower right', fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return {label: {'min_clearance_m': run.truth.min_clearance,
                    'delta_steps': run.truth.delta_steps} for label, run in runs.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenes', type=int, default=None, help="default: the files' 1000")
    parser.add_argument('--fast-scenes', type=int, default=50)
    parser.add_argument('--workers', type=int, default=None)
    parser.add_argument('--campaign-dir', type=Path, default=ROOT / 'runs')
    parser.add_argument('--out', type=Path, default=result_path('moving'))
    args = parser.parse_args()
    results: Dict[str, Any] = {name: measure(name, args.scenes, args.workers,
                                             args.campaign_dir) for name in CAMPAIGNS}
    results['faster_than_robot'] = faster_than_robot(args.fast_scenes, args.workers)
    results['figure'] = {'path': str(FIGURE.relative_to(ROOT)), 'runs': figure(FIGURE)}
    write_stamped(args.out, results)


if __name__ == '__main__':
    main()
