"""What a ROS benchmark receives, and the statistics of it: commands, latency, jitter.

A command is *fresh* when its controller_state row (paired with it by DDS source
timestamps: a step publishes its command, then its row) has stopped == 0; the rates, gaps
and jitters count fresh commands only.
"""

from __future__ import annotations

import json
from pathlib import Path
import time
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Tuple

from benchmarks.ros.experiment import IN_DELTA, PERIOD, rounded, SEC, STOPPED, T, X, Y
from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.conversion.messages import state_from_msg
from vfo_avoid_ros.nodes import qos

#: the key under which latency_stats hands its raw latencies to the latency part
RAW_LATENCIES = '_latencies_s'


def percentiles(values_s: Sequence[float], prefix: str) -> Dict[str, Optional[float]]:
    if not len(values_s):
        return {f'{prefix}_p50_ms': None, f'{prefix}_p99_ms': None, f'{prefix}_max_ms': None}
    ms = np.asarray(values_s, dtype=float) * 1e3
    return {f'{prefix}_p50_ms': rounded(np.percentile(ms, 50)),
            f'{prefix}_p99_ms': rounded(np.percentile(ms, 99)),
            f'{prefix}_max_ms': rounded(ms.max())}


class Command(NamedTuple):
    """A command as received: arrival [perf_counter s], DDS source stamp [ns], values."""

    arrival: float
    source_ns: int
    data: Tuple[float, ...]
    row: Optional[Tuple[float, ...]]     # its controller_state row (None: echo node)


class Listener:
    """wheel_velocities, controller_state and the controller's diagnostics, time-stamped."""

    def __init__(self, node: Node, namespace: str) -> None:
        self.wheels: List[Tuple[float, int, Tuple[float, ...]]] = []
        self.states: List[Tuple[float, int, Float64MultiArray]] = []
        self.obstacles_in_force: Optional[int] = None
        #: the newest value of each key of the controller's statuses (strings)
        self.diagnostics: Dict[str, str] = {}
        self._node_name = f'{namespace}/vfo_controller'
        self._status = f'{self._node_name}: inputs'
        node.create_subscription(Float64MultiArray, 'wheel_velocities', self._on_wheels,
                                 qos.RELIABLE)
        node.create_subscription(Float64MultiArray, 'controller_state', self._on_state,
                                 qos.RELIABLE)
        node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                 qos.RELIABLE)

    def _on_wheels(self, msg: Float64MultiArray, info: Any) -> None:
        self.wheels.append((time.perf_counter(), int(info['source_timestamp']),
                            tuple(msg.data)))

    def _on_state(self, msg: Float64MultiArray, info: Any) -> None:
        self.states.append((time.perf_counter(), int(info['source_timestamp']), msg))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name.startswith(self._node_name + ':'):
                self.diagnostics.update((kv.key, kv.value) for kv in status.values)
            if status.name == self._status:
                for kv in status.values:
                    if kv.key == 'obstacles':
                        self.obstacles_in_force = int(kv.value)

    def last_row(self) -> Optional[Tuple[float, ...]]:
        """Return the newest controller_state row received (None: none yet)."""
        return state_from_msg(self.states[-1][2]) if self.states else None

    def controls_with(self, obstacles: int) -> bool:
        """Tell whether the controller sends fresh commands with ``obstacles`` in force."""
        row = self.last_row()
        return row is not None and row[STOPPED] == 0.0 and self.obstacles_in_force == obstacles

    def commands(self, echo: bool = False) -> Tuple[List[Command], Dict[str, int]]:
        """Return the commands with their rows, in arrival order, and what stayed unpaired."""
        if echo:
            return [Command(a, s, d, None) for a, s, d in self.wheels], {}
        return pair_commands(self.wheels,
                             [(a, s, state_from_msg(m)) for a, s, m in self.states])


def pair_commands(wheels: Sequence[Tuple[float, int, Tuple[float, ...]]],
                  states: Sequence[Tuple[float, int, Tuple[float, ...]]]
                  ) -> Tuple[List[Command], Dict[str, int]]:
    """Join each controller_state row to the command of its step.

    The controller publishes a step's command, then its row, so the row's source
    timestamp is the latest command source timestamp not after it; a command taken by
    an earlier row, or more than a period before, means the row's command was lost.
    """
    order = sorted(range(len(wheels)), key=lambda i: wheels[i][1])
    src = np.array([wheels[i][1] for i in order], dtype=np.int64)
    used = set()
    out = []
    for _arrival, source, row in states:
        j = int(np.searchsorted(src, source, side='right')) - 1
        if j < 0 or j in used or source - src[j] > PERIOD * SEC:
            continue
        used.add(j)
        arrival, source_ns, data = wheels[order[j]]
        out.append(Command(arrival, source_ns, data, row))
    out.sort(key=lambda c: c.arrival)
    return out, {'unpaired_commands': len(wheels) - len(used),
                 'unpaired_rows': len(states) - len(out)}


def fresh(command: Command) -> bool:
    """Tell whether a command was computed from a fresh pose (row stopped == 0)."""
    return command.row is None or command.row[STOPPED] == 0.0


