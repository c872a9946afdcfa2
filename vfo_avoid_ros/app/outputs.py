"""Recorded runs are data: a command never replaces an existing output without being told.

Like ``ros2 bag record -o``, which refuses an existing folder, every ``vfo_avoid`` verb
that writes refuses an output that already holds results unless ``--overwrite`` is given;
then the old output is removed first, so nothing stale is mixed with the new run.
"""

from __future__ import annotations

from pathlib import Path
import shutil
from typing import Iterable


class OutputExistsError(FileExistsError):
    """An output would replace earlier results; the text says how to proceed."""


def _occupied(path: Path) -> bool:
    return path.is_file() or (path.is_dir() and any(path.iterdir()))


def claim_outputs(paths: Iterable[Path], overwrite: bool) -> None:
    """Make sure ``paths`` (files or folders) can be written.

    Raise OutputExistsError naming the first one that holds something, unless
    ``overwrite``: then remove each that exists.
    """
    paths = list(paths)
    taken = [p for p in paths if _occupied(p)]
    if taken and not overwrite:
        raise OutputExistsError(
            f'{taken[0]} already exists and holds results: choose another --out, or pass '
            '--overwrite to replace it')
    for p in taken:
        if p.is_dir():
            shutil.rmtree(p)
        else:
            p.unlink()
