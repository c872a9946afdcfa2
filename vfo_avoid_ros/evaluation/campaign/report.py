"""What a campaign folder shows: summary.json, a comparison table, figures.

The runs of one sweep point and variant form a group. Each group is reduced to the
measures of ``COMPARE_KEYS``: collisions, clearance, convergence, tracking error and
chattering. They go to summary.json (with the failures, the campaign file as read and the
provenance stamp), to table.md (a Markdown table, one row per group) and to the printed
table. The figures are matplotlib Figures rendered by Agg, one set per folder:
``clearance_histogram.png`` and ``convergence_cdf.png`` (one curve per variant, over all
points), ``vs_<parameter>.png`` (the measures against each swept parameter, one line per
variant) and, with several variants, ``variants.png``. ``read_folder`` reads a campaign
folder back (``vfo_avoid compare``), also one that was interrupted.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
from vfo_avoid_ros.evaluation.campaign.engine import CampaignResult
from vfo_avoid_ros.evaluation.campaign.results import ResultsFile
from vfo_avoid_ros.evaluation.campaign.spec import BASE_VARIANT, Campaign
from vfo_avoid_ros.evaluation.campaign.values import CampaignError
from vfo_avoid_ros.evaluation.provenance import stamp

#: the measures of a group of runs, in table order
COMPARE_KEYS: Tuple[str, ...] = (
    'runs', 'errors', 'collision_runs', 'collision_steps', 'min_clearance_m',
    'mean_min_clearance_m', 'converged_fraction', 'converged_nominal_fraction', 'deadlocks',
    'median_convergence_time_s', 'mean_rms_error_outside_m', 'mean_final_error_m',
    'mean_u1_sign_changes_per_s', 'mean_wheel_total_variation', 'mean_saturation_fraction',
    'failures',
)
#: (key, column title) of table.md
MARKDOWN_COLUMNS: Tuple[Tuple[str, str], ...] = (
    ('runs', 'runs'), ('collision_runs', 'runs with collisions'),
    ('min_clearance_m', 'min clearance [m]'), ('mean_min_clearance_m', 'mean min clearance [m]'),
    ('converged_fraction', 'converged'), ('deadlocks', 'deadlocks'),
    ('mean_rms_error_outside_m', 'RMS error outside D [m]'),
    ('mean_final_error_m', 'final error [m]'),
    ('mean_u1_sign_changes_per_s', 'u1 sign changes [1/s]'),
    ('mean_wheel_total_variation', 'wheel total variation [rad/s]'),
)
#: (key, axis label) of the panels of vs_<parameter>.png and variants.png
PANELS: Tuple[Tuple[str, str], ...] = (
    ('min_clearance_m', 'min clearance [m]'), ('converged_fraction', 'converged fraction'),
    ('mean_rms_error_outside_m', 'RMS error outside D [m]'),
    ('mean_u1_sign_changes_per_s', 'u1 sign changes [1/s]'),
)
DPI = 110
#: at most this many failures are listed in summary.json (all are in results.csv)
LISTED_FAILURES = 200

Row = Mapping[str, Any]


def _values(rows: Sequence[Row], key: str) -> np.ndarray:
    vals = [r.get(key) for r in rows if not r.get('error')]
    return np.array([float(v) for v in vals if v is not None and math.isfinite(float(v))])


def _mean(rows: Sequence[Row], key: str) -> Optional[float]:
    vals = _values(rows, key)
    return float(np.mean(vals)) if vals.size else None


def aggregate(rows: Sequence[Row]) -> Dict[str, Any]:
    """Reduce the rows of a group of runs to the measures of COMPARE_KEYS."""
    ok = [r for r in rows if not r.get('error')]
    n = max(1, len(ok))
    clearance = _values(ok, 'min_clearance_m')
    converged = _values([r for r in ok if r.get('converged')], 'convergence_time_s')
    return {
        'runs': len(rows),
        'errors': len(rows) - len(ok),
        'collision_runs': sum(1 for r in ok if (r.get('collisions') or 0) > 0),
        'collision_steps': int(sum(r.get('collisions') or 0 for r in ok)),
        'min_clearance_m': float(clearance.min()) if clearance.size else None,
        'mean_min_clearance_m': float(clearance.mean()) if clearance.size else None,
        'converged_fraction': sum(bool(r.get('converged_in_window')) for r in ok) / n,
        'converged_nominal_fraction': sum(bool(r.get('converged_nominal')) for r in ok) / n,
        'deadlocks': sum(bool(r.get('deadlocked')) for r in ok),
        'median_convergence_time_s': float(np.median(converged)) if converged.size else None,
        'mean_rms_error_outside_m': _mean(ok, 'rms_error_outside_m'),
        'mean_final_error_m': _mean(ok, 'final_error_m'),
        'mean_u1_sign_changes_per_s': _mean(ok, 'u1_sign_changes_per_s'),
        'mean_wheel_total_variation': _mean(ok, 'wheel_total_variation'),
        'mean_saturation_fraction': _mean(ok, 'saturation_fraction'),
        'failures': sum(bool(r.get('failed')) for r in rows),
    }


def _generic_label(rows: Sequence[Row]) -> Callable[[Row], str]:
    """Label rows by variant and point when the campaign that wrote them is not at hand."""
    variants = {r['variant'] for r in rows}
    points = {r['point'] for r in rows}

    def label(row: Row) -> str:
        parts = []
        if len(variants) > 1 or row['variant'] != BASE_VARIANT:
            parts.append(str(row['variant']))
        if len(points) > 1:
            parts.append(f'p{row["point"]}')
        return ' '.join(parts) or 'all'
    return label


def groups(rows: Sequence[Row], label: Callable[[Row], str]) -> Dict[str, Dict[str, Any]]:
    """Return label -> aggregate of the rows, labels in the order the rows first give them."""
    members: Dict[str, List[Row]] = {}
    for row in rows:
        members.setdefault(label(row), []).append(row)
    return {name: aggregate(group) for name, group in members.items()}


def campaign_labels(campaign: Campaign) -> Callable[[Row], str]:
    """Label rows as the campaign names its groups (Campaign.group_label)."""
    return lambda row: campaign.group_label(int(row['point']), str(row['variant']))


def _jsonable(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value


def summary(result: CampaignResult) -> Dict[str, Any]:
    """Return summary.json of a campaign run (JSON-safe)."""
    c = result.campaign
    rows = result.rows
    label = campaign_labels(c)
    new = len(rows) - result.resumed
    scene_count = len({r['scene'] for r in rows})
    fails = [r for r in rows if r.get('failed')]
    listed = [{k: r.get(k) for k in ('run', 'seed_file', 'collisions', 'min_clearance_m',
                                     'converged_in_window', 'deadlocked', 'error')}
              for r in fails[:LISTED_FAILURES]]
    out = {
        'campaign': c.name, 'description': c.description, 'generator': c.generator,
        'seed': c.seed, 'scenes': c.scenes, 'points': len(c.points),
        'variants': list(c.variants), 'swept': list(c.parameters), 'sweep_mode': c.sweep_mode,
        'runs': result.total, 'done': len(rows), 'resumed': result.resumed,
        'complete': result.complete, 'wall_s': round(result.wall_s, 3),
        'runs_per_s': round(new / result.wall_s, 3) if new and result.wall_s > 0 else None,
        'scenes_done': scene_count, 'workers': result.workers, 'scheduler': result.scheduler,
        'labels': {f'{r["point"]}/{r["variant"]}': label(r) for r in rows},
        'groups': groups(rows, label), 'totals': aggregate(rows),
        'failures': listed, 'failures_total': len(fails),
        'base_file': c.base_file, 'spec': c.spec,
        'provenance': stamp(Path(__file__).resolve().parent),
    }
    return _jsonable(out)


def _md(value: Any) -> str:
    if value is None:
        return '-'
    if isinstance(value, bool):
        return 'yes' if value else 'no'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f'{value:.4g}'
    return str(value)


def markdown_table(table: Mapping[str, Mapping[str, Any]]) -> str:
    """Return the groups as a Markdown table, one row per group."""
    head = '| group | ' + ' | '.join(title for _, title in MARKDOWN_COLUMNS) + ' |'
    rule = '| --- ' * (len(MARKDOWN_COLUMNS) + 1) + '|'
    lines = [head, rule]
    for name, agg in table.items():
        lines.append(f'| {name} | ' + ' | '.join(_md(agg.get(k)) for k, _ in MARKDOWN_COLUMNS)
                     + ' |')
    return '\n'.join(lines) + '\n'


# -- figures ---------------------------------------------------------------------------------
def _by_variant(rows: Sequence[Row]) -> Dict[str, List[Row]]:
    out: Dict[str, List[Row]] = {}
    for row in rows:
        out.setdefault(str(row['variant']), []).append(row)
    return out


def clearance_histogram(series: Mapping[str, Sequence[Row]], title: str = '') -> Any:
    """Plot a histogram of the runs' true minimum clearance, one outline per series."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.0), layout='constrained')
    ax = fig.add_subplot()
    data = {k: _values(v, 'min_clearance_m') for k, v in series.items()}
    every = np.concatenate([d for d in data.values() if d.size] or [np.zeros(1)])
    bins = np.histogram_bin_edges(every, bins=40)
    for name, values in data.items():
        if values.size:
            ax.hist(values, bins=bins, histtype='step', linewidth=1.4,
                    label=f'{name} (n={values.size})')
    ax.axvline(0.0, color='r', linewidth=0.8, linestyle=':', label='collision (l = r)')
    ax.set_xlabel('true minimum clearance l - r over the run [m]')
    ax.set_ylabel('runs')
    ax.set_title(title or 'Clearance')
    ax.legend(fontsize='small')
    return fig


