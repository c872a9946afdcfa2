"""The docs' result tables, generated from the stamped benchmark files, never typed.

Each table sits in README.md or a docs/*.md file between ``<!-- BEGIN generated:NAME -->``
and ``<!-- END generated:NAME -->`` and is rebuilt from benchmarks/results/*.json (the
parameter tables from the parameter declarations); under each result table a line names
the file, its commit and the command that produced it.

Run: python -m benchmarks.tables            (rewrite every generated table)
     python -m benchmarks.tables --check    (exit 1 if a file differs: the test suite)
"""

from __future__ import annotations

import argparse
from pathlib import Path
import re
import sys
from typing import Any, Callable, Dict, List, Optional, Sequence

from benchmarks.stamped import load_stamped, ROOT

BLOCK = re.compile(r'(<!-- BEGIN generated:(?P<name>[a-z0-9_]+) -->\n)(.*?)'
                   r'(<!-- END generated:(?P=name) -->)', re.S)


load = load_stamped


def documents() -> List[Path]:
    """Return the files that may hold generated tables: README.md and docs/*.md."""
    return [ROOT / 'README.md', *sorted((ROOT / 'docs').glob('*.md'))]


def fmt(value: Any, digits: int = 4) -> str:
    """Format one cell: None as '-', floats to ``digits`` significant figures."""
    if value is None:
        return '-'
    if isinstance(value, bool):
        return 'yes' if value else 'no'
    if isinstance(value, int):
        return f'{value:,}'
    if isinstance(value, float):
        return f'{value:.{digits}g}' if abs(value) < 1e4 else f'{value:,.0f}'
    return str(value)


