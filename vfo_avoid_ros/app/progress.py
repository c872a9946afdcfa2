"""What ``vfo_avoid campaign`` shows while and after it runs: a progress bar, a summary line.

``run_with_progress`` runs a campaign file (``evaluation.campaign.run_file``) with
``Progress.update`` as its ``progress`` callback.
"""

from __future__ import annotations

from pathlib import Path
import sys
import time
from typing import Any, Optional

from vfo_avoid_ros.evaluation.campaign import CampaignResult, run_file


def run_with_progress(path: Path, out: Path, scenes: Optional[int] = None,
                      workers: Optional[int] = None, scheduler: Any = None,
                      overwrite: bool = False) -> CampaignResult:
    """Run a campaign file into ``out`` (``run_file``) with a progress bar on stderr."""
    bar = Progress(Path(path).stem)
    try:
        return run_file(Path(path), Path(out), scenes, workers, scheduler, overwrite,
                        bar.update)
    finally:
        bar.close()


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
