"""The processes of a ROS benchmark run: node processes, helper processes, their CPU time.

A node under test runs as its own process, started as ``ros2 run`` would start it
(``python -m vfo_avoid_ros.nodes.<node> --ros-args --params-file P -r __ns:=/<unique>``),
on a DDS domain of its own with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST. The helper
processes are the modules of benchmarks.nodes, started the same way
(``python -m benchmarks.nodes.<name>``). ``Processes`` holds the processes of one run:
each is started into the run's folder, they are checked together, and they are stopped
(SIGINT, then SIGKILL) in the reverse order when the run ends.
"""

from __future__ import annotations

import contextlib
import itertools
import os
from pathlib import Path
import signal
import subprocess
import sys
from types import TracebackType
from typing import Any, Dict, Iterator, List, Mapping, Optional, Type

from benchmarks.ros.experiment import CONFIG, NODES
from benchmarks.stamped import ROOT
import numpy as np
from vfo_avoid_ros.config.params_file import section
import yaml

_DOMAINS = itertools.count(1)
_NAMESPACES = itertools.count(1)


def next_domain_id() -> int:
    """Return a DDS domain id of its own for each benchmark run (1..200)."""
    return 1 + (os.getpid() * 7 + next(_DOMAINS)) % 200


def next_namespace(part: str) -> str:
    """Return a namespace no other run (nor another process's) uses."""
    return f'/bench_{part}_{os.getpid()}_{next(_NAMESPACES)}'


#: the Fast DDS variable that the package's launch files set (app.launch_actions)
TRANSPORTS_VARIABLE = 'FASTDDS_BUILTIN_TRANSPORTS'


def middleware_environment(transports: str = '') -> Dict[str, str]:
    """Return os.environ as a run's DDS participants see it.

    ``transports`` '': local discovery only (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, under
    which rmw_fastrtps gives every participant Fast DDS's shared-memory transport and
    loopback UDP); else FASTDDS_BUILTIN_TRANSPORTS=``transports`` (the launch files'
    default, UDPv4) with the default discovery range: the domain id keeps runs apart.
    """
    env = {k: v for k, v in os.environ.items()
           if k not in ('ROS_AUTOMATIC_DISCOVERY_RANGE', TRANSPORTS_VARIABLE)}
    if transports:
        env[TRANSPORTS_VARIABLE] = transports
    else:
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return env


def child_env(domain: int, transports: str = '') -> Dict[str, str]:
    """Return the environment of a child process: its DDS domain and transports."""
    return dict(middleware_environment(transports), ROS_DOMAIN_ID=str(domain),
                PYTHONPATH=str(ROOT))


@contextlib.contextmanager
def own_middleware(transports: str) -> Iterator[None]:
    """Give this process's participants created inside ``with`` the run's transports.

    rclpy reads the discovery range and Fast DDS its transports from the environment when
    a context is initialised; the environment is restored on leaving.
    """
    saved, run = dict(os.environ), middleware_environment(transports)
    os.environ.clear()
    os.environ.update(run)
    try:
        yield
    finally:
        os.environ.clear()
        os.environ.update(saved)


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


class Processes:
    """The processes of one run: started into one folder, checked together, then stopped.

    A context manager: leaving it stops every process still running, the last started
    first, and keeps their exit codes.
    """

    def __init__(self, env: Mapping[str, str], work: Path) -> None:
        self.env = env
        self.work = work
        self.children: Dict[str, Child] = {}

    def start(self, name: str, argv: List[str]) -> Child:
        """Start ``argv`` as the process ``name``, its output into the run's folder."""
        self.children[name] = Child(name, argv, self.env, self.work)
        return self.children[name]

    def __getitem__(self, name: str) -> Child:
        return self.children[name]

    def check(self) -> None:
        """Raise RuntimeError (with its output) if any of the processes has ended."""
        for child in self.children.values():
            child.check()

    def cpu(self) -> Dict[str, Optional[float]]:
        """Return each process's CPU time so far [s] (with its live descendants)."""
        return {name: child.cpu() for name, child in self.children.items()}

    def exit_codes(self) -> Dict[str, Optional[int]]:
        """Return each process's exit code (None while it runs)."""
        return {name: child.exit_code for name, child in self.children.items()}

    @contextlib.contextmanager
    def logs_on_timeout(self) -> Iterator[None]:
        """Add the end of each process's output to a TimeoutError."""
        try:
            yield
        except TimeoutError as err:
            logs = '\n'.join(f'--- {c.name}:\n{c.log_tail()}' for c in self.children.values())
            raise TimeoutError(f'{err}\n{logs}') from err

    def stop(self) -> None:
        """Stop every process, the last started first."""
        for child in reversed(list(self.children.values())):
            child.stop()

    def __enter__(self) -> 'Processes':
        return self

    def __exit__(self, kind: Optional[Type[BaseException]], error: Optional[BaseException],
                 trace: Optional[TracebackType]) -> None:
        self.stop()


def node_argv(node: str, params: Path, namespace: str, *extra: str,
              tuned: bool = False) -> List[str]:
    """Return the command line of a package node, as ``ros2 run`` would start it.

    ``tuned``: the controller is benchmarks.nodes.tuned_controller instead.
    """
    module = ('benchmarks.nodes.tuned_controller' if node == 'controller' and tuned
              else f'vfo_avoid_ros.nodes.{node}')
    return [sys.executable, '-m', module, '--ros-args', '--params-file', str(params), '-r',
            f'__ns:={namespace}', *extra]


def helper_argv(name: str, *args: Any, namespace: Optional[str] = None) -> List[str]:
    """Return the command line of ``benchmarks.nodes.<name>`` with ``args``.

    ``namespace``: the helper is a node, remapped into the run's namespace.
    """
    ros = [] if namespace is None else ['--ros-args', '-r', f'__ns:={namespace}']
    return [sys.executable, '-m', f'benchmarks.nodes.{name}', *map(str, args), *ros]


def load_argv(work: Path, table: np.ndarray, republish_hz: float, vary: bool,
              namespace: str) -> List[str]:
    """Return the load node's command line: ``table`` republished, markers listened to.

    The table goes to ``work``/obstacles.npy, the report will be ``work``/load.json.
    """
    np.save(work / 'obstacles.npy', table)
    return helper_argv('load', '--obstacles', work / 'obstacles.npy', '--rate', republish_hz,
                       '--out', work / 'load.json', *(['--vary'] if vary else []),
                       namespace=namespace)


def lists(vary: bool) -> str:
    """Say what the republished obstacle lists were."""
    return 'a new list each time' if vary else 'the same list each time'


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
