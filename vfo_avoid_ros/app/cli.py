"""The ``vfo_avoid`` command: simulate, run, record, analyse, compare, replay, recover."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
import sys
import traceback
from typing import Any, List, Optional

from vfo_avoid_ros.app.errors import BAD_INPUT, exit_code, FAILED, INTERRUPTED, one_line
from vfo_avoid_ros.app.outputs import check_apart, claim_outputs, staged_output


def _progress_bar(total: float, label: str):
    """Return a tqdm bar over simulated seconds and its update callback."""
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
    from vfo_avoid_ros.config.params_file import load_experiment
    from vfo_avoid_ros.evaluation.report import print_table, write_run
    from vfo_avoid_ros.plant.simulator import simulate

    out = Path(args.out)
    claim_outputs([out / 'summary.json', out / 'figures'], args.overwrite)
    experiment = load_experiment(args.config)
    duration = experiment.duration if args.duration is None else args.duration
    controller = checked_scene(experiment, duration)
    with staged_output(out, ['summary.json', 'figures'], args.overwrite,
                       [Path(args.config)]) as stage:
        bar, update = _progress_bar(duration, 'simulate')
        try:
            result = simulate(experiment, duration, progress=update, controller=controller)
        finally:
            bar.close()
        for issue in result.issues:
            print(issue, file=sys.stderr)
        extra = {'saddle_events': [vars(e) for e in result.saddle_events],
                 'frames_sent': result.frames_sent, 'frames_lost': result.frames_lost,
                 'scene_issues': [str(i) for i in result.issues],
                 'source': 'offline simulator'}
        summary = write_run(stage, result.trace, result.obstacles,
                            experiment.controller.omega_wheel_max, Path(args.config).stem,
                            extra, true_pose=result.true_pose, truth=result.truth.as_dict(),
                            robot_radius=experiment.controller.robot_radius)
    print_table(Path(args.config).stem, summary)
    return 0


def checked_scene(experiment: Any, duration: float) -> Any:
    """Return the experiment's controller; ValueError for a scene that cannot run.

    The first finding of level 'error' of the scene checks (a start inside Delta, a
    reference that stops) or a reference faster than the robot's wheels allow.
    """
    from vfo_avoid_ros.control.scene import check_reference_speed
    from vfo_avoid_ros.plant.simulator import build_controller, scene_issues

    controller = build_controller(experiment, duration)
    c = experiment.controller
    issues = scene_issues(experiment, controller, duration) + check_reference_speed(
        controller.schedule.reference, c.omega_wheel_max, c.wheel_radius, duration)
    errors = [issue for issue in issues if issue.level == 'error']
    if errors:
        more = f' (and {len(errors) - 1} more)' if len(errors) > 1 else ''
        raise ValueError(f'{errors[0]}{more}')
    return controller


def cmd_experiment(args: argparse.Namespace) -> int:
    """Run an experiment through the ROS nodes, record it to a bag, analyse it."""
    from vfo_avoid_ros.app.experiment_run import run_experiment
    from vfo_avoid_ros.config.params_file import load_experiment

    out = Path(args.out)
    names = ['bag', 'summary.json', 'figures', 'params.yaml']
    claim_outputs([out / name for name in names], args.overwrite)
    experiment = load_experiment(args.config)   # a refused file leaves everything as it was
    checked_scene(experiment, experiment.duration if args.duration is None else args.duration)
    with staged_output(out, names, args.overwrite, [Path(args.config)],
                       keep_interrupted=True) as stage:
        run_experiment(Path(args.config), stage, args.duration, args.real_time,
                       shown_as=out)
    return 0


def cmd_analyse(args: argparse.Namespace) -> int:
    """Metrics and figures of a recorded bag."""
    from vfo_avoid_ros.bag.analysis import load_run
    from vfo_avoid_ros.evaluation.report import print_table, write_run

    bag = Path(args.bag)
    out = Path(args.out) if args.out else bag.parent / (bag.name + '_analysis')
    names = ['summary.json', 'figures']
    check_apart(out, [bag])
    claim_outputs([out / name for name in names], args.overwrite)
    run = load_run(bag)
    omega_max = args.omega_max if args.omega_max is not None else run.omega_max
    extra = {'messages': run.counts, 'source': str(bag),
             'undecodable_messages': run.stats.skipped, 'measured_on': run.pose_source}
    with staged_output(out, names, args.overwrite, [bag]) as stage:
        summary = write_run(stage, run.trace, run.obstacles, omega_max, bag.name, extra,
                            true_pose=run.true_pose, truth=run.truth)
    print_table(bag.name, summary)
    print(f'wrote {out / "summary.json"} and {out / "figures"}')
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """Several bags overlaid, with a metrics table; campaign folders as a table of groups."""
    inputs = [Path(b) for b in args.bags]
    if args.out:   # once, for the campaigns' figures and the bags'
        with staged_output(Path(args.out), None, args.overwrite, inputs) as stage:
            _compare(args.bags, stage)
        print(f'wrote figures to {args.out}')
    else:
        _compare(args.bags, None)
    return 0


def _compare(given: List[str], out: Optional[Path]) -> None:
    """Print the table of the bags and of the campaign folders; figures into ``out``."""
    from vfo_avoid_ros.bag.analysis import load_run
    from vfo_avoid_ros.evaluation.campaign.report import is_campaign_folder
    from vfo_avoid_ros.evaluation.figures import compare_figures
    from vfo_avoid_ros.evaluation.metrics import compute_metrics, format_table

    campaigns = [b for b in given if is_campaign_folder(Path(b))]
    if campaigns:
        _compare_campaigns(campaigns, out)
    bags = [b for b in given if b not in campaigns]
    if not bags:
        return
    names = [Path(b).name for b in bags]
    labels = names if len(set(names)) == len(names) else [
        f'{Path(b).parent.name}/{Path(b).name}' for b in bags]
    if len(set(labels)) != len(labels):
        labels = list(bags)
    runs = {label: load_run(Path(b)) for label, b in zip(labels, bags)}
    table = {label: compute_metrics(r.trace, r.obstacles, omega_max=r.omega_max,
                                    true_pose=r.true_pose, truth=r.truth)
             for label, r in runs.items()}
    print(format_table(table))
    if out is not None:
        first = next(iter(runs.values()))
        compare_figures({k: r.trace for k, r in runs.items()}, first.obstacles, out)


def _compare_campaigns(folders: List[str], out: Optional[Path]) -> None:
    """Print the groups of campaign folders side by side; figures into ``out``."""
    from vfo_avoid_ros.evaluation.campaign.report import (
        compare_folders,
        COMPARE_KEYS,
        write_figures,
    )
    from vfo_avoid_ros.evaluation.metrics import format_table

    table, rows = compare_folders([Path(f) for f in folders])
    print(format_table(table, COMPARE_KEYS))
    if out:
        write_figures(rows, out, table, title='campaigns')


def cmd_campaign(args: argparse.Namespace) -> int:
    """Run a campaign file (Monte-Carlo, sweeps, comparisons) into a folder; resumable."""
    from vfo_avoid_ros.app.cluster import connect, security_for, TlsFiles
    from vfo_avoid_ros.app.progress import summary_line
    from vfo_avoid_ros.evaluation.campaign.report import COMPARE_KEYS
    from vfo_avoid_ros.evaluation.metrics import format_table

    out = Path(args.out)
    check_apart(out, [Path(args.file)])
    client = None
    if args.scheduler:   # Dask's Client, over TLS for a tls:// address
        files = TlsFiles(args.tls_ca_file, args.tls_cert, args.tls_key)
        client = connect(args.scheduler, security_for(args.scheduler, files))
    try:
        result = _run_campaign(args, out, client)
    finally:
        if client is not None:
            client.close()
    print(format_table(result.summary['groups'], COMPARE_KEYS))
    print(summary_line(result))
    print(f'wrote {out / "results.csv"}, {out / "summary.json"}, {out / "table.md"}, '
          f'{out / "figures"}' + (f', {out / "seeds"}' if (out / 'seeds').exists() else ''))
    return 0 if result.complete else 130


def _run_campaign(args: argparse.Namespace, out: Path, scheduler: Any) -> Any:
    from vfo_avoid_ros.app.progress import run_with_progress

    if not args.overwrite:
        return run_with_progress(Path(args.file), out, args.scenes, args.workers, scheduler)
    with staged_output(out, None, True, [Path(args.file)]) as stage:
        # a new run replaces the earlier one only once it is complete
        result = run_with_progress(Path(args.file), stage, args.scenes, args.workers,
                                   scheduler)
        if not result.complete:
            raise KeyboardInterrupt(f'{out} left as it was (the new run is discarded)')
    return result


def cmd_replay(args: argparse.Namespace) -> int:
    """Publish a bag with its timing, or re-run a fresh controller on it."""
    bag = Path(args.bag)
    if args.rerun_controller:
        from vfo_avoid_ros.config.params_file import load_experiment, read_document, section
        from vfo_avoid_ros.nodes.replay import rerun_controller

        params_file = Path(args.params) if args.params else bag.parent / 'params.yaml'
        if not params_file.exists():
            raise FileNotFoundError(f'{params_file}: the controller parameters of the run '
                                    '(give --params)')
        load_experiment(params_file)   # the whole file validated first
        report = rerun_controller(bag, section(read_document(params_file), 'vfo_controller'))
        print(report.summary())
        return 0
    from vfo_avoid_ros.nodes.replay import play

    count = play(bag, args.rate)
    print(f'published {count} messages')
    return 0


def cmd_recover(args: argparse.Namespace) -> int:
    """Rebuild a valid bag from one left by a crash (SIGKILL, power loss)."""
    from vfo_avoid_ros.bag.recover import recover_bag

    out = Path(args.out)
    source = Path(args.path)
    with staged_output(out, None, args.overwrite, [source]) as bag:
        report = recover_bag(source, bag)
    print(report.summary(shown_as=out))
    return 0


#: the largest --scenes of a campaign (each scene is a simulation and a results row)
MAX_SCENES = 100_000
#: replay speed factors accepted
RATE_RANGE = (0.01, 100.0)


class _Parser(argparse.ArgumentParser):
    """argparse with its refusals on one line (the usage is in ``--help``)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(BAD_INPUT, f'vfo_avoid: error: {self.prog}: {message} (see --help)\n')


