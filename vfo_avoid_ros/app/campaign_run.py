"""``vfo_avoid campaign``: a campaign file run into a folder, with a progress bar.

The glue between the rooms: the campaign engine (``evaluation.campaign``) runs the
simulations, and this module hands it the experiment-file reader and writer of
``config.params_file``: the campaign's ``base`` and the seed file of each failure.
"""

from __future__ import annotations

from pathlib import Path
import sys
import time
from typing import Any, Optional

from vfo_avoid_ros.config.params_file import load_experiment, write_experiment
from vfo_avoid_ros.evaluation.campaign import (
    Campaign,
    CampaignResult,
    load_campaign,
    run_campaign,
)
from vfo_avoid_ros.evaluation.campaign_report import write_report


def load(path: Path, scenes: Optional[int] = None) -> Campaign:
    """Read and validate a campaign file (its ``base`` through load_experiment)."""
    return load_campaign(Path(path), load_experiment, scenes)


def run_file(path: Path, out: Path, scenes: Optional[int] = None,
             workers: Optional[int] = None, scheduler: Any = None, overwrite: bool = False,
             progress: bool = True, figures: bool = True) -> CampaignResult:
    """Run a campaign file into ``out``: results.csv, summary.json, table.md, figures, seeds.

    Resumes a run of the same file there; refuses another campaign without ``overwrite``.
    """
    path = Path(path)
    campaign = load(path, scenes)
    bar = Progress(campaign.name) if progress else None
    try:
        result = run_campaign(campaign, Path(out), workers, scheduler, overwrite,
                              write_experiment, path.read_text(encoding='utf-8'),
                              None if bar is None else bar.update)
    finally:
        if bar is not None:
            bar.close()
    result.summary = write_report(result, figures)
    return result


class Progress:
    """A tqdm bar over runs with rate and ETA; on a non-terminal, a line per tenth."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.tty = sys.stderr.isatty()
        self.bar: Any = None
        self._start = (0, 0.0)
        self._next = 0

    def update(self, done: int, total: int) -> None:
        """Advance to ``done`` of ``total`` runs (the first call: those resumed)."""
        if self._next == 0:
            self._start = (done, time.perf_counter())
            self._next = done + max(1, total // 10)
            if self.tty:
                from tqdm import tqdm

                self.bar = tqdm(total=total, initial=done, unit='run', desc=self.label,
                                smoothing=0.05, dynamic_ncols=True)
            return
        if self.bar is not None:
            self.bar.update(done - self.bar.n)
        elif done >= self._next or done == total:
            self._next = done + max(1, total // 10)
            elapsed = time.perf_counter() - self._start[1]
            rate = (done - self._start[0]) / elapsed if elapsed > 0 else 0.0
            eta = f'{(total - done) / rate:.0f} s' if rate else '-'
            print(f'{self.label}: {done}/{total} runs, {rate:.2f} runs/s, ETA {eta}',
                  file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def summary_line(result: CampaignResult) -> str:
    """Return one line saying what the campaign run did."""
    state = 'complete' if result.complete else 'interrupted: re-run the same command to resume'
    return (f'{result.campaign.name}: {len(result.rows)}/{result.total} runs '
            f'({result.resumed} resumed; {state}), '
            f'{result.summary.get("failures_total", 0)} failures, {result.wall_s:.1f} s')
