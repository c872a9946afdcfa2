"""Turn a recorded bag back into the core's trace: the input of metrics and figures.

The controller publishes one labelled ``controller_state`` row per control step (the
labels are ``control.state_row.STATE_FIELDS``, read back by label); ``obstacles`` holds the
scene (the last valid list is used). Messages are decoded with the nodes' own converters,
so the analysis refuses exactly what the controller refuses. Topics are
matched by their last name component, so a bag recorded under a namespace works too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional

import numpy as np
from vfo_avoid_ros.bag.reader import leaf_name, read_messages, ReadStats
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from vfo_avoid_ros.conversion.messages import (
    InvalidMessageError,
    obstacles_from_msg,
    pose_from_msg,
    pose_from_odometry,
    seconds_to_ns,
    state_from_msg,
    truth_state_from_msg,
)


@dataclass
class RecordedRun:
    """What a bag says about one run."""

    trace: Dict[str, np.ndarray]
    obstacles: np.ndarray
    poses: np.ndarray                      # (N, 4) t, x, y, yaw of the pose topic
    wheel_commands: np.ndarray             # (N, 3) t, omega_R, omega_L
    counts: Dict[str, int] = field(default_factory=dict)
    stats: ReadStats = field(default_factory=ReadStats)
    invalid: Dict[str, int] = field(default_factory=dict)   # messages the nodes would refuse
    #: (N, 4) t, x, y, yaw of the ground truth at each controller_state row (None: the
    #: bag has no ground_truth topic, or not for every row)
    true_pose: Optional[np.ndarray] = None
    #: the emulator's drive-rate truth at the end of the run (ground_truth_state)
    truth: Optional[Dict[str, Any]] = None

    @property
    def pose_source(self) -> str:
        """Say what the metrics of this run are measured on."""
        return 'ground truth' if self.true_pose is not None else 'measured pose'

    @property
    def omega_max(self) -> Optional[float]:
        """The wheel limit implied by the scaled steps (|omega_cmd| = omega_max when s > 1)."""
        s = self.trace.get('s')
        if s is None or not np.any(s > 1.0 + 1e-9):
            return None
        sat = s > 1.0 + 1e-9
        return float(np.nanmax(np.maximum(np.abs(self.trace['omega_R_cmd'][sat]),
                                          np.abs(self.trace['omega_L_cmd'][sat]))))


def load_run(bag: Path) -> RecordedRun:
    """Read controller_state, obstacles, pose and wheel_velocities from a bag."""
    stats = ReadStats()
    rows: List[np.ndarray] = []
    poses: List[tuple] = []
    commands: List[tuple] = []
    obstacles = np.zeros((0, 4))
    truth_by_ns: Dict[int, tuple] = {}
    truth: Optional[Dict[str, Any]] = None
    counts: Dict[str, int] = {}
    invalid: Dict[str, int] = {}
    for m in read_messages(bag, stats=stats):
        leaf = leaf_name(m.topic)
        counts[leaf] = counts.get(leaf, 0) + 1
        try:
            if leaf == 'controller_state':
                rows.append(state_from_msg(m.msg))
            elif leaf == 'obstacles':
                obstacles = obstacles_from_msg(m.msg)  # the last valid list of the run
            elif leaf == 'pose':
                poses.append(pose_from_msg(m.msg))
            elif leaf == 'ground_truth':
                stamp, x, y, yaw = pose_from_odometry(m.msg)
                truth_by_ns[seconds_to_ns(stamp)] = (stamp, x, y, yaw)
            elif leaf == 'ground_truth_state':
                truth = truth_state_from_msg(m.msg)   # the last one covers the whole run
            elif leaf == 'wheel_velocities':
                data = np.asarray(m.msg.data, dtype=float)
                if data.size == 2:
                    commands.append((m.log_time * 1e-9, data[0], data[1]))
        except InvalidMessageError:
            invalid[leaf] = invalid.get(leaf, 0) + 1
    if not rows:
        raise ValueError(f'{bag}: no controller_state messages to analyse')
    table = np.asarray(rows, dtype=float)
    trace = {name: table[:, i].copy() for i, name in enumerate(STATE_FIELDS)}
    return RecordedRun(trace, obstacles, np.asarray(poses, dtype=float).reshape(-1, 4),
                       np.asarray(commands, dtype=float).reshape(-1, 3), counts, stats,
                       invalid, _true_pose_at(trace['t'], truth_by_ns), truth)


#: a row takes the ground truth published within this of its time [s]
TRUTH_MATCH = 0.05


def _true_pose_at(t: np.ndarray, truth_by_ns: Dict[int, tuple]) -> Optional[np.ndarray]:
    """Return the ground truth at the rows' times, or None when the bag has none.

    The emulator publishes the true pose at every vision event, capture times included,
    so a row computed from a pose finds its truth at exactly its stamp; other rows (zero
    commands on a stale pose) take the nearest truth within TRUTH_MATCH, else NaN.
    """
    if not truth_by_ns:
        return None
    stamps = np.array(sorted(truth_by_ns), dtype=np.int64)
    table = np.array([truth_by_ns[s] for s in stamps.tolist()], dtype=float)
    out = np.full((t.size, 4), np.nan)
    for i, ti in enumerate(t.tolist()):
        if not np.isfinite(ti):
            continue
        ns = seconds_to_ns(ti)
        k = int(np.searchsorted(stamps, ns))
        near = [j for j in (k - 1, k) if 0 <= j < stamps.size]
        j = min(near, key=lambda j: abs(int(stamps[j]) - ns))
        if abs(int(stamps[j]) - ns) <= TRUTH_MATCH * 1e9:
            out[i] = table[j]
    return out