def table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Return a markdown table."""
    lines = ['| ' + ' | '.join(header) + ' |', '| ' + ' | '.join('---' for _ in header) + ' |']
    lines += ['| ' + ' | '.join(c if isinstance(c, str) else fmt(c) for c in row) + ' |'
              for row in rows]
    return '\n'.join(lines)


#: the command that writes each result file (run from the repository root with the venv's
#: Python); a file's provenance says which command wrote the numbers it holds
COMMANDS = {
    'core': 'python -m benchmarks.core',
    'ros': 'python -m benchmarks.ros',
    'montecarlo': 'python -m benchmarks.montecarlo',
    'campaign': 'python -m benchmarks.campaign',
    'experiments': 'python -m benchmarks.experiments',
    'noise': 'python -m benchmarks.noise --jobs 2',
    'beyond': 'python -m benchmarks.beyond',
    'controllers': 'python -m benchmarks.controllers',
    'options': 'python -m benchmarks.controllers --campaign config/campaigns/options.yaml '
               '--out benchmarks/results/options.json',
    'moving': 'python -m benchmarks.moving',
    'robot_options': 'python -m benchmarks.robot options',
    'robot_montecarlo': 'python -m benchmarks.robot montecarlo',
}


def source(*names: str) -> str:
    """Return the lines naming the files, their commits and commands, and how to re-measure."""
    parts = []
    for name in names:
        data = load(name) or {}
        prov = data.get('provenance', {})
        commit = (prov.get('commit') or 'unknown')[:10]
        dirty = ' (uncommitted changes)' if prov.get('dirty') else ''
        parts.append(f'`benchmarks/results/{name}.json` (commit {commit}{dirty}; '
                     f'`{prov.get("command", "?")}`)')
    again = '; '.join(f'`{COMMANDS[name]}`' for name in names)
    return 'Source: ' + '; '.join(parts) + '.\n\nRe-measure: ' + again + '.'


def missing(name: str) -> str:
    """Say that a result file is not there yet, and which command writes it."""
    return (f'_Not measured yet: run `{COMMANDS[name]}` (it writes '
            f'benchmarks/results/{name}.json)._')


# -- the tables ---------------------------------------------------------------------------
EXPERIMENT_COLUMNS = (
    ('min_clearance_m', 'min clearance l - r [m]'), ('collisions', 'collisions'),
    ('gamma_entries', 'Gamma entries'), ('time_in_gamma_s', 'time in Gamma [s]'),
    ('final_error_m', 'final error to p_d(t) [m]'),
    ('final_error_held_m', 'final error to the held reference [m]'),
    ('rms_error_outside_m', 'RMS error outside D [m]'), ('converged', 'converged'),
    ('convergence_time_s', 'convergence time [s]'),
    ('saturation_fraction', 'steps saturated (s > 1)'), ('peak_w_norm', 'peak ‖w‖'),
    ('wall_clock_s', 'wall clock [s]'))


def experiments(kind: str) -> str:
    data = load('experiments')
    if data is None:
        return missing('experiments')
    rows = [[name[len('experiment'):]] + [run[kind].get(key) for key, _ in EXPERIMENT_COLUMNS]
            for name, run in data.items() if name.startswith('experiment')]
    return (table(['exp'] + [label for _, label in EXPERIMENT_COLUMNS], rows) + '\n\n'
            + source('experiments'))


def fault_sweep() -> str:
    data = load('montecarlo')
    if data is None or 'fault_sweep' not in data:
        return missing('montecarlo')
    groups: Dict[str, List[tuple]] = {}
    for level, row in data['fault_sweep'].items():
        name, value = level.split('=')
        groups.setdefault(name, []).append((float(value), row))
    rows = []
    for name, levels in groups.items():
        levels.sort()
        rows.append([name, ' / '.join(fmt(v) for v, _ in levels),
                     ' / '.join(fmt(r['collisions']) for _, r in levels),
                     ' / '.join(fmt(r['min_clearance_m']) for _, r in levels),
                     ' / '.join(fmt(r['converged_fraction']) for _, r in levels)])
    return (table(['fault', 'levels (SI units)', 'collisions', 'min clearance [m]',
                   'converged fraction'], rows) + '\n\n' + source('montecarlo'))


def robustness() -> str:
    core, mc = load('core'), load('montecarlo')
    if core is None or mc is None:
        return missing('core')
    rows = [
        ['Monte-Carlo scenes (random A1/A3 scenes, 22 ms delay, 1 % frame loss)',
         mc.get('montecarlo_scenes'), '>= 1000'],
        ['... collisions (true motion at every 512 Hz drive step)',
         mc.get('montecarlo_collisions'), '0'],
        ['... min clearance over all scenes [m]', mc.get('montecarlo_min_clearance_m'), '> 0'],
        ['... converged (true pose within 1 cm of the held reference, 20 s after Gamma)',
         mc.get('montecarlo_converged_fraction'), '>= 0.99'],
        ['one control step, 1 obstacle (lowest of 5 medians) [µs]', core.get('step_us_m1'),
         '<= 15'],
        ['one control step, 10,000 obstacles packed round the path (lowest of 5 medians) '
         '[µs]', core.get('step_us_m10000'), '<= 500'],
        ['offline simulator, 30 s of experiment 1 [s]', core.get('sim_s_30s'), '<= 0.2'],
    ]
    return table(['measure', 'value', 'goal'], rows) + '\n\n' + source('core', 'montecarlo')


def ros_latency() -> str:
    data = load('ros')
    if data is None:
        return missing('ros')
    goals = data.get('goals', [])
    rows = [[g.get('what', g.get('name')), g.get('measured'), g.get('goal'),
             'met' if g.get('met') else 'not met'] for g in goals]
    return table(['measure', 'measured', 'goal', ''], rows) + '\n\n' + source('ros')


def ros_scheduling() -> str:
    """Return the jitter part's runs side by side: each configuration and its floor."""
    data = load('ros')
    if data is None:
        return missing('ros')
    rows = [[f'{run.get("scheduling", key)}, {run.get("lists", "-")}',
             run.get('pooled_jitter_at_controller_p99_ms'),
             ' / '.join(fmt(v) for v in run.get('round_p99_ms', [])),
             run.get('floor_pooled_jitter_p99_ms'),
             ' / '.join(fmt(v) for v in run.get('floor_round_p99_ms', []))]
            for key, run in data.get('jitter', {}).items()]
    header = ['scheduling (controller and floor), obstacles republished',
              'controller jitter p99, pooled [ms]',
              'each round [ms]', 'floor jitter p99, pooled [ms]', 'each round [ms]']
    return table(header, rows) + '\n\n' + source('ros')


