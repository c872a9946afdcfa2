"""Benchmarks of the ROS 2 nodes: latency floor, loop under load, jitter, CPU, recording.

A node under test runs as its own process, started as ``ros2 run`` would start it
(``python -m vfo_avoid_ros.nodes.<node> --ros-args --params-file P -r __ns:=/<unique>``,
P being config/experiment1.yaml keyed by the namespaced node names: rcl matches a plain
``vfo_controller:`` key only in the root namespace), on a DDS domain of its own with
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST. The probe that publishes poses and times the
answers is a node in this process (time.perf_counter at publish and in the receiving
callback). A command is *fresh* when its controller_state row (paired with it by DDS
source timestamps: a step publishes its command, then its row) has stopped == 0; the
rates, gaps and jitters count fresh commands only.

Parts (``--parts``, all by default):

latency   pose-to-command latency, ``--samples`` poses (800) after 1 s of warm-up, for
          benchmarks/echo_node.py (a bare rclpy node: pose in, Float64MultiArray out:
          the floor; with the controller's default realtime_priority) and the controller
          with trigger 'pose' (the two take turns, 16 rounds of a sixteenth of the poses
          each, pooled) and trigger 'timer', each
          with 1 and ``--obstacles`` (10,000: evaluation.random_scenes.obstacle_field, a dense
          A1/A3 field round the path) obstacles, latched. The poses are sent every
          (1 + 1/samples)/45 s, so that their phase against a 45 Hz timer sweeps one
          whole period: the 'timer' latency includes the wait for the next tick.
load      the measured problem: the controller (each trigger), poses at 45 Hz for
          ``--seconds`` (10) from the probe, a latched Path, the obstacles republished at
          ``--republish-hz`` (10) by benchmarks/load_node.py (another process), which also
          listens to obstacle_markers: rate of fresh commands, largest gap, jitter p99
          (|inter-arrival - 1/45|), fraction of non-zero commands, latency.
jitter    three times ``--jitter-seconds`` (60) of the scenario, controller (trigger
          'timer'), drive emulator (system clock) and recorder processes, plus load_node
          (the obstacles at 10 Hz, a markers listener): control period jitter p99
          (|period - 1/45|) at the controller (source timestamps of its fresh commands,
          pooled over the three runs; each run's own too) and at a listener, and the
          CPU share of every process (with its live descendants: the controller's input
          process is counted as the controller's). With the controller's default
          realtime_priority (50: SCHED_FIFO) and under normal scheduling
          (realtime_priority 0), taking turns; beside the controller
          benchmarks/tick_floor.py, a bare loop sleeping to the same ticks with the same
          scheduling: the floor that the machine alone leaves.
cpu       the same graph at experiment 1's rates (45 Hz control and vision, 512 Hz drive
          loops, recorder) with its 1 obstacle for ``--seconds``, trigger 'pose' (the
          default, which experiment 1 runs) and 'timer': CPU share of each process
          (/proc/<pid>/stat utime + stime over the window / wall time; 1.0 = one core).
recorder  a recorder process at 5x experiment 1's message rate (1125 msg/s) for 10 s,
          then SIGINT: messages sent minus messages in the bag.
lockstep  30 s of experiment 1 / wall time of nodes.graph.run_lockstep (no recorder).
fuzz      test/fuzz_engine.py run as a script (``--fuzz-inputs``, 10,000).

The obstacles are republished two ways (load and jitter): the same list each time, which
the controller drops after a compare, and, key suffix ``_varied``, a new list each time
(load_node ``--vary``: the table shifted by a different 0.1 mm step, as a perception
node's output changes from frame to frame), which it parses, checks and draws every time
(latest wins).

Experiment, off by default: ``--tuned-controller`` (benchmarks/tuned_controller.py: the
package's node with the GC frozen after start-up and a 0.5 ms GIL switch interval, the
change proposed for it).

benchmarks/ros.json (``--out``): ``latency``, ``load``, ``jitter``, ``cpu`` (one entry per
run, keyed <target>_<obstacles>_obstacles; each with its ``stream`` of commands and, for
the graph runs, ``cpu_share``), ``obstacle_field`` (the large load and its A1/A3 checks),
the flat keys of fuzz (fuzz_*), recorder (recorder_*) and lockstep (lockstep_*),
``goals`` (a list, what benchmarks/tables.py puts in the README: name, what, measured,
goal, met (the computed pass flag; None: not measured), derived (this script's reading
of "never late", not an issue's number)), ``controller_variant``,
``part_wall_s`` and ``provenance``.

Run: python benchmarks/ros.py [--parts latency,load,...] [--seconds 10]
     [--jitter-seconds 60] [--samples 800] [--obstacles 10000] [--republish-hz 10]
     [--fuzz-inputs 10000] [--tuned-controller]
     [--out benchmarks/ros.json]; benchmarks/run.py runs it with the other benchmarks.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time
from typing import (
    Any,
    Callable,
    Dict,
    Iterator,
    List,
    Mapping,
    NamedTuple,
    Optional,
    Sequence,
    Tuple,
)

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as PathMsg
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from scipy.spatial import cKDTree
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.bag.reader import read_messages
from vfo_avoid_ros.config.experiment import obstacle_table
from vfo_avoid_ros.config.nodes import REALTIME_PRIORITY
from vfo_avoid_ros.config.params_file import load_experiment, section
from vfo_avoid_ros.config.topics import PACKAGE_TOPICS
from vfo_avoid_ros.control.apf import Obstacles
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.control.scene import check_reference, overlapping_pairs
from vfo_avoid_ros.control.state_row import FIELD_INDEX, STATE_FIELDS
from vfo_avoid_ros.conversion.messages import (
    obstacles_msg,
    pose_msg,
    reference_path_msg,
    state_from_msg,
    state_msg,
    time_msg,
    wheels_msg,
)
from vfo_avoid_ros.evaluation.provenance import stamp
from vfo_avoid_ros.evaluation.random_scenes import obstacle_field
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.drive_emulator import JOINT_NAMES
from vfo_avoid_ros.nodes.graph import run_lockstep
import yaml

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / 'benchmarks'
CONFIG = ROOT / 'config' / 'experiment1.yaml'
EXPERIMENT = load_experiment(CONFIG)
REFERENCE = make_reference(EXPERIMENT.scenario)
RATE = EXPERIMENT.controller.control_rate          # 45 Hz: control and vision
PERIOD = 1.0 / RATE
SEC = 1_000_000_000
#: wall-clock seconds of poses discarded between "ready" and the measuring window
WARM_UP = 1.0
#: warm-up of the graph runs [s]: discovery between their six processes goes on after the
#: controller answers, and a reader matched late stalls its writer (the recorder matching
#: the emulator's topics 2-3 s after start held the pose stream for 0.27 s)
GRAPH_WARM_UP = 6.0
#: how long a node process may take to answer (start-up, 10,000 obstacles prepared) [s]
READY_TIMEOUT = 120.0
#: experiment 1's recorded topics, each at the 45 Hz vision rate (recorder part)
RECORDED = ('pose', 'joint_states', 'wheel_velocities', 'controller_state', '/clock')
#: the nodes of the experiment file, by name
NODES = ('scenario', 'vfo_controller', 'mtv3_emulator', 'recorder')
STOPPED, T, X, Y, IN_DELTA = (FIELD_INDEX[k] for k in ('stopped', 't', 'x', 'y', 'in_delta'))
#: the issues' goals (and derived ones, marked so)
LATENCY_RATIO_GOAL = 1.25        # controller p50 / echo p50, trigger 'pose'
LATENCY_P99_GOAL_MS = 5.0        # trigger 'pose'
JITTER_P99_GOAL_MS = 1.0
CPU_GOAL = 0.10                  # of one core, controller with 1 obstacle
RATE_TOLERANCE_HZ = 0.5         # issue 12: 45 +- 0.5 Hz of commands from fresh poses
#: the echo node and the controller take turns this many times (benchmarks.latency_part):
#: a run's median moves by +-0.2 ms with where the scheduler puts its processes, so the
#: pooled medians need many runs of each
LATENCY_ROUNDS = 16
#: the key under which probe_run hands its raw latencies to latency_part
RAW_LATENCIES = '_latencies_s'
#: the jitter's graph run is repeated and its periods pooled: one 60 s run's p99 moves by
#: several tenths of a millisecond between runs
JITTER_ROUNDS = 3
#: the jitter's second configuration besides the controller's default realtime_priority
NORMAL_SCHEDULING = 0
#: the key suffix of that configuration's jitter run
NORMAL_SUFFIX = '_normal_scheduling'
#: the key under which graph_run hands the fresh commands' source times to jitter_part
RAW_SOURCES = '_sources_s'
#: the same for the ticks of benchmarks/tick_floor.py beside the controller
RAW_FLOOR = '_floor_s'
#: which controller runs: 'package' (python -m vfo_avoid_ros.nodes.controller) or
#: 'tuned' (benchmarks/tuned_controller.py: the package's node, GC frozen, 0.5 ms switch)
CONTROLLER = {'variant': 'package'}
#: the key suffix of the load and jitter runs whose obstacle lists change at every
#: republication (load_node --vary)
VARIED_SUFFIX = '_varied'
_DOMAINS = 0
_NAMESPACES = 0


def next_domain_id() -> int:
    """Return a DDS domain id of its own for each benchmark run (1..200)."""
    global _DOMAINS
    _DOMAINS += 1
    return 1 + (os.getpid() * 7 + _DOMAINS) % 200


def next_namespace(part: str) -> str:
    """Return a namespace no other run (nor another process's) uses."""
    global _NAMESPACES
    _NAMESPACES += 1
    return f'/bench_{part}_{os.getpid()}_{_NAMESPACES}'


def obstacle_load(count: int) -> np.ndarray:
    """Experiment 1's obstacle and count - 1 small ones packed round its path (A1, A3)."""
    first = obstacle_table(EXPERIMENT.scenario)[:1]
    if count <= 1:
        return first
    return obstacle_field(REFERENCE, count - 1, 60.0, keep=first,
                          start=EXPERIMENT.drive.initial_pose)


def field_summary(count: int) -> Dict[str, Any]:
    """Describe the large obstacle load: how it is made and that A1 and A3 hold."""
    table = obstacle_load(count)
    obstacles = Obstacles.from_array(table)
    centres = table[1:, :2]
    spacing = float(np.min(cKDTree(centres).query(centres, k=2)[0][:, 1])) if count > 2 \
        else None
    return {'obstacles': count, 'made_by': 'evaluation.random_scenes.obstacle_field: experiment '
            "1's obstacle, then a square grid of small zones packed round the reference "
            'path, the cells nearest the path first',
            'small_r_m': _r(table[1:, 2].min()) if count > 1 else None,
            'small_R_m': _r(table[1:, 3].min()) if count > 1 else None,
            'grid_spacing_m': _r(spacing, 4),
            'A3_overlapping_pairs': int(len(overlapping_pairs(obstacles))),
            'A1_issues_60s': len(check_reference(obstacles, REFERENCE, 60.0)),
            'nearest_zone_to_path_m': _r(float(np.min(
                cKDTree(REFERENCE.positions(np.arange(0.0, 60.0, 0.01))).query(table[:, :2])[0]
                - table[:, 3])), 4)}


def probe_pose(k: int) -> Tuple[float, float, float]:
    """Pose k of the probe: round obstacle 1 in its Gamma (the APF and A2 at work)."""
    a = 0.05 * k
    return 0.48 + 0.28 * math.cos(a), -0.3 + 0.28 * math.sin(a), 2.24 + 0.02 * k


def _child_env(domain: int) -> Dict[str, str]:
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONPATH=str(ROOT),
                ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')


def _r(value: Optional[float], digits: int = 3) -> Optional[float]:
    return None if value is None or not math.isfinite(value) else round(float(value), digits)


def _percentiles(values_s: Sequence[float], prefix: str) -> Dict[str, Optional[float]]:
    if not len(values_s):
        return {f'{prefix}_p50_ms': None, f'{prefix}_p99_ms': None, f'{prefix}_max_ms': None}
    ms = np.asarray(values_s, dtype=float) * 1e3
    return {f'{prefix}_p50_ms': _r(np.percentile(ms, 50)),
            f'{prefix}_p99_ms': _r(np.percentile(ms, 99)),
            f'{prefix}_max_ms': _r(ms.max())}


def _spin_until(executor: Any, done: Callable[[], bool], timeout: float, what: str,
                check: Callable[[], None] = lambda: None) -> None:
    deadline = time.monotonic() + timeout
    while not done():
        check()
        if time.monotonic() > deadline:
            raise TimeoutError(f'{what} did not happen within {timeout:g} s')
        executor.spin_once(timeout_sec=0.01)


# -- processes ------------------------------------------------------------------------------
def _stat(pid: int) -> Optional[List[str]]:
    """Return fields 3.. of /proc/<pid>/stat (proc(5)); None if the process is gone."""
    try:
        text = Path(f'/proc/{pid}/stat').read_text()
    except OSError:
        return None
    return text[text.rindex(')') + 2:].split()


def cpu_seconds(pid: int) -> Optional[float]:
    """Return the CPU time (user + system, all threads) of ``pid`` and its descendants [s].

    The controller's input process is a grandchild (a child of multiprocessing's fork
    server), and its work is the controller's. Live descendants only.
    """
    own = _stat(pid)
    if own is None:
        return None
    parents = {}
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit() and (fields := _stat(int(entry.name))) is not None:
            parents[int(entry.name)] = (int(fields[1]), fields)
    tree, total = {pid}, 0
    changed = True
    while changed:
        changed = False
        for child, (parent, _fields) in parents.items():
            if parent in tree and child not in tree:
                tree.add(child)
                changed = True
    for member in tree:
        fields = own if member == pid else parents[member][1]
        total += int(fields[11]) + int(fields[12])
    return total / os.sysconf('SC_CLK_TCK')


class Child:
    """A node process with its log; stopped by SIGINT (then SIGKILL) at the end."""

    def __init__(self, name: str, argv: List[str], env: Mapping[str, str],
                 log_dir: Path) -> None:
        self.name = name
        self.log_path = log_dir / f'{name}.log'
        with self.log_path.open('w') as log:
            self.proc = subprocess.Popen(argv, env=dict(env), cwd=ROOT, stdout=log,
                                         stderr=subprocess.STDOUT)
        self.exit_code: Optional[int] = None

    def check(self) -> None:
        """Raise RuntimeError if the process has ended."""
        if self.proc.poll() is not None:
            raise RuntimeError(f'{self.name} exited with {self.proc.returncode}:\n'
                               + self.log_tail())

    def log_tail(self, lines: int = 30) -> str:
        """Return the end of the process's output."""
        return '\n'.join(self.log_path.read_text(errors='replace').splitlines()[-lines:])

    def cpu(self) -> Optional[float]:
        """Return the process's CPU time so far [s]."""
        return cpu_seconds(self.proc.pid)

    def stop(self, timeout: float = 20.0) -> Optional[int]:
        """SIGINT, wait, SIGKILL if it has to; return the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.exit_code = self.proc.returncode
        return self.exit_code


def scheduling(priority: int, granted: bool) -> str:
    """Say how a process was scheduled: 'realtime_priority 50', '... refused', 'normal'."""
    if not priority:
        return 'normal scheduling'
    return f'realtime_priority {priority}' + ('' if granted else ' refused')


def granted_fifo(child: 'Child') -> bool:
    """Return whether a controller or echo node said it runs under SCHED_FIFO.

    The controller logs 'control steps under SCHED_FIFO' or '... refused'; the echo node
    says only 'priority N refused'.
    """
    log = child.log_tail(10_000)
    return 'refused' not in log if child.name == 'echo' else 'under SCHED_FIFO' in log


@contextlib.contextmanager
def _logs_on_timeout(children: Sequence[Child]) -> Iterator[None]:
    """Add the end of each process's output to a TimeoutError."""
    try:
        yield
    except TimeoutError as err:
        logs = '\n'.join(f'--- {c.name}:\n{c.log_tail()}' for c in children)
        raise TimeoutError(f'{err}\n{logs}') from err


def node_argv(node: str, params: Path, namespace: str, *extra: str) -> List[str]:
    """Return the command line of a package node, as ``ros2 run`` would start it.

    With ``--tuned-controller`` the controller is benchmarks/tuned_controller.py instead.
    """
    program = ['-m', f'vfo_avoid_ros.nodes.{node}']
    if node == 'controller' and CONTROLLER['variant'] == 'tuned':
        program = [str(BENCH / 'tuned_controller.py')]
    return [sys.executable, *program, '--ros-args', '--params-file', str(params), '-r',
            f'__ns:={namespace}', *extra]


def namespaced_params(path: Path, namespace: str,
                      overrides: Optional[Mapping[str, Mapping[str, Any]]] = None) -> Path:
    """Write experiment 1's parameter file keyed by ``namespace/node``; return its path."""
    doc = yaml.safe_load(CONFIG.read_text()) or {}
    out = {}
    for name in NODES:
        values = section(doc, name)
        values.update((overrides or {}).get(name, {}))
        out[f'{namespace}/{name}'] = {'ros__parameters': values}
    path.write_text(yaml.safe_dump(out, sort_keys=False))
    return path


# -- what the probe receives ----------------------------------------------------------------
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
        self._status = f'{namespace}/vfo_controller: inputs'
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
            if status.name == self._status:
                for kv in status.values:
                    if kv.key == 'obstacles':
                        self.obstacles_in_force = int(kv.value)

    def last_row(self) -> Optional[Tuple[float, ...]]:
        """Return the newest controller_state row received (None: none yet)."""
        return state_from_msg(self.states[-1][2]) if self.states else None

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
    return {f'{prefix}_p99_ms': _r(np.percentile(dev, 99) * 1e3),
            f'{prefix}_max_ms': _r(dev.max() * 1e3)}


def stream_stats(commands: Sequence[Command], t0: float, t1: float,
                 period: float = PERIOD) -> Dict[str, Any]:
    """Return rate, gaps and jitter of the fresh commands that arrived in [t0, t1].

    Jitter is |inter-arrival - ``period``| (the control period, or the pose period for
    commands that answer poses) between consecutive fresh commands, at the listener
    (arrival times) and at the controller (DDS source timestamps of the commands).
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
        'window_s': _r(span), 'nominal_period_ms': _r(period * 1e3, 4),
        'commands': len(inside), 'fresh_commands': len(good),
        'fresh_rate_hz': _r(len(good) / span), 'all_rate_hz': _r(len(inside) / span),
        'largest_gap_ms': _r(edges.max() * 1e3),
        'nonzero_fraction': _r(sum(1 for c in inside if any(c.data)) / len(inside), 4)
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
    out.update(_percentiles(latencies, 'latency'))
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
    out.update(_percentiles(latencies, 'latency'))
    out.pop(RAW_LATENCIES)
    return out


def _load_report(path: Path, t0: float, t1: float) -> Dict[str, Any]:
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
        out[f'{key}_rate_hz'] = _r(inside.size / (t1 - t0))
        out[f'{key}_largest_gap_ms'] = _r(np.diff(inside).max() * 1e3) if inside.size > 1 \
            else None
    return out


# -- (a) the probe: pose-to-command latency and the loop under input load -------------------
class Probe:
    """A node in this process that publishes poses, a Path, obstacles, and listens."""

    def __init__(self, domain: int, namespace: str) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node('probe', namespace=namespace, context=self.context,
                                      start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.listener = Listener(self.node, namespace)
        self.pose_pub = self.node.create_publisher(PoseStamped, 'pose', qos.RELIABLE)
        self.ref_pub = self.node.create_publisher(PathMsg, 'reference', qos.LATCHED)
        self.obs_pub = self.node.create_publisher(Float64MultiArray, 'obstacles', qos.LATCHED)
        self.sent: List[Tuple[int, float, float, float]] = []   # (k, perf_counter, x, y)
        self._k = 0
        self._due: Optional[float] = None

    def now_ns(self) -> int:
        """Return the node clock (system time) [ns]."""
        return self.node.get_clock().now().nanoseconds

    def send_pose(self) -> None:
        """Publish the next probe pose, stamped now."""
        x, y, theta = probe_pose(self._k)
        msg = pose_msg(self.now_ns(), x, y, theta, 'map')
        self.sent.append((self._k, time.perf_counter(), x, y))
        self._k += 1
        self.pose_pub.publish(msg)

    def stream(self, period: float, until: Callable[[], bool], check: Callable[[], None],
               timeout: float, what: str) -> None:
        """Send poses every ``period`` s until ``until()``, spinning in between.

        The schedule continues the previous stream's: the first pose is due one period
        (of that stream) after its last one.
        """
        deadline = time.perf_counter() + timeout
        if self._due is None:
            self._due = time.perf_counter()
        while not until():
            while (wait := self._due - time.perf_counter()) > 0:
                self.executor.spin_once(timeout_sec=wait)
            self.send_pose()
            self._due += period
            check()
            if time.perf_counter() > deadline:
                raise TimeoutError(f'{what} did not happen within {timeout:g} s')

    def spin_for(self, seconds: float) -> None:
        """Spin (receive) for ``seconds``."""
        end = time.perf_counter() + seconds
        while (wait := end - time.perf_counter()) > 0:
            self.executor.spin_once(timeout_sec=wait)

    def close(self) -> None:
        """Destroy the node and shut its context down."""
        self.node.destroy_node()
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.context)


def probe_run(target: str, count: int, period: float, poses: int,
              republish_hz: float = 0.0, vary: bool = False) -> Dict[str, Any]:
    """Run ``target`` ('echo', or a controller trigger) against the probe.

    The probe publishes a latched Path and, unless ``republish_hz``, the obstacle table
    latched; with ``republish_hz`` load_node republishes it (``vary``: a new list each
    time) and listens to the markers.
    Once the target answers (and the controller has the table in force), a warm-up of
    poses (1 s; GRAPH_WARM_UP with load_node, a third process to discover), then ``poses``
    poses every ``period`` s: the latency of each and the stream of commands during them.
    """
    domain, namespace = next_domain_id(), next_namespace(target)
    table = obstacle_load(count)
    env = _child_env(domain)
    echo = target == 'echo'
    with tempfile.TemporaryDirectory() as tmp, contextlib.ExitStack() as stack:
        work = Path(tmp)
        children: List[Child] = []

        def start(name: str, argv: List[str]) -> None:
            children.append(Child(name, argv, env, work))
            stack.callback(children[-1].stop)

        if echo:   # with the scheduling the controller asks for by default
            start('echo', [sys.executable, str(BENCH / 'echo_node.py'), '--priority',
                           str(REALTIME_PRIORITY), '--ros-args', '-r', f'__ns:={namespace}'])
        else:
            params = namespaced_params(work / 'params.yaml', namespace)
            start('controller', node_argv('controller', params, namespace, '-p',
                                          f'trigger:={target}'))
        load_out = work / 'load.json'
        if republish_hz:
            np.save(work / 'obstacles.npy', table)
            start('load', [sys.executable, str(BENCH / 'load_node.py'), '--obstacles',
                           str(work / 'obstacles.npy'), '--rate', str(republish_hz), '--out',
                           str(load_out), *(['--vary'] if vary else []), '--ros-args', '-r',
                           f'__ns:={namespace}'])
        probe = Probe(domain, namespace)
        stack.callback(probe.close)
        listen = probe.listener
        horizon = max(60.0, 2.0 * (WARM_UP + poses * period) + 30.0)
        probe.ref_pub.publish(reference_path_msg(REFERENCE, probe.now_ns(), horizon, 0.02,
                                                 'map'))
        if not republish_hz:
            probe.obs_pub.publish(obstacles_msg(table))

        def check() -> None:
            for child in children:
                child.check()

        def ready() -> bool:
            if echo:
                return bool(listen.wheels)
            row = listen.last_row()
            return (row is not None and row[STOPPED] == 0.0
                    and listen.obstacles_in_force == len(table))

        t_start = time.perf_counter()
        with _logs_on_timeout(children):
            probe.stream(PERIOD, ready, check, READY_TIMEOUT, f'{target} answering with '
                         f'{len(table)} obstacles in force')
        setup = time.perf_counter() - t_start
        warm_up = GRAPH_WARM_UP if republish_hz else WARM_UP
        warm_end = time.perf_counter() + warm_up
        probe.stream(PERIOD, lambda: time.perf_counter() >= warm_end, check, 2 * warm_up + 5,
                     'the warm-up')
        first = len(probe.sent)
        cpu0, wall0 = children[0].cpu(), time.perf_counter()
        probe.stream(period, lambda: len(probe.sent) >= first + poses, check,
                     2 * poses * period + 10, f'{poses} poses')
        # the last pose's answer comes while the probe spins, as every other one's: reading
        # the CPU times walks /proc for milliseconds, and an answer that arrived meanwhile
        # would be stamped late (it was the slowest answer of every round)
        probe.spin_for(period)
        cpu1, wall1 = children[0].cpu(), time.perf_counter()
        t0 = probe.sent[first][1]
        t1 = t0 + poses * period
        probe.spin_for(0.5)
        # the controller runs its default realtime_priority, the echo node takes the same
        priority, granted = REALTIME_PRIORITY, granted_fifo(children[0])
        stack.close()   # stops the processes: load_node writes its report
        codes = {c.name: c.exit_code for c in children}
        commands, unpaired = listen.commands(echo)
        window = [(t, x, y) for _k, t, x, y in probe.sent[first:]]
        out: Dict[str, Any] = {'target': 'echo node' if echo else f'controller, trigger '
                               f'{target}', 'obstacles': len(table), 'setup_s': _r(setup, 2),
                               'pose_period_ms': _r(period * 1e3, 4),
                               'realtime_priority': priority, 'realtime_granted': granted,
                               'scheduling': scheduling(priority, granted)}
        out.update(latency_stats(window, commands))
        if cpu0 is not None and cpu1 is not None:   # the target's CPU work, load or not
            out['target_cpu_share'] = _r((cpu1 - cpu0) / (wall1 - wall0), 4)
            out['target_cpu_ms_per_pose'] = _r((cpu1 - cpu0) / poses * 1e3, 4)
        # the timer steps at the control period, the rest answer each pose
        out['stream'] = stream_stats(commands, t0, t1, PERIOD if target == 'timer' else period)
        out['stream'].update(unpaired)
        if republish_hz:
            out['load'] = _load_report(load_out, t0, t1)
            out['lists'] = lists(vary)
        out['exit_codes'] = codes
        return out


def latency_part(samples: int, big: int, rounds: int = LATENCY_ROUNDS) -> Dict[str, Any]:
    """Pose-to-command latency of the echo node and both triggers, 1 and ``big`` obstacles.

    The echo node and the controller (trigger 'pose') take turns, ``rounds`` times
    ``samples / rounds`` poses each, and each one's latencies are pooled: the floor and
    the controller are measured over the same stretch of the machine's life (on an idle
    machine the echo's own p50 moves by half a millisecond from one minute to the next).
    The 'timer' trigger, whose latency is the wait for its tick, runs once.
    """
    per_round = max(1, samples // rounds)
    period = PERIOD * (1.0 + 1.0 / per_round)   # the phase against a timer sweeps once
    out: Dict[str, Any] = {}
    for count in (1, big):
        turns: Dict[str, List[Dict[str, Any]]] = {'echo': [], 'pose': []}
        for k in range(rounds):
            for target in turns:
                print(f'... latency: {target}, {count} obstacles, round {k + 1}/{rounds}',
                      file=sys.stderr, flush=True)
                turns[target].append(probe_run(target, count, period, per_round))
        for target, runs in turns.items():
            out[f'{target}_{count}_obstacles'] = pooled(runs)
        print(f'... latency: timer, {count} obstacles', file=sys.stderr, flush=True)
        timer = probe_run('timer', count, PERIOD * (1.0 + 1.0 / samples), samples)
        timer.pop(RAW_LATENCIES)
        out[f'timer_{count}_obstacles'] = timer
    return out


def load_part(seconds: float, big: int, republish_hz: float) -> Dict[str, Any]:
    """Run the measured problem per trigger: 45 Hz poses, obstacles at 10 Hz, markers."""
    out: Dict[str, Any] = {}
    for target in ('pose', 'timer'):
        for vary in (False, True):
            print(f'... load: trigger {target}, {lists(vary)}', file=sys.stderr, flush=True)
            run = probe_run(target, big, PERIOD, int(round(seconds * RATE)),
                            republish_hz=republish_hz, vary=vary)
            run.pop(RAW_LATENCIES)
            out[f'{target}_{big}_obstacles' + (VARIED_SUFFIX if vary else '')] = run
    return out


def lists(vary: bool) -> str:
    """Say what the republished obstacle lists were."""
    return 'a new list each time' if vary else 'the same list each time'


# -- (b) the whole graph as processes: jitter and CPU -------------------------------------
def graph_run(count: int, seconds: float, trigger: str = 'timer',
              republish_hz: float = 0.0, keep_sources: bool = False,
              realtime_priority: int = REALTIME_PRIORITY,
              vary: bool = False) -> Dict[str, Any]:
    """Scenario, controller, emulator (system clock) and recorder as processes.

    ``realtime_priority``: the controller's parameter of that name (0: normal scheduling;
    given on the command line only when it is not the default).

    ``keep_sources``: also return the DDS source times of the fresh commands in the window
    (under RAW_SOURCES, for jitter_part to pool), and run benchmarks/tick_floor.py beside
    the controller (its ticks in the window under RAW_FLOOR: the floor of the jitter).

    With ``republish_hz``, load_node republishes ``count`` obstacles (``vary``: a new list
    each time) and listens to the markers. Once the controller sends fresh commands with
    the table in force: GRAPH_WARM_UP s of warm-up, then ``seconds`` of commands and of
    each process's CPU time.
    """
    domain, namespace = next_domain_id(), next_namespace('graph')
    table = obstacle_load(count)
    env = _child_env(domain)
    with tempfile.TemporaryDirectory() as tmp, contextlib.ExitStack() as stack:
        work = Path(tmp)
        bag = work / 'bag'
        # one Path for the whole run: the deadlock-free freezing moves the schedule ahead
        # of the clock in the dense field (24 s in 66 s), and a rolling window renewed on
        # the clock would end under the robot (then at rest at its final point)
        horizon = 2.0 * (GRAPH_WARM_UP + seconds) + 30.0
        params = namespaced_params(work / 'params.yaml', namespace, {
            'scenario': {'use_sim_time': False, 'path_horizon': horizon},
            'vfo_controller': {'use_sim_time': False, 'trigger': trigger},
            'mtv3_emulator': {'use_sim_time': False, 'clock_mode': 'system',
                              'publish_clock': False},
            # what `vfo_avoid experiment` records; /clock is not published on the wall
            # clock (and is global: another process's could get in)
            'recorder': {'output': str(bag),
                         'topics': [t for t in PACKAGE_TOPICS if t != '/clock']}})
        children: Dict[str, Child] = {}

        def start(name: str, argv: List[str]) -> None:
            children[name] = Child(name, argv, env, work)
            stack.callback(children[name].stop)

        start('scenario', node_argv('scenario', params, namespace))
        priority_args = ([] if realtime_priority == REALTIME_PRIORITY
                         else ['-p', f'realtime_priority:={realtime_priority}'])
        start('controller', node_argv('controller', params, namespace, '-p',
                                      f'trigger:={trigger}', *priority_args))
        start('emulator', node_argv('drive_emulator', params, namespace))
        start('recorder', node_argv('recorder', params, namespace))
        load_out = work / 'load.json'
        if republish_hz:
            np.save(work / 'obstacles.npy', table)
            start('load', [sys.executable, str(BENCH / 'load_node.py'), '--obstacles',
                           str(work / 'obstacles.npy'), '--rate', str(republish_hz), '--out',
                           str(load_out), *(['--vary'] if vary else []), '--ros-args', '-r',
                           f'__ns:={namespace}'])
        floor_out = work / 'floor.json'
        if keep_sources:
            start('floor', [sys.executable, str(BENCH / 'tick_floor.py'), '--rate', str(RATE),
                            '--priority', str(realtime_priority), '--out', str(floor_out)])
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        stack.callback(rclpy.try_shutdown, context=context)
        node = rclpy.create_node('listener', namespace=namespace, context=context,
                                 start_parameter_services=False)
        stack.callback(node.destroy_node)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        listen = Listener(node, namespace)

        def check() -> None:
            for child in children.values():
                child.check()

        def ready() -> bool:
            row = listen.last_row()
            return (row is not None and row[STOPPED] == 0.0
                    and listen.obstacles_in_force == len(table))

        t_start = time.perf_counter()
        with _logs_on_timeout(list(children.values())):
            _spin_until(executor, ready, READY_TIMEOUT,
                        f'fresh commands with {len(table)} obstacles in force', check)
        setup = time.perf_counter() - t_start
        warm_end = time.perf_counter() + GRAPH_WARM_UP
        _spin_until(executor, lambda: time.perf_counter() >= warm_end, GRAPH_WARM_UP + 5,
                    'warm-up')
        cpu0 = {name: child.cpu() for name, child in children.items()}
        t0 = time.perf_counter()
        end = t0 + seconds
        while (wait := end - time.perf_counter()) > 0:
            executor.spin_once(timeout_sec=min(wait, 0.5))
            check()
        t1 = time.perf_counter()
        cpu1 = {name: child.cpu() for name, child in children.items()}
        executor.spin_once(timeout_sec=0.2)
        granted = bool(realtime_priority) and granted_fifo(children['controller'])
        stack.close()
        commands, unpaired = listen.commands()
        out: Dict[str, Any] = {'obstacles': len(table), 'trigger': trigger,
                               'realtime_priority': realtime_priority,
                               'realtime_granted': granted,
                               'scheduling': scheduling(realtime_priority, granted),
                               'republish_hz': republish_hz, 'setup_s': _r(setup, 2)}
        out['stream'] = stream_stats(commands, t0, t1)
        out['stream'].update(unpaired)
        if keep_sources:
            out[RAW_SOURCES] = [c.source_ns * 1e-9 for c in commands
                                if t0 <= c.arrival <= t1 and fresh(c)]
            floor = json.loads(floor_out.read_text()) if floor_out.exists() else {}
            out[RAW_FLOOR] = [t for t in floor.get('ticks', []) if t0 <= t <= t1]
            out['floor_granted'] = floor.get('granted')
        out['cpu_share'] = {name: (_r((cpu1[name] - cpu0[name]) / (t1 - t0), 4)
                                   if cpu0[name] is not None and cpu1[name] is not None
                                   else None) for name in children}
        out['exit_codes'] = {name: child.exit_code for name, child in children.items()}
        out['bag_mb'] = _r(sum(f.stat().st_size for f in bag.rglob('*') if f.is_file()) / 1e6,
                           1) if bag.exists() else None
        if republish_hz:
            out['load'] = _load_report(load_out, t0, t1)
            out['lists'] = lists(vary)
        return out


def jitter_part(seconds: float, big: int, republish_hz: float,
                rounds: int = JITTER_ROUNDS) -> Dict[str, Any]:
    """Control period jitter with the whole graph and the obstacles republished.

    Three configurations, taking turns: the controller's default realtime_priority with
    the same list republished, the same under normal scheduling (NORMAL_SCHEDULING, key
    suffix NORMAL_SUFFIX) and the default with a new list each time (VARIED_SUFFIX). Each
    runs ``rounds`` times and its p99 is taken over the periods of all of them
    (``round_p99_ms``: each run's own). The other fields are the last run's.
    """
    configs = {'': (REALTIME_PRIORITY, False), NORMAL_SUFFIX: (NORMAL_SCHEDULING, False),
               VARIED_SUFFIX: (REALTIME_PRIORITY, True)}
    runs: Dict[str, List[Dict[str, Any]]] = {suffix: [] for suffix in configs}
    for k in range(rounds):
        for suffix, (priority, vary) in configs.items():
            print(f'... jitter: {scheduling(priority, True)}, {lists(vary)}, round '
                  f'{k + 1}/{rounds}', file=sys.stderr, flush=True)
            runs[suffix].append(graph_run(big, seconds, 'timer', republish_hz,
                                          keep_sources=True, realtime_priority=priority,
                                          vary=vary))
    out: Dict[str, Any] = {}
    for suffix, done in runs.items():
        priority = configs[suffix][0]
        pooled = np.concatenate([deviations(np.array(r.pop(RAW_SOURCES)), PERIOD)
                                 for r in done])
        floors = [deviations(np.array(r.pop(RAW_FLOOR)), PERIOD) for r in done]
        floor = np.concatenate(floors)
        run = dict(done[-1])
        run.update({'rounds': rounds,
                    'round_p99_ms': [r['stream']['jitter_at_controller_p99_ms'] for r in done],
                    'pooled_jitter_at_controller_p99_ms': _r(np.percentile(pooled, 99) * 1e3),
                    'pooled_periods': int(pooled.size),
                    'floor_round_p99_ms': [_r(np.percentile(f, 99) * 1e3) if f.size else None
                                           for f in floors],
                    'floor_pooled_jitter_p99_ms': (_r(np.percentile(floor, 99) * 1e3)
                                                   if floor.size else None),
                    'floor_periods': int(floor.size)})
        run['realtime_granted'] = all(r['realtime_granted'] for r in done)
        run['scheduling'] = scheduling(priority, run['realtime_granted'])
        out[f'timer_{big}_obstacles{suffix}'] = run
    return out


def cpu_part(seconds: float) -> Dict[str, Any]:
    """CPU share of each node at experiment 1's rates, with its 1 obstacle, per trigger.

    'pose' first: experiment 1 runs the controller's default trigger.
    """
    return {f'{trigger}_1_obstacles': graph_run(1, seconds, trigger)
            for trigger in ('pose', 'timer')}


# -- (c) the recorder at 5x the experiment's message rate ------------------------------------
def _joint_state(ns: int, k: int) -> JointState:
    msg = JointState()
    msg.header.stamp = time_msg(ns)
    msg.name = list(JOINT_NAMES)
    msg.position = [0.01 * k, -0.01 * k]
    msg.velocity = [3.0, -2.5]
    return msg


def _messages(k: int) -> Dict[str, Any]:
    """One message per recorded topic, sized like the experiment's."""
    ns = k * SEC // 225
    row = [0.001 * k] * len(STATE_FIELDS)
    return {'pose': pose_msg(ns, 0.1, 0.2, 0.3, 'map'), 'joint_states': _joint_state(ns, k),
            'wheel_velocities': wheels_msg(1.0, -1.0), 'controller_state': state_msg(row),
            '/clock': Clock(clock=time_msg(ns))}


def recorder_loss(factor: int = 5, seconds: float = 10.0) -> Dict[str, Any]:
    """Messages lost by a recorder process at ``factor`` x 45 Hz on each recorded topic."""
    rate = factor * EXPERIMENT.drive.vision_rate
    domain, namespace = next_domain_id(), next_namespace('recorder')
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node('load', namespace=namespace, context=context)
    types = {'pose': PoseStamped, 'joint_states': JointState,
             'wheel_velocities': Float64MultiArray, 'controller_state': Float64MultiArray,
             '/clock': Clock}
    pubs = {topic: node.create_publisher(types[topic], topic,
                                         qos.CLOCK if topic == '/clock' else qos.RELIABLE)
            for topic in RECORDED}
    resolved = {node.resolve_topic_name(topic): topic for topic in RECORDED}
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'bag'
        log = Path(tmp) / 'recorder.log'
        with log.open('w') as out:
            proc = subprocess.Popen(
                [sys.executable, '-m', 'vfo_avoid_ros.nodes.recorder', '--ros-args', '-r',
                 f'__ns:={namespace}', '-p', f'output:={bag}', '-p',
                 f'topics:=[{",".join(RECORDED)}]'],
                env=_child_env(domain), stdout=out, stderr=subprocess.STDOUT)
        sent = dict.fromkeys(RECORDED, 0)
        try:
            deadline = time.monotonic() + 60.0
            while not all(p.get_subscription_count() for p in pubs.values()):
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError('recorder did not start: ' + log.read_text())
                time.sleep(0.05)
            time.sleep(1.0)  # let the reliable matches settle both ways
            start = time.perf_counter()
            ticks = int(round(rate * seconds))
            for k in range(ticks):
                for topic, msg in _messages(k).items():
                    pubs[topic].publish(msg)
                    sent[topic] += 1
                time.sleep(max(0.0, start + (k + 1) / rate - time.perf_counter()))
            wall = time.perf_counter() - start
            time.sleep(2.0)  # the last messages arrive and are flushed
            proc.send_signal(signal.SIGINT)
            code = proc.wait(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
            node.destroy_node()
            rclpy.try_shutdown(context=context)
        recorded = dict.fromkeys(RECORDED, 0)
        foreign = 0
        for m in read_messages(bag):
            if m.topic in resolved:
                recorded[resolved[m.topic]] += 1
            else:
                foreign += 1
    lost = {topic: sent[topic] - recorded[topic] for topic in RECORDED}
    return {'recorder_rate_msg_s': round(sum(sent.values()) / wall, 1),
            'recorder_sent': sum(sent.values()), 'recorder_recorded': sum(recorded.values()),
            'recorder_lost_messages': sum(lost.values()), 'recorder_lost_by_topic': lost,
            'recorder_foreign_messages': foreign, 'recorder_exit_code': code}


# -- (d) lockstep speed; fuzzing -------------------------------------------------------------
def lockstep_rtf(duration: float = 30.0) -> Dict[str, Any]:
    """Time run_lockstep: simulated seconds per wall-clock second (experiment 1, no recorder)."""
    result = run_lockstep(CONFIG, duration, domain_id=next_domain_id(),
                          namespace=next_namespace('lockstep'))
    return {'lockstep_rtf': round(duration / result.wall_time, 2),
            'lockstep_wall_s': round(result.wall_time, 3)}


def fuzz_controller(n_inputs: int = 10_000, seed: int = 0) -> Dict[str, Any]:
    """Run test/fuzz_engine.py (hypothesis, a live controller node) and read its report."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / 'fuzz.json'
        subprocess.run([sys.executable, str(ROOT / 'test' / 'fuzz_engine.py'), '--inputs',
                        str(n_inputs), '--seed', str(seed), '--out', str(out)],
                       env=_child_env(next_domain_id()), check=True)
        return json.loads(out.read_text())


# -- goals and the table ---------------------------------------------------------------------
def goal(name: str, measured: Optional[float], op: str, limit: float, unit: str,
         what: str, derived: bool = False) -> Dict[str, Any]:
    """Return one goal: the measured value next to its bound and the computed verdict.

    ``met`` is None when the value could not be measured. The list of these dicts is
    what benchmarks/tables.py turns into the README's table.
    """
    tests = {'<=': lambda v: v <= limit, '<': lambda v: v < limit, '>=': lambda v: v >= limit}
    return {'name': name, 'what': what + (' (derived goal)' if derived else ''),
            'measured': measured, 'goal': f'{op} {limit:g}{unit}',
            'met': None if measured is None else bool(tests[op](measured)),
            'derived': derived}


def goals_of(results: Mapping[str, Any], big: int) -> List[Dict[str, Any]]:
    """Return the goals that the parts run can judge."""
    out: List[Dict[str, Any]] = []
    latency = results.get('latency', {})
    for count in (1, big):
        echo, pose = latency.get(f'echo_{count}_obstacles'), latency.get(f'pose_{count}_obstacles')
        if echo and pose:
            e50, p50 = echo['latency_p50_ms'], pose['latency_p50_ms']
            ratio = _r(p50 / e50) if e50 and p50 is not None else None
            both = (pose.get('scheduling') if pose.get('scheduling') == echo.get('scheduling')
                    else f'{pose.get("scheduling")} / {echo.get("scheduling")}')
            out.append(goal(
                f'latency_pose_p50_vs_echo_{count}_obstacles', ratio, '<=',
                LATENCY_RATIO_GOAL, 'x', f'pose-to-command p50, controller (trigger pose) / '
                f'echo node: {p50} / {e50} ms, {count:,} obstacle(s), both {both}'))
            out.append(goal(
                f'latency_pose_p99_{count}_obstacles', pose['latency_p99_ms'], '<=',
                LATENCY_P99_GOAL_MS, ' ms', f'pose-to-command p99 [ms], controller (trigger '
                f'pose), {count:,} obstacle(s)'))
    for key, run in results.get('jitter', {}).items():
        if key.endswith(NORMAL_SUFFIX):   # not the default: the README's scheduling table
            continue
        rounds = run.get('rounds', 1)
        out.append(goal(
            f'jitter_p99_{key}', run.get('pooled_jitter_at_controller_p99_ms',
                                         run['stream']['jitter_at_controller_p99_ms']), '<=',
            JITTER_P99_GOAL_MS, ' ms', f'control period jitter p99, abs(period - 1/{RATE:g} s), '
            f'[ms] at the controller (trigger {run["trigger"]}, {run["scheduling"]}), '
            f'{rounds} x {run["stream"]["window_s"]:g} s with emulator, scenario, recorder, '
            f'{run["obstacles"]:,} obstacles republished at {run["republish_hz"]:g} Hz '
            f'({run["lists"]}) and a markers listener; the floor, a bare '
            'Python loop sleeping to the same ticks beside it: '
            f'{run.get("floor_pooled_jitter_p99_ms")} ms'))
    for key, run in results.get('cpu', {}).items():
        out.append(goal(
            f'cpu_controller_{key}', run['cpu_share'].get('controller'), '<', CPU_GOAL,
            ' core', f'controller CPU share of one core, {run["obstacles"]:,} obstacle(s), '
            f'trigger {run["trigger"]}, experiment 1 rates'))
    for key, run in results.get('load', {}).items():
        s = run['stream']
        hz = run.get('load', {}).get('rate_hz', math.nan)
        out.append(goal(
            f'load_rate_{key}', s['fresh_rate_hz'], '>=', RATE - RATE_TOLERANCE_HZ,
            ' Hz', f'fresh commands per second [Hz], {run["target"]}, {RATE:g} Hz poses, '
            f'{run["obstacles"]:,} obstacles republished at {hz:g} Hz '
            f'({run["lists"]}), markers listener'))
        out.append(goal(
            f'load_largest_gap_{key}', s['largest_gap_ms'], '<=', round(2e3 * PERIOD, 1),
            ' ms', f'largest gap between fresh commands [ms], {run["target"]}, same load: '
            'at most two periods'))
    return out


def print_table(results: Mapping[str, Any]) -> None:
    """Print the parts' main numbers and the goals."""
    rows: List[Tuple[str, ...]] = []
    for key, run in results.get('latency', {}).items():
        rows.append((f'latency {key}', f'p50 {run["latency_p50_ms"]} / p99 '
                     f'{run["latency_p99_ms"]} / max {run["latency_max_ms"]} ms',
                     f'{run["answered"]}/{run["poses"]} answered, '
                     f'{run["answered_fresh"]} fresh'))
    for part in ('load', 'jitter', 'cpu'):
        for key, run in results.get(part, {}).items():
            s = run['stream']
            rows.append((f'{part} {key}', f'{s["fresh_rate_hz"]} Hz fresh, gap '
                         f'{s["largest_gap_ms"]} ms, jitter p99 {s["jitter_at_listener_p99_ms"]}'
                         f' (listener) / {s["jitter_at_controller_p99_ms"]} ms (controller)',
                         f'non-zero {s["nonzero_fraction"]}'
                         + (f', latency p50/p99 {run["latency_p50_ms"]}/'
                            f'{run["latency_p99_ms"]} ms' if 'latency_p50_ms' in run else '')))
            if 'cpu_share' in run:
                rows.append((f'{part} {key} CPU', ', '.join(
                    f'{n} {v}' for n, v in run['cpu_share'].items()), 'of one core'))
    for key in ('lockstep_rtf', 'fuzz_inputs', 'fuzz_bad_outputs', 'recorder_lost_messages'):
        if key in results:
            rows.append((key, str(results[key]), ''))
    for g in results.get('goals', []):
        verdict = {True: 'met', False: 'NOT MET', None: 'n/a'}[g['met']]
        rows.append((f'goal {g["name"]}', f'{g["measured"]} (goal {g["goal"]})',
                     verdict + (' (derived)' if g['derived'] else '')))
    width = max(len(r[0]) for r in rows) if rows else 0
    for row in rows:
        print(f'{row[0]:<{width}}  {row[1]}  {row[2]}')


PARTS = ('lockstep', 'fuzz', 'latency', 'load', 'jitter', 'cpu', 'recorder')


def main(argv: Optional[List[str]] = None) -> None:
    """Run the parts asked for; write the JSON file and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--parts', default=','.join(PARTS),
                        help=f'comma-separated subset of {",".join(PARTS)}')
    parser.add_argument('--fuzz-inputs', type=int, default=10_000)
    parser.add_argument('--fuzz-seed', type=int, default=0)
    parser.add_argument('--seconds', type=float, default=10.0,
                        help='measuring window of the load and cpu parts [s]')
    parser.add_argument('--jitter-seconds', type=float, default=60.0,
                        help='measuring window of the jitter part [s]')
    parser.add_argument('--samples', type=int, default=800,
                        help='poses per latency measurement')
    parser.add_argument('--obstacles', type=int, default=10_000,
                        help='the large obstacle count')
    parser.add_argument('--republish-hz', type=float, default=10.0,
                        help='obstacle republication rate of the load and jitter parts')
    parser.add_argument('--tuned-controller', action='store_true',
                        help='run benchmarks/tuned_controller.py (an experiment: GC frozen, '
                        '0.5 ms switch interval) instead of the package controller')
    parser.add_argument('--out', type=Path, default=BENCH / 'ros.json')
    args = parser.parse_args(argv)
    CONTROLLER['variant'] = 'tuned' if args.tuned_controller else 'package'
    parts = [p for p in args.parts.split(',') if p]
    unknown = sorted(set(parts) - set(PARTS))
    if unknown:
        parser.error(f'unknown parts {unknown}; choose from {",".join(PARTS)}')
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'   # this process's nodes too
    run: Dict[str, Callable[[], Dict[str, Any]]] = {
        'lockstep': lockstep_rtf,
        'fuzz': lambda: fuzz_controller(args.fuzz_inputs, args.fuzz_seed),
        'latency': lambda: {'latency': latency_part(args.samples, args.obstacles)},
        'load': lambda: {'load': load_part(args.seconds, args.obstacles, args.republish_hz)},
        'jitter': lambda: {'jitter': jitter_part(args.jitter_seconds, args.obstacles,
                                                 args.republish_hz)},
        'cpu': lambda: {'cpu': cpu_part(args.seconds)},
        'recorder': recorder_loss,
    }
    results: Dict[str, Any] = {}
    if {'latency', 'load', 'jitter'} & set(parts):
        results['obstacle_field'] = field_summary(args.obstacles)
    wall: Dict[str, float] = {}
    for part in parts:
        print(f'... {part}', file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        results.update(run[part]())
        wall[part] = round(time.perf_counter() - t0, 1)
    results['controller_variant'] = CONTROLLER['variant']
    results['goals'] = goals_of(results, args.obstacles)
    results['part_wall_s'] = wall
    results['provenance'] = stamp(ROOT)
    print_table(results)
    args.out.write_text(json.dumps(results, indent=2) + '\n')
    print(f'wrote {args.out}', file=sys.stderr)


if __name__ == '__main__':
    main()