def convergence_cdf(series: Mapping[str, Sequence[Row]], title: str = '') -> Any:
    """Plot the fraction of runs converged (held reference, 1 cm) by each time, per series."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.0), layout='constrained')
    ax = fig.add_subplot()
    horizon = 0.0
    for name, rows in series.items():
        ok = [r for r in rows if not r.get('error')]
        times = np.sort(_values([r for r in ok if r.get('converged')], 'convergence_time_s'))
        durations = _values(ok, 'duration_s')
        horizon = max(horizon, float(durations.max()) if durations.size else 0.0,
                      float(times.max()) if times.size else 0.0)
        if not ok:
            continue
        frac = np.arange(1, times.size + 1) / len(ok)
        ax.step(np.concatenate([[0.0], times, [horizon]]),
                np.concatenate([[0.0], frac, [frac[-1] if frac.size else 0.0]]),
                where='post', label=f'{name} ({times.size}/{len(ok)})')
    ax.set_xlim(0.0, horizon or 1.0)
    ax.set_ylim(0.0, 1.02)
    ax.set_xlabel('convergence time [s] (||e|| < 1 cm from then on, held reference)')
    ax.set_ylabel('fraction of runs converged')
    ax.set_title(title or 'Convergence')
    ax.legend(fontsize='small', loc='lower right')
    return fig


def _numeric(values: Sequence[Any]) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def parameter_figure(rows: Sequence[Row], parameter: str, each: bool,
                     markers_only: bool = False, title: str = '') -> Any:
    """Plot the group measures against one swept parameter, one line per variant.

    ``each`` (sweep mode each): only the rows where this parameter was the one varied.
    Other swept parameters are pooled (the marginal over them).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 2.4 * len(PANELS)), layout='constrained')
    axes = fig.subplots(len(PANELS), 1, sharex=True, squeeze=False)[:, 0]
    use = [r for r in rows if not each or r.get('varied') == parameter]
    levels = sorted({json.dumps(r.get(parameter)) for r in use})
    values = [json.loads(v) for v in levels]
    numeric = _numeric(values)
    if numeric:
        order = sorted(range(len(values)), key=lambda i: values[i])
        values = [values[i] for i in order]
    for variant, members in _by_variant(use).items():
        xs, ys = [], {k: [] for k, _ in PANELS}
        for i, value in enumerate(values):
            at = [r for r in members if r.get(parameter) == value]
            if not at:
                continue
            agg = aggregate(at)
            xs.append(value if numeric else i)
            for key, _ in PANELS:
                ys[key].append(np.nan if agg[key] is None else agg[key])
        for ax, (key, _) in zip(axes, PANELS):
            ax.plot(xs, ys[key], 'o' if markers_only else 'o-', markersize=4, label=variant)
    for ax, (_, label) in zip(axes, PANELS):
        ax.set_ylabel(label, fontsize='small')
        ax.grid(True, alpha=0.3)
    if not numeric:
        axes[-1].set_xticks(range(len(values)), [str(v) for v in values])
    axes[-1].set_xlabel(parameter)
    axes[0].legend(fontsize='small', loc='upper left', bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(title or f'Measures against {parameter}')
    return fig


def variants_figure(table: Mapping[str, Mapping[str, Any]], title: str = '') -> Any:
    """Plot bars of the measures per group (the controller comparison)."""
    from matplotlib.figure import Figure

    keys = (('collision_runs', 'runs with collisions'),) + PANELS
    fig = Figure(figsize=(max(6.0, 0.9 * len(table) + 3.0), 2.2 * len(keys)),
                 layout='constrained')
    axes = fig.subplots(len(keys), 1, sharex=True, squeeze=False)[:, 0]
    names = list(table)
    for ax, (key, label) in zip(axes, keys):
        vals = [np.nan if table[n].get(key) is None else table[n][key] for n in names]
        ax.bar(range(len(names)), vals, color='C0')
        ax.set_ylabel(label, fontsize='small')
        ax.grid(True, axis='y', alpha=0.3)
    axes[-1].set_xticks(range(len(names)), names, rotation=30, ha='right')
    fig.suptitle(title or 'Comparison')
    return fig


def _slug(name: str) -> str:
    return ''.join(c if c.isalnum() or c in '_-' else '_' for c in name.split('.')[-1])


def write_figures(rows: Sequence[Row], out: Path, table: Mapping[str, Mapping[str, Any]],
                  parameters: Sequence[str] = (), each: bool = False,
                  markers_only: bool = False, title: str = '') -> List[Path]:
    """Write the campaign figures into ``out``; return their paths."""
    out.mkdir(parents=True, exist_ok=True)
    series = _by_variant(rows)
    figures = {'clearance_histogram': clearance_histogram(series, f'{title}: clearance'),
               'convergence_cdf': convergence_cdf(series, f'{title}: convergence')}
    for parameter in parameters:
        figures[f'vs_{_slug(parameter)}'] = parameter_figure(rows, parameter, each,
                                                             markers_only, title)
    if len(series) > 1:
        figures['variants'] = variants_figure(table, f'{title}: per group')
    paths = []
    for name, fig in figures.items():
        path = out / f'{name}.png'
        fig.savefig(path, dpi=DPI)
        paths.append(path)
    return paths


def write_report(result: CampaignResult, figures: bool = True) -> Dict[str, Any]:
    """Write summary.json, table.md and figures/ of a campaign run; return the summary."""
    out = result.out
    data = summary(result)
    (out / 'summary.json').write_text(json.dumps(data, indent=2, allow_nan=False) + '\n')
    (out / 'table.md').write_text(markdown_table(data['groups']))
    if figures and result.rows:
        c = result.campaign
        write_figures(result.rows, out / 'figures', data['groups'], c.parameters,
                      c.sweep_mode == 'each', c.sweep_mode == 'random', c.name)
    return data


# -- reading a folder back -------------------------------------------------------------------
def is_campaign_folder(path: Path) -> bool:
    """Test whether ``path`` is a folder written by ``vfo_avoid campaign``."""
    path = Path(path)
    return path.is_dir() and (path / 'campaign.json').is_file()


def read_folder(path: Path) -> Tuple[List[Dict[str, Any]], Dict[str, Dict[str, Any]]]:
    """Return (rows, groups) of a campaign folder, from results.csv (finished or not)."""
    path = Path(path)
    results = path / 'results.csv'
    if not results.exists():
        raise CampaignError(f'{path}: no results.csv yet')
    with open(results, encoding='utf-8', newline='') as f:
        header = next(csv.reader(f), [])
    rows = ResultsFile(results, header).read()
    names: Dict[str, str] = {}
    summary_path = path / 'summary.json'
    if summary_path.exists():
        names = json.loads(summary_path.read_text()).get('labels', {})
    generic = _generic_label(rows) if rows else None

    def label(row: Row) -> str:
        return names.get(f'{row["point"]}/{row["variant"]}') or generic(row)
    return rows, groups(rows, label)


def compare_folders(paths: Sequence[Path]) -> Tuple[Dict[str, Dict[str, Any]], List[Dict]]:
    """Return (groups, rows) of several campaign folders, labelled FOLDER/GROUP when many.

    In the rows the variant becomes FOLDER/VARIANT, so the figures tell the folders apart.
    """
    table: Dict[str, Dict[str, Any]] = {}
    every: List[Dict[str, Any]] = []
    names = [Path(p).resolve().name for p in paths]
    if len(set(names)) < len(names):
        names = [str(p) for p in paths]
    for path, name in zip(paths, names):
        rows, found = read_folder(Path(path))
        for label, agg in found.items():
            table[f'{name}/{label}' if len(paths) > 1 else label] = agg
        if len(paths) > 1:
            rows = [{**r, 'variant': f'{name}/{r["variant"]}'} for r in rows]
        every.extend(rows)
    return table, every