def ros_contention() -> str:
    """Return the contention part's runs: each target and scheduling beside the echo floor."""
    data = load('ros')
    if data is None:
        return missing('ros')
    runs = data.get('contention', {})
    if not runs:
        return ('_Not measured yet in benchmarks/results/ros.json: run `python -m '
                'benchmarks.ros` (its contention part)._')
    rows = []
    for run in runs.values():
        s, d = run.get('stream', {}), run.get('diagnostics', {})
        rows.append([run.get('target'), run.get('obstacles'), run.get('scheduling'),
                     run.get('probe_scheduling', 'normal scheduling'),
                     run.get('load_kind', 'busy'),
                     run.get('dds_transports', 'shared memory + UDPv4 (LOCALHOST)'),
                     s.get('largest_gap_ms'),
                     s.get('largest_gap_at_controller_ms', '-'),
                     s.get('source_largest_gap_ms', '-'),
                     s.get('fresh_rate_hz'), d.get('dropped_poses_minute', '-'),
                     d.get('reference_in_force_s', '-'), d.get('obstacles_in_force_s', '-')])
    header = ['target', 'obstacles', 'scheduling', 'probe (pose source, subscriber)', 'load',
              'DDS transports', 'largest gap at the subscriber [ms]',
              'largest gap at the controller [ms]', "pose source's largest pause [ms]",
              'fresh commands [Hz]', 'stale poses dropped (minute)', 'Path in force [s]',
              'obstacles in force [s]']
    return table(header, rows) + '\n\n' + source('ros')


def _times(value: Any, ref: Any) -> str:
    """Format ``value`` with its ratio to ``ref`` ('2.09 (1.01x)')."""
    if value is None or not ref:
        return fmt(value)
    return f'{fmt(value)} ({value / ref:.2f}x)'


def noise_goals() -> str:
    data = load('noise')
    if data is None or 'goal_table' not in data:
        return missing('noise')
    rows = []
    for name, row in data['goal_table'].items():
        ref = data['goal_table'][name.split(',')[0] + ", no noise, the paper's law"]
        if 'goals' not in row:
            verdict = 'reference' if name.endswith("the paper's law") else '-'
        elif row['all_goals_met']:
            verdict = 'met'
        else:
            verdict = 'missed: ' + ', '.join(k for k, g in row['goals'].items()
                                             if not g['pass'])
        rows.append([name, _times(row['u1_sign_changes_per_s'], ref['u1_sign_changes_per_s']),
                     _times(round(row['wheel_total_variation']), ref['wheel_total_variation']),
                     row['final_error_m'], row['final_error_max_m'], row['min_clearance_m'],
                     row['collisions'], f'{row["converged"]} / {row["seeds"]}',
                     row['gamma_entries'], verdict])
    seeds = next(iter(data['goal_table'].values()))['seeds']
    header = [f'run (mean of {seeds} seeds)', 'u1 sign changes / s', 'wheel command total '
              'variation [rad/s]', 'final error to p_d(t), mean [m]', '... worst [m]',
              'min clearance, worst [m]', 'collisions', 'converged', 'Gamma entries', 'goals']
    return table(header, rows) + '\n\n' + source('noise')


