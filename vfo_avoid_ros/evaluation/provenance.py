"""Where a number came from: the commit, the command and the machine, stamped on results.

Every file of results (benchmarks/results/*.json, a campaign's summary.json) carries this
record, so a table generated from it can say what produced it, and a stale file is visible
as such.
"""

from __future__ import annotations

import datetime
import os
from pathlib import Path
import platform
import subprocess
import sys
from typing import Any, Dict, Optional, Sequence


def _git(args: Sequence[str], cwd: Path) -> Optional[str]:
    try:
        out = subprocess.run(['git', *args], cwd=cwd, capture_output=True, text=True,
                             timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


#: what a benchmark run itself rewrites: changed results are not changed code
RESULT_FILES = ':(top,exclude,glob)benchmarks/results/**/*.json'


def commit_of(path: Path) -> Dict[str, Any]:
    """Return the git commit of the checkout holding ``path`` and whether it had changes.

    Changes to benchmarks/results/*.json do not count: each benchmark rewrites its file, and
    a run of several would otherwise call the later ones dirty.
    """
    cwd = path if path.is_dir() else path.parent
    commit = _git(['rev-parse', 'HEAD'], cwd)
    status = _git(['status', '--porcelain', '--untracked-files=no', '--', ':(top)',
                   RESULT_FILES], cwd)
    return {'commit': commit, 'dirty': bool(status) if status is not None else None}


def machine() -> Dict[str, Any]:
    """Return what the numbers were measured on."""
    return {'cpus': os.cpu_count(), 'python': platform.python_version(),
            'platform': platform.platform(), 'machine': platform.machine()}


def stamp(root: Path, command: Optional[Sequence[str]] = None) -> Dict[str, Any]:
    """Return the provenance record: commit, command line, machine and UTC time."""
    argv = list(sys.argv if command is None else command)
    return {**commit_of(root), 'command': ' '.join(argv), 'machine': machine(),
            'utc': datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds')}
