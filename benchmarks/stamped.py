"""Where the benchmarks keep their results, and how a result file is read and written.

Every benchmark writes one JSON file into benchmarks/results/ (snapshots of earlier
measurements sit in benchmarks/results/before/), stamped with
``vfo_avoid_ros.evaluation.provenance.stamp``: the commit, the command and the machine.
The docs' tables (benchmarks.tables) are built from these files only.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Dict, Optional

from vfo_avoid_ros.evaluation.provenance import stamp

#: the repository: config/ and docs/ are read from here, git is asked here
ROOT = Path(__file__).resolve().parents[1]
#: the experiment and campaign files the benchmarks run
CONFIG = ROOT / 'config'
#: the stamped result files
RESULTS = ROOT / 'benchmarks' / 'results'


def result_path(name: str) -> Path:
    """Return benchmarks/results/<name>.json (``name`` may be 'before/ros')."""
    return RESULTS / f'{name}.json'


def load_stamped(name: str) -> Optional[Dict[str, Any]]:
    """Return benchmarks/results/<name>.json, or None when it has not been produced.

    A file without a provenance stamp counts as not produced: its numbers cannot be
    traced to a commit.
    """
    path = result_path(name)
    if not path.exists():
        return None
    data = json.loads(path.read_text())
    return data if 'provenance' in data else None


def write_stamped(path: Path, results: Dict[str, Any]) -> None:
    """Stamp ``results`` with their provenance and write them to ``path`` as JSON."""
    results['provenance'] = stamp(ROOT)
    path.write_text(json.dumps(results, indent=2) + '\n')