def noise_sweep() -> str:
    data = load('noise')
    if data is None or 'fault_sweep' not in data:
        return missing('noise')
    groups: Dict[tuple, List[tuple]] = {}
    for label, row in data['fault_sweep'].items():
        variant, level = label.split(' ', 1)
        name, value = level.split('=')
        groups.setdefault((name, variant), []).append((float(value), row))
    rows = []
    for (name, variant), levels in groups.items():
        levels.sort()
        rows.append([name, variant.replace('_', ' '), ' / '.join(fmt(v) for v, _ in levels)]
                    + [' / '.join(fmt(r[key]) for _, r in levels)
                       for key in ('collisions', 'min_clearance_m', 'converged_fraction',
                                   'u1_sign_changes_per_s', 'wheel_total_variation')])
    return (table(['fault', 'pose filter + hysteresis', 'levels (SI units)', 'collisions',
                   'min clearance [m]', 'converged fraction', 'u1 sign changes / s (mean)',
                   'wheel total variation (mean) [rad/s]'], rows) + '\n\n' + source('noise'))


def noise_montecarlo() -> str:
    data = load('noise')
    if data is None or 'montecarlo' not in data:
        return missing('noise')
    mc = data['montecarlo']
    rows = [[key.replace('_', ' '), mc[key]['scenes'], mc[key]['collisions'],
             mc[key]['min_clearance_m'], mc[key]['converged_fraction'], mc[key]['deadlocks'],
             'met' if mc[key]['pass'] else 'not met']
            for key in ('options_off', 'options_on') if key in mc]
    return (table(['pose filter + hysteresis', 'scenes (5 mm / 0.01 rad noise)', 'collisions',
                   'min clearance [m]', 'converged fraction', 'deadlocks',
                   'goal (0 collisions, >= 0.99 converged)'], rows)
            + '\n\n' + source('noise'))


def controllers(name: str = 'controllers') -> str:
    """Return the variants of a campaign compared on the same scenes."""
    data = load(name)
    if data is None:
        return missing(name)
    keys = ('collision_runs', 'min_clearance_m', 'mean_min_clearance_m', 'converged_fraction',
            'deadlocks', 'median_convergence_time_s', 'mean_rms_error_outside_m',
            'mean_u1_sign_changes_per_s', 'mean_wheel_total_variation')
    rows = [[label.replace('_', ' ')] + [g.get(k) for k in keys]
            for label, g in data['groups'].items()]
    header = [f'variant ({data["scenes"]} scenes each)', 'runs with collisions',
              'min clearance [m]', 'mean min clearance [m]', 'converged',
              'deadlocks (10 s in Gamma at the end)', 'median convergence time [s]',
              'RMS error outside D [m]', 'u1 sign changes / s', 'wheel total variation [rad/s]']
    return table(header, rows) + '\n\n' + source(name)


MOVING_KEYS = ('runs', 'collision_runs', 'collision_steps', 'min_clearance_m',
               'p5_clearance_m', 'median_clearance_m')
MOVING_HEADER = ['runs', 'runs with collisions', 'drive steps in Delta',
                 'true min clearance [m]', '5th percentile [m]', 'median [m]']
MOVING_VARIANTS = {'velocity': 'with velocities', 'static': 'lists as static'}


def moving() -> str:
    """Return one row per moving-obstacle campaign and variant, and the condition rows."""
    data = load('moving')
    if data is None:
        return missing('moving')
    rows, conditions = [], []
    for name in ('moving_crossing', 'moving_head_on'):
        c = data[name]
        title = name[len('moving_'):].replace('_', '-')
        for variant, g in c['groups'].items():
            rows.append([f'{title} ({c["scenes"]} scenes), {MOVING_VARIANTS[variant]}']
                        + [g.get(k) for k in MOVING_KEYS])
        for condition, by in c['conditions'].items():
            conditions.append([f'{title}: {condition}'] + [
                f'{fmt(by[v]["collision_runs"])} / {fmt(by[v]["runs"])}, '
                f'{fmt(by[v]["min_clearance_m"])}' if v in by else '-'
                for v in MOVING_VARIANTS])
    f = data['faster_than_robot']
    rows.append([f'head-on faster than the robot ({f["scenes"]} scenes, '
                 f'{fmt(f["obstacle_speed_m_s"][0], 3)}-{fmt(f["obstacle_speed_m_s"][1], 3)} m/s '
                 f'> {fmt(f["robot_top_speed_m_s"], 3)} m/s), with velocities']
                + [f.get(k) for k in MOVING_KEYS])
    note = (f'The scene check warned of {fmt(f["scene_check_warned"])} of the '
            f'{fmt(f["scenes"])} scenes faster than the robot.')
    return (table(['campaign, law'] + MOVING_HEADER, rows) + '\n\n'
            + table(['condition', 'with velocities: runs with collisions, min clearance [m]',
                     'lists as static: runs with collisions, min clearance [m]'], conditions)
            + '\n\n' + note + '\n\n' + source('moving'))