def _number(low: float, high: float, integer: bool = False, open_low: bool = False):
    """Return an argparse type: a finite number in [low, high] ((low, high] if open_low)."""
    def parse(text: str) -> float:
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            kind = 'an integer' if integer else 'a number'
            raise argparse.ArgumentTypeError(f'{text!r} is not {kind}') from None
        above = value > low if open_low else value >= low
        if not (math.isfinite(value) and above and value <= high):
            bracket = '(' if open_low else '['
            raise argparse.ArgumentTypeError(f'{text} is outside {bracket}{low:g}, {high:g}]')
        return value
    return parse


def _seconds(text: str) -> float:
    from vfo_avoid_ros.config.experiment import MAX_DURATION

    return _number(0.0, MAX_DURATION, open_low=True)(text)


def _overwrite_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument('--overwrite', action='store_true',
                   help='replace results already in the output folder')


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog='vfo_avoid', description='VFO + APF trajectory tracking: experiments and tools')
    sub = parser.add_subparsers(dest='command', required=True)
    p = sub.add_parser('simulate', help='offline multi-rate simulation of a parameter file')
    p.add_argument('config', help='experiment parameter file (config/experimentN.yaml)')
    p.add_argument('--out', required=True, help='output folder')
    p.add_argument('--duration', type=_seconds, help="simulated seconds (default: the file's)")
    _overwrite_flag(p)
    p.set_defaults(func=cmd_simulate)
    p = sub.add_parser('experiment', help='run an experiment file through the ROS nodes, '
                       'record a bag, write summary.json and figures')
    p.add_argument('config', help='experiment parameter file (config/experimentN.yaml)')
    p.add_argument('--out', required=True, help='output folder (bag/, summary.json, figures/)')
    p.add_argument('--duration', type=_seconds, help="seconds to run (default: the file's)")
    p.add_argument('--real-time', action='store_true',
                   help='wall-clock time instead of lockstep simulated time')
    _overwrite_flag(p)
    p.set_defaults(func=cmd_experiment)
    p = sub.add_parser('analyse', aliases=['analyze'], help='metrics and figures of a bag')
    p.add_argument('bag', help='rosbag2 folder (or .mcap file)')
    p.add_argument('--out', help='output folder (default: BAG_analysis beside the bag)')
    p.add_argument('--omega-max', type=_number(0.0, 1e6, open_low=True),
                   help='wheel limit for the figures [rad/s]')
    _overwrite_flag(p)
    p.set_defaults(func=cmd_analyse)
    p = sub.add_parser('compare', help='overlay several bags with a metrics table; campaign '
                       'folders as a table of their groups')
    p.add_argument('bags', nargs='+', metavar='BAG_OR_CAMPAIGN',
                   help='bags (rosbag2 folder or .mcap) and folders of vfo_avoid campaign')
    p.add_argument('--out', help='folder for the overlay figures')
    _overwrite_flag(p)
    p.set_defaults(func=cmd_compare)
    p = sub.add_parser('campaign', help='Monte-Carlo, sweeps and controller comparisons from '
                       'a campaign file (config/campaigns/), resumable')
    p.add_argument('file', help='campaign file (config/campaigns/*.yaml)')
    p.add_argument('--out', required=True, help='output folder (results.csv, summary.json, '
                   'table.md, figures/, seeds/); the same file into it again resumes')
    p.add_argument('--scenes', type=_number(1, MAX_SCENES, integer=True),
                   help="number of scenes (default: the file's)")
    p.add_argument('--workers', type=_number(1, 1024, integer=True),
                   help='local worker processes (default: every core)')
    p.add_argument('--scheduler', metavar='ADDRESS',
                   help='run on a Dask distributed cluster instead: tls://host:8786 with '
                        "the --tls-* files (or Dask's TLS configuration); a tcp:// "
                        'scheduler runs code from anyone who reaches it '
                        '(docs/campaigns_security.md)')
    p.add_argument('--tls-ca-file', metavar='PEM', help='CA certificate of the cluster')
    p.add_argument('--tls-cert', metavar='PEM', help='client certificate (signed by the CA)')
    p.add_argument('--tls-key', metavar='PEM', help='key of the client certificate')
    p.add_argument('--overwrite', action='store_true',
                   help='replace what the output folder holds instead of resuming or refusing')
    p.set_defaults(func=cmd_campaign)
    p = sub.add_parser('replay', help='publish a bag with its recorded timing')
    p.add_argument('bag', help='rosbag2 folder (or .mcap file)')
    p.add_argument('--rate', type=_number(*RATE_RANGE), default=1.0,
                   help=f'playback speed factor in [{RATE_RANGE[0]:g}, {RATE_RANGE[1]:g}]')
    p.add_argument('--rerun-controller', action='store_true',
                   help='feed the recorded pose, reference and obstacles to a fresh '
                        'controller and report the largest difference of its commands')
    p.add_argument('--params', help='parameter file of that controller (default: '
                   'params.yaml beside the bag, as vfo_avoid experiment writes it)')
    p.set_defaults(func=cmd_replay)
    p = sub.add_parser('recover', help='make a valid bag of what a crash left')
    p.add_argument('path', help='bag folder or .mcap file left by a crash')
    p.add_argument('--out', required=True, help='folder of the recovered bag')
    _overwrite_flag(p)
    p.set_defaults(func=cmd_recover)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    """Run one command; every error ends as one line on stderr (see ``app.errors``)."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (Exception, KeyboardInterrupt) as err:  # noqa: B902 - the CLI's last word
        if os.environ.get('VFO_AVOID_TRACEBACK'):
            traceback.print_exc()
        code = exit_code(err)
        kind = {BAD_INPUT: 'error', FAILED: 'failed', INTERRUPTED: 'interrupted'}[code]
        detail = one_line(err)
        if code == FAILED:
            detail = f'{type(err).__name__}: {detail}'
        print(f'vfo_avoid: {kind}: {detail}', file=sys.stderr)
        return code


if __name__ == '__main__':
    sys.exit(main())
