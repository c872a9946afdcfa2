"""A campaign into a folder: the runs not yet there, each row appended as it finishes.

``run_campaign`` prepares the folder (resume, refuse or overwrite), executes the runs not
in results.csv, marks the failures and writes their seed files.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path
import time
from typing import Any, Callable, Dict, List, Optional, Sequence

from vfo_avoid_ros.config.params_file import write_experiment
from vfo_avoid_ros.evaluation.campaign.execute import execute
from vfo_avoid_ros.evaluation.campaign.failure import Failure, failures
from vfo_avoid_ros.evaluation.campaign.folder import prepare_folder
from vfo_avoid_ros.evaluation.campaign.results import ResultsFile
from vfo_avoid_ros.evaluation.campaign.spec import Campaign, Run
from vfo_avoid_ros.evaluation.campaign.values import CampaignError

Progress = Callable[[int, int], None]


@dataclass
class CampaignResult:
    """What run_campaign did: every row of the campaign's runs, and how it ended."""

    campaign: Campaign
    out: Path
    rows: List[Dict[str, Any]]
    total: int
    resumed: int
    complete: bool
    wall_s: float
    workers: Optional[int]
    scheduler: Optional[str]
    summary: Dict[str, Any] = field(default_factory=dict)   # set by the report


def run_campaign(campaign: Campaign, out: Path, workers: Optional[int] = None,
                 scheduler: Any = None, overwrite: bool = False, seeds: bool = True,
                 spec_text: Optional[str] = None,
                 progress: Optional[Progress] = None,
                 batch: int = 1) -> CampaignResult:
    """Run the campaign's runs not yet in ``out``/results.csv, appending each row.

    With ``seeds`` the experiment file of each failure goes to ``out``/seeds/RUN.yaml
    (``config.params_file.write_experiment``), which ``vfo_avoid simulate`` replays with
    the same metrics. ``spec_text`` (the campaign file) is kept as campaign.yaml.
    ``progress(done, total)`` follows the runs (first called with the runs already
    there). ``batch`` rows are written at a time (1: each as it arrives). A
    KeyboardInterrupt stops the runs; what finished is kept (``complete`` False) and a
    re-run resumes.
    """
    out = Path(out)
    if workers is not None and workers < 1:
        raise CampaignError(f'workers must be >= 1, got {workers}')
    prepare_folder(out, campaign, overwrite)
    if spec_text is not None:
        (out / 'campaign.yaml').write_text(spec_text, encoding='utf-8')
    results = ResultsFile(out / 'results.csv', campaign.columns())
    runs = campaign.runs()
    wanted = {run.key for run in runs}
    done = {row['run']: row for row in results.read() if row['run'] in wanted}
    todo = [run for run in runs if run.key not in done]
    by_id = {run.key: run for run in todo}
    rows = dict(done)
    pending: List[Dict[str, Any]] = []
    t0 = time.perf_counter()
    complete = False
    if progress is not None:
        progress(len(rows), len(runs))
    stream = execute(campaign, todo, workers, scheduler)
    try:
        for row in stream:
            why = failures(campaign.failure_when, row)
            row['failed'] = bool(why)
            if why and seeds:
                row['seed_file'] = _write_seed(campaign, by_id[row['run']], why, out)
            pending.append(row)
            rows[row['run']] = row
            if len(pending) >= batch:
                results.append(pending)
                pending = []
            if progress is not None:
                progress(len(rows), len(runs))
        complete = True
    except KeyboardInterrupt:
        complete = False
    finally:
        if pending:
            results.append(pending)
        stream.close()
    order = {run.key: i for i, run in enumerate(runs)}
    return CampaignResult(campaign, out, sorted(rows.values(), key=lambda r: order[r['run']]),
                          len(runs), len(done), complete and len(rows) == len(runs),
                          time.perf_counter() - t0,
                          None if scheduler is not None else
                          (os.cpu_count() or 1) if workers is None else workers,
                          None if scheduler is None else str(getattr(
                              scheduler, 'scheduler', scheduler)))


def _write_seed(campaign: Campaign, run: Run, why: Sequence[Failure], out: Path) -> str:
    relative = Path('seeds') / f'{run.key}.yaml'
    try:
        experiment = campaign.experiment(run)
    except ValueError:   # the run's own error: there is no experiment to write
        return ''
    reasons = ', '.join(f.text for f in why)
    comment = (f'Failure of campaign {campaign.name}, run {run.key} (scene {run.scene}, seed '
               f'{campaign.seed}, point {campaign.point_label(run.point) or "-"}, variant '
               f'{run.variant}): {reasons}.\nReplay, in the campaign folder: '
               f'vfo_avoid simulate {relative} --out DIR (the same metrics as results.csv)')
    write_experiment(out / relative, experiment, f'{campaign.name} {run.key}', comment)
    return str(relative)