def parameters() -> str:
    """Return every node's parameter table (from the dataclasses, not a benchmark)."""
    from vfo_avoid_ros.app.docs import node_parameter_sets, parameter_table

    blocks = [f'## `{node}`\n\n{parameter_table(classes)}'
              for node, classes in node_parameter_sets()]
    return '\n\n'.join(blocks)


def guarantee() -> str:
    data = load('montecarlo')
    if data is None or 'guarantee' not in data:
        return missing('montecarlo')
    g = data['guarantee']
    rows = [[label.replace('_', ' '), row['runs'], row['collision_steps'],
             row['min_clearance_m'], row['converged_fraction']]
            for label, row in g['groups'].items()]
    rows.append(['all', g['runs'], g['collision_steps'], g['min_clearance_m'],
                 g['converged_fraction']])
    return (table(['runs', 'count', 'drive steps in Delta', 'true min clearance [m]',
                   'converged (true pose)'], rows) + '\n\n'
            + 'Goal: 0 drive steps in Delta, converged >= 0.99 over >= 1,000 runs.\n\n'
            + source('montecarlo'))


def campaign_scaling() -> str:
    data = load('campaign')
    if data is None:
        return missing('campaign')
    rows = [[way.replace('_', ' '), w.get('scenes_per_s'), w.get('speedup'),
             w.get('cluster_start_s')] for way, w in data['ways'].items()]
    load_avg = data.get('load_average_1_5_15_min', {}).get('before')
    note = (f'{data["scenes"]} scenes of {data["scene_duration_s"]:g} s, best of '
            f'{data["rounds"]} rounds, {data["cpus"]} CPUs; identical rows every way: '
            f'{fmt(data["same_rows_every_way"])}; load average before: {load_avg}.')
    return (table(['how', 'scenes / s', 'speed-up', 'cluster start [s]'], rows) + '\n\n'
            + note + '\n\n' + source('campaign'))


def beyond() -> str:
    data = load('beyond')
    if data is None:
        return missing('beyond')
    keys = (('min_clearance_m', 'worst min clearance [m]'), ('peak_w_norm', 'peak ‖w‖'),
            ('u1_sign_changes_per_s', 'u1 sign changes / s'),
            ('wheel_total_variation', 'wheel command total variation [rad/s]'),
            ('rms_error_outside_m', 'RMS error outside D [m]'),
            ('final_error_m', 'final error to p_d(t) [m]'))
    rows = [[name] + [row.get(k) for k, _ in keys] for name, row in data['rows'].items()]
    return (table(['experiment 5, mean of drive seeds 1-10'] + [label for _, label in keys],
                  rows) + '\n\n' + source('beyond'))


def deadlocks() -> str:
    data = load('montecarlo')
    if data is None or 'deadlock_free_freezing' not in data:
        return missing('montecarlo')
    rows = [[label.replace('_', ' '), g.get('scenes'), g.get('deadlocks'), g.get('collisions'),
             g.get('converged_fraction')]
            for label, g in data['deadlock_free_freezing'].items()]
    return (table(['deadlock-free freezing', 'scenes (A1 violated)', 'deadlocks',
                   'drive steps in Delta', 'converged'], rows) + '\n\n' + source('montecarlo'))


