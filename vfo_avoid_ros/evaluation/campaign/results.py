"""DIR/results.csv: one row per finished run, written as it arrives and read back exactly.

The columns are the run's identity, the swept parameters, the scene, the metrics of
``compute_metrics``, the outcomes and the failure (``columns``); a cell reads back into
the value written (floats exactly, ``parse_cell``).
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
import re
from typing import Any, Dict, List, Mapping, Sequence, Tuple

import numpy as np
from vfo_avoid_ros.evaluation.campaign.values import CampaignError
from vfo_avoid_ros.evaluation.metrics import METRIC_KEYS

#: metrics of compute_metrics in a results row (the per-obstacle list is left out)
ROW_METRICS = tuple(k for k in METRIC_KEYS if k != 'min_clearance_per_obstacle_m')
#: what campaign.run.window_flags and the run add
ROW_OUTCOMES = ('converged_in_window', 'ends_in_gamma', 'deadlocked', 'saddle_events',
                'frames_lost', 'scene_issues')
ROW_TAIL = ('failed', 'seed_file', 'error', 'wall_s')
ROW_HEAD = ('run', 'scene', 'point', 'variant', 'varied')
ROW_SCENE = ('campaign_seed', 'drive_seed', 'controller', 'freeze_mode', 'obstacles')
_STRING_COLUMNS = frozenset({'run', 'variant', 'varied', 'controller', 'freeze_mode',
                             'pose_source',
                             'seed_file', 'error'})


def columns(parameters: Sequence[str]) -> Tuple[str, ...]:
    """Return the columns of results.csv for a campaign sweeping ``parameters``."""
    return ROW_HEAD + tuple(parameters) + ROW_SCENE + ROW_METRICS + ROW_OUTCOMES + ROW_TAIL


def _cell(value: Any) -> str:
    if value is None:
        return ''
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    if isinstance(value, (bool, np.bool_)):
        return 'True' if value else 'False'
    if isinstance(value, np.integer):
        return str(int(value))
    if isinstance(value, np.floating):
        return repr(float(value))
    if isinstance(value, float):
        return repr(value)
    return str(value)


_INT = re.compile(r'-?\d+')


def parse_cell(column: str, text: str) -> Any:
    """Read a results.csv cell back into the value written (floats exactly)."""
    if column in _STRING_COLUMNS:
        return text
    if text == '':
        return None
    if text in ('True', 'False'):
        return text == 'True'
    if _INT.fullmatch(text):
        return int(text)
    if text.startswith('['):
        return json.loads(text)
    try:
        return float(text)
    except ValueError:
        return text


class ResultsFile:
    """DIR/results.csv: a header, then one row per finished run, flushed as written."""

    def __init__(self, path: Path, columns: Sequence[str]) -> None:
        self.path = Path(path)
        self.columns = tuple(columns)

    def read(self) -> List[Dict[str, Any]]:
        """Return the rows written so far; a partial last line (a kill) is cut off."""
        if not self.path.exists():
            return []
        text = self.path.read_text(encoding='utf-8')
        if text and not text.endswith('\n'):
            text = text[:text.rfind('\n') + 1]
            with open(self.path, 'r+', encoding='utf-8') as f:
                f.truncate(len(text.encode('utf-8')))
        lines = list(csv.reader(io.StringIO(text)))
        if not lines:
            return []
        if tuple(lines[0]) != self.columns:
            raise CampaignError(f'{self.path}: written with other columns (another version '
                                'of the campaign or of the code); give --overwrite')
        return [{c: parse_cell(c, v) for c, v in zip(self.columns, line)}
                for line in lines[1:] if len(line) == len(self.columns)]

    def append(self, rows: Sequence[Mapping[str, Any]]) -> None:
        """Append rows (the header first, for a new file) and flush."""
        new = not self.path.exists() or self.path.stat().st_size == 0
        with open(self.path, 'a', encoding='utf-8', newline='') as f:
            writer = csv.writer(f, lineterminator='\n')
            if new:
                writer.writerow(self.columns)
            for row in rows:
                writer.writerow([_cell(row.get(c)) for c in self.columns])
            f.flush()
