"""Turn a recorded bag back into the core's trace: the input of metrics and figures.

The controller publishes one labelled ``controller_state`` row per control step (the
labels are ``core.trace.STATE_FIELDS``); ``obstacles`` holds the scene. Topics are
matched by their last name component, so a bag recorded under a namespace works too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np

from vfo_avoid_ros.bag.reader import ReadStats, read_messages
from vfo_avoid_ros.core.trace import STATE_FIELDS


@dataclass
class RecordedRun:
    """What a bag says about one run."""

    trace: Dict[str, np.ndarray]
    obstacles: np.ndarray
    poses: np.ndarray                      # (N, 4) t, x, y, yaw of the pose topic
    wheel_commands: np.ndarray             # (N, 3) t, omega_R, omega_L
    counts: Dict[str, int] = field(default_factory=dict)
    stats: ReadStats = field(default_factory=ReadStats)

    @property
    def omega_max(self) -> Optional[float]:
        """The wheel limit implied by the scaled steps (|omega_cmd| = omega_max when s > 1)."""
        s = self.trace.get('s')
        if s is None or not np.any(s > 1.0 + 1e-9):
            return None
        sat = s > 1.0 + 1e-9
        return float(np.nanmax(np.maximum(np.abs(self.trace['omega_R_cmd'][sat]),
                                          np.abs(self.trace['omega_L_cmd'][sat]))))


def _leaf(topic: str) -> str:
    return topic.rsplit('/', 1)[-1]


def _stamp(header) -> float:
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def _yaw(q) -> float:
    return float(np.arctan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z)))


def load_run(bag: Path) -> RecordedRun:
    """Read controller_state, obstacles, pose and wheel_velocities from a bag."""
    stats = ReadStats()
    rows: List[np.ndarray] = []
    poses: List[tuple] = []
    commands: List[tuple] = []
    obstacles = np.zeros((0, 4))
    counts: Dict[str, int] = {}
    width = len(STATE_FIELDS)
    for m in read_messages(bag, stats=stats):
        leaf = _leaf(m.topic)
        counts[leaf] = counts.get(leaf, 0) + 1
        if leaf == 'controller_state':
            data = np.asarray(m.msg.data, dtype=float)
            if data.size == width:
                rows.append(data)
        elif leaf == 'obstacles':
            data = np.asarray(m.msg.data, dtype=float)
            if data.size % 4 == 0 and np.all(np.isfinite(data)):
                obstacles = data.reshape(-1, 4)
        elif leaf == 'pose':
            p = m.msg.pose
            poses.append((_stamp(m.msg.header), p.position.x, p.position.y, _yaw(p.orientation)))
        elif leaf == 'wheel_velocities':
            data = np.asarray(m.msg.data, dtype=float)
            if data.size == 2:
                commands.append((m.log_time * 1e-9, data[0], data[1]))
    if not rows:
        raise ValueError(f'{bag}: no controller_state messages to analyse')
    table = np.vstack(rows)
    trace = {name: table[:, i].copy() for i, name in enumerate(STATE_FIELDS)}
    return RecordedRun(trace, obstacles, np.asarray(poses, dtype=float).reshape(-1, 4),
                       np.asarray(commands, dtype=float).reshape(-1, 3), counts, stats)