#: the columns of the robot tables: key of benchmarks.robot.judge -> header
ROBOT_COLUMNS = (('runs', 'runs'), ('collision_runs', 'runs with a collision'),
                 ('min_clearance_m', 'min clearance [m]'),
                 ('arrived_fraction', 'end within 1 cm'),
                 ('median_end_error_m', 'median end error [m]'),
                 ('at_most_one_turn_fraction', '<= 1 turn in place'),
                 ('max_turns_in_place', 'most turns in place'),
                 ('stuck_runs', 'not within 1 cm'),
                 ('stuck_in_gamma_at_end', '... in Gamma at the end'),
                 ('stuck_flagged_fraction', '... flagged (ERROR)'),
                 ('stuck_warned_fraction', '... warned (WARN or ERROR)'),
                 ('started_in_delta', 'started inside Delta'),
                 ('flagged_arrived_runs', 'arrived, flagged on the way'))


def _robot_rows(groups: Dict[str, Dict[str, Any]], prefix: str = '') -> List[List[Any]]:
    return [[prefix + name.replace('_', ' ')] + [g.get(k) for k, _ in ROBOT_COLUMNS]
            for name, g in groups.items()]


def robot_options() -> str:
    data = load('robot_options')
    if data is None:
        return missing('robot_options')
    return (table(['variant (option, noise)'] + [h for _, h in ROBOT_COLUMNS],
                  _robot_rows(data['variants'])) + '\n\n' + source('robot_options'))


def robot_montecarlo() -> str:
    data = load('robot_montecarlo')
    if data is None:
        return missing('robot_montecarlo')
    rows = []
    for name, campaign in data['campaigns'].items():
        rows += _robot_rows(campaign['variants'], f'{name.replace("_", " ")}: ')
    rows += _robot_rows({'all runs': data['total']})
    goals = ['goal', '', '0', '> 0', '>= 0.99', '', '>= 0.99', '', '', '', '1', '', '', '']
    return (table(['campaign: noise'] + [h for _, h in ROBOT_COLUMNS], rows + [goals])
            + '\n\n' + source('robot_montecarlo'))


TABLES: Dict[str, Callable[[], str]] = {
    'robot_options': robot_options,
    'robot_montecarlo': robot_montecarlo,
    'deadlocks': deadlocks,
    'beyond': beyond,
    'options': lambda: controllers('options'),
    'guarantee': guarantee,
    'campaign_scaling': campaign_scaling,
    'parameters': parameters,
    'fault_sweep': fault_sweep,
    'robustness': robustness,
    'ros_latency': ros_latency,
    'ros_scheduling': ros_scheduling,
    'ros_contention': ros_contention,
    'experiments_ros': lambda: experiments('ros'),
    'experiments_offline': lambda: experiments('offline'),
    'noise_goals': noise_goals,
    'noise_sweep': noise_sweep,
    'noise_montecarlo': noise_montecarlo,
    'controllers': controllers,
    'moving': moving,
}


def render(text: str, tables: Dict[str, Callable[[], str]]) -> str:
    """Return ``text`` with every generated block rebuilt."""
    def one(m: 're.Match[str]') -> str:
        name = m.group('name')
        if name not in tables:
            raise KeyError(f'block {name!r} has no generator in benchmarks/tables.py')
        return m.group(1) + tables[name]().rstrip() + '\n' + m.group(4)
    return BLOCK.sub(one, text)


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--check', action='store_true',
                        help='exit 1 when a file differs from the benchmark files')
    args = parser.parse_args(argv)
    stale = []
    for path in documents():
        text = path.read_text()
        new = render(text, TABLES)
        if new == text:
            continue
        stale.append(str(path.relative_to(ROOT)))
        if not args.check:
            path.write_text(new)
    if args.check and stale:
        print(f'generated tables differ from benchmarks/results/*.json in {", ".join(stale)}:'
              ' run python -m benchmarks.tables', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