def deviations(times_s: np.ndarray, period: float) -> np.ndarray:
    """|interval - period| between consecutive times [s]."""
    return np.abs(np.diff(times_s) - period)


def _jitter(times_s: np.ndarray, period: float, prefix: str) -> Dict[str, Optional[float]]:
    dev = deviations(times_s, period)
    if not dev.size:
        return {f'{prefix}_p99_ms': None, f'{prefix}_max_ms': None}
    return {f'{prefix}_p99_ms': rounded(np.percentile(dev, 99) * 1e3),
            f'{prefix}_max_ms': rounded(dev.max() * 1e3)}


def stream_stats(commands: Sequence[Command], t0: float, t1: float,
                 period: float = PERIOD) -> Dict[str, Any]:
    """Return rate, gaps and jitter of the fresh commands that arrived in [t0, t1].

    Jitter is |inter-arrival - ``period``| (the control period, or the pose period for
    commands that answer poses) between consecutive fresh commands, at the listener
    (arrival times) and at the controller (DDS source timestamps of the commands); the
    largest gap too, at both: a listener kept off the CPU by other processes receives
    commands that the controller published on time all at once when it runs again.
    """
    inside = [c for c in commands if t0 <= c.arrival <= t1]
    good = [c for c in inside if fresh(c)]
    arrivals = np.array([c.arrival for c in good])
    sources = np.array([c.source_ns for c in good], dtype=np.int64)
    span = t1 - t0
    edges = np.diff(np.concatenate([[t0], arrivals, [t1]]))
    same_pose = sum(1 for a, b in zip(good, good[1:])
                    if a.row is not None and b.row is not None and a.row[T] == b.row[T])
    out: Dict[str, Any] = {
        'window_s': rounded(span), 'nominal_period_ms': rounded(period * 1e3, 4),
        'commands': len(inside), 'fresh_commands': len(good),
        'fresh_rate_hz': rounded(len(good) / span), 'all_rate_hz': rounded(len(inside) / span),
        'largest_gap_ms': rounded(edges.max() * 1e3),
        'largest_gap_at_controller_ms': rounded(np.diff(sources).max() * 1e-6)
        if sources.size > 1 else None,
        'nonzero_fraction': rounded(sum(1 for c in inside if any(c.data)) / len(inside), 4)
        if inside else None,
        'fresh_from_a_repeated_pose': same_pose,
        'in_delta_rows': sum(1 for c in inside if c.row is not None and c.row[IN_DELTA] == 1.0),
    }
    out.update(_jitter(arrivals, period, 'jitter_at_listener'))
    out.update(_jitter((sources - (sources[0] if sources.size else 0)) * 1e-9, period,
                       'jitter_at_controller'))
    return out


def latency_stats(sent: Sequence[Tuple[float, float, float]],
                  commands: Sequence[Command]) -> Dict[str, Any]:
    """Match each sent pose (time, x, y) to the first command computed from it."""
    first: Dict[Tuple[float, float], Command] = {}
    for c in commands:
        key = (c.data[0], c.data[1]) if c.row is None else (c.row[X], c.row[Y])
        first.setdefault(key, c)
    latencies, answered_fresh = [], 0
    for t_sent, x, y in sent:
        c = first.get((x, y))
        if c is not None:
            latencies.append(c.arrival - t_sent)
            answered_fresh += fresh(c)
    out: Dict[str, Any] = {'poses': len(sent), 'answered': len(latencies),
                           'answered_fresh': answered_fresh}
    out.update(percentiles(latencies, 'latency'))
    out[RAW_LATENCIES] = latencies   # pooled over rounds by latency_part, then dropped
    return out


def pooled(runs: Sequence[Dict[str, Any]]) -> Dict[str, Any]:
    """Merge the rounds of one target: latency percentiles over all their poses.

    The other fields (stream, CPU, set-up) are the last round's; ``round_p50_ms`` lists
    each round's median, so that the spread between rounds shows.
    """
    out = dict(runs[-1])
    latencies = [v for run in runs for v in run[RAW_LATENCIES]]
    out.update({'rounds': len(runs), 'poses': sum(r['poses'] for r in runs),
                'answered': sum(r['answered'] for r in runs),
                'answered_fresh': sum(r['answered_fresh'] for r in runs),
                'round_p50_ms': [r['latency_p50_ms'] for r in runs]})
    out.update(percentiles(latencies, 'latency'))
    out.pop(RAW_LATENCIES)
    return out


def load_report(path: Path, t0: float, t1: float) -> Dict[str, Any]:
    """Summarise load_node's report over the window [t0, t1]."""
    if not path.exists():
        return {'error': 'load_node wrote no report'}
    report = json.loads(path.read_text())
    out = {k: report[k] for k in ('obstacles', 'rate_hz', 'vary', 'markers_listener',
                                  'marker_bytes_mean')}
    for key, times in (('published', report['published_times']),
                       ('markers', report['marker_times'])):
        inside = np.array([t for t in times if t0 <= t <= t1])
        out[f'{key}_in_window'] = int(inside.size)
        out[f'{key}_rate_hz'] = rounded(inside.size / (t1 - t0))
        out[f'{key}_largest_gap_ms'] = rounded(np.diff(inside).max() * 1e3) if inside.size > 1 \
            else None
    return out
