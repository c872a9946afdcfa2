"""Running a campaign's runs: in this process, in local processes, or on a Dask cluster.

``execute`` yields the row of every run as it finishes (in any order): one worker runs them
here; more run in a ProcessPoolExecutor (spawned, SIGINT left to the parent); with a
``scheduler`` (an address or a ``distributed.Client``) on a Dask distributed cluster.
"""

from __future__ import annotations

from concurrent.futures import as_completed, ProcessPoolExecutor
import multiprocessing
import os
import signal
import threading
from typing import Any, Dict, Generator, Optional, Sequence

from vfo_avoid_ros.evaluation.campaign.run import run_one
from vfo_avoid_ros.evaluation.campaign.spec import Campaign, Run
from vfo_avoid_ros.evaluation.campaign.values import CampaignError

#: the rows of finished runs, as they finish (close() stops the runs not yet done)
Rows = Generator[Dict[str, Any], None, None]


def _ignore_sigint() -> None:
    """Leave Ctrl-C to the parent, which stops the pool (in pool workers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _local(campaign: Campaign, runs: Sequence[Run], workers: int) -> Rows:
    context = multiprocessing.get_context('spawn')
    pool = ProcessPoolExecutor(workers, mp_context=context, initializer=_ignore_sigint)
    finished = False
    try:
        # The workers start while submitting. Ignoring SIGINT meanwhile makes them ignore
        # it from birth (a Ctrl-C reaches the whole process group, and a worker still
        # importing would die of it and break the pool). The parent stops them.
        main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
        try:
            futures = [pool.submit(run_one, campaign, run) for run in runs]
        finally:
            if main:
                signal.signal(signal.SIGINT, previous)
        for future in as_completed(futures):
            yield future.result()
        finished = True
    finally:
        # cancel_futures, not Future.cancel: cancelled futures can hang 3.11's shutdown
        pool.shutdown(wait=True, cancel_futures=not finished)


def _dask(campaign: Campaign, runs: Sequence[Run], scheduler: Any) -> Rows:
    from distributed import as_completed as completed
    from distributed import Client

    own = not isinstance(scheduler, Client)
    try:
        client = Client(scheduler) if own else scheduler
    except (OSError, TimeoutError, ValueError) as err:
        raise CampaignError(f'cannot reach the Dask scheduler at {scheduler}: {err}') from err
    futures = []
    try:
        shared = client.scatter(campaign, broadcast=True)
        futures = client.map(run_one, [shared] * len(runs), list(runs), pure=False)
        for future in completed(futures):
            yield future.result()
    finally:
        if futures:
            client.cancel(futures)
        if own:
            client.close()


def execute(campaign: Campaign, runs: Sequence[Run], workers: Optional[int] = None,
            scheduler: Any = None) -> Rows:
    """Yield the row of every run as it finishes (in any order).

    ``scheduler``: a Dask scheduler address or ``distributed.Client``; otherwise
    ``workers`` local processes (default: every core; 1 runs in this process).
    """
    if not runs:
        return (row for row in ())
    if scheduler is not None:
        return _dask(campaign, runs, scheduler)
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise CampaignError(f'workers must be >= 1, got {workers}')
    if workers == 1:
        return (run_one(campaign, run) for run in runs)
    return _local(campaign, runs, min(workers, len(runs)))
