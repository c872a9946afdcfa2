"""Recorded runs are data: an output is replaced only by a finished run, never lost.

Like ``ros2 bag record -o``, which refuses an existing folder, every ``vfo_avoid`` verb
that writes refuses an output that already holds results unless ``--overwrite`` is given.
Even then nothing is removed up front: :func:`staged_output` hands the command a
temporary sibling folder to write into, and only when the command returns normally are
its entries swapped into place (each by ``os.replace``, the earlier one removed after
the swap). A refused input, a failed run or a Ctrl-C removes the temporary folder and
leaves the earlier results exactly as they were. An output that is, holds or lies
inside one of the command's inputs is refused before anything is written.
"""

from __future__ import annotations

from contextlib import contextmanager
import os
from pathlib import Path
import shutil
import tempfile
from typing import Iterable, Iterator, Optional, Sequence


class OutputExistsError(FileExistsError):
    """An output would replace earlier results; the text says how to proceed."""


class OutputOverlapError(ValueError):
    """An output is, holds or lies inside one of the command's inputs."""


def _occupied(path: Path) -> bool:
    return path.is_file() or (path.is_dir() and any(path.iterdir()))


def _within(inner: Path, outer: Path) -> bool:
    return inner == outer or outer in inner.parents


def check_apart(out: Path, inputs: Iterable[Path]) -> None:
    """Raise OutputOverlapError when ``out`` is, holds or lies inside one of ``inputs``."""
    target = Path(out).resolve()
    for given in inputs:
        source = Path(given).resolve()
        if _within(target, source) or _within(source, target):
            raise OutputOverlapError(
                f'--out {out} overlaps the input {given}: choose an output folder apart '
                'from the inputs (an --overwrite there would replace them)')


def claim_outputs(paths: Iterable[Path], overwrite: bool) -> None:
    """Raise OutputExistsError naming the first of ``paths`` that holds something.

    With ``overwrite`` nothing is raised (and nothing removed: :func:`staged_output`
    replaces the old results once the new ones are complete).
    """
    taken = [p for p in paths if _occupied(Path(p))]
    if taken and not overwrite:
        raise OutputExistsError(
            f'{taken[0]} already exists and holds results: choose another --out, or pass '
            '--overwrite to replace it')


def _swap(new: Path, old: Path) -> None:
    """Put ``new`` where ``old`` is (which may not exist), then remove the earlier one."""
    if not os.path.lexists(old):
        os.replace(new, old)
        return
    aside = Path(tempfile.mkdtemp(prefix=f'.{old.name}.', suffix='.old', dir=old.parent))
    moved = aside / old.name
    os.replace(old, moved)
    try:
        os.replace(new, old)
    except BaseException:
        os.replace(moved, old)   # the earlier results back where they were
        raise
    shutil.rmtree(aside, ignore_errors=True)


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a staged run; the text says where the partial run was left."""


@contextmanager
def staged_output(out: Path, names: Optional[Sequence[str]], overwrite: bool,
                  inputs: Iterable[Path] = (), keep_interrupted: bool = False
                  ) -> Iterator[Path]:
    """Yield where to write ``out``'s new content; swap it into place on success.

    ``names``: the entries of ``out`` the command writes into the yielded folder (each
    replaced on its own, the rest of ``out`` untouched); None: ``out`` is one output
    (a bag folder) that the command creates at the yielded path (named like ``out``,
    not yet existing), replaced as a whole. Every check is made before anything is
    written: ``out`` apart from ``inputs`` (OutputOverlapError) and free unless
    ``overwrite`` (OutputExistsError). An exception in the block removes what was
    written and leaves ``out`` as it was. ``keep_interrupted``: a Ctrl-C keeps the
    partial run (a closed bag is a record): swapped in when ``out`` held nothing of
    it, else kept beside ``out``; Interrupted says where.
    """
    out = Path(out)
    check_apart(out, inputs)
    targets = [out] if names is None else [out / n for n in names]
    claim_outputs(targets, overwrite)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f'--out {out} is a file, not a folder')
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f'.{out.name}.', suffix='.partial', dir=out.parent))
    made = stage / out.name if names is None else stage
    entries = [(made, out)] if names is None else [(stage / n, out / n) for n in names]
    try:
        try:
            yield made
        except KeyboardInterrupt:
            if not keep_interrupted:
                raise
            if not any(_occupied(t) for t in targets):
                _install(entries, out)
                raise Interrupted(f'the partial run is in {out}') from None
            kept = out.parent / f'{out.name}.interrupted'
            kept = Path(tempfile.mkdtemp(prefix=kept.name + '-', dir=out.parent))
            os.replace(stage, kept)
            raise Interrupted(f'{out} left as it was; the partial run is in {kept}') from None
        _install(entries, out)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _install(entries: Sequence[tuple], out: Path) -> None:
    """Swap every (new, old) pair whose new side was written."""
    out.parent.mkdir(parents=True, exist_ok=True)
    for new, old in entries:
        if os.path.lexists(new):
            old.parent.mkdir(parents=True, exist_ok=True)
            _swap(new, old)
