"""What every node executable shares: the standard main loop and once-only scene logs."""

from __future__ import annotations

import gc
import os
from pathlib import Path
import signal
import sys
from typing import Any, Callable, Dict, Iterable, List, Optional, Tuple

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from vfo_avoid_ros.control.scene import SceneIssue
from vfo_avoid_ros.nodes.executor import LeanExecutor

#: spin granularity of main(): how soon SIGINT/SIGTERM are noticed [s]
SPIN_PERIOD = 0.1


class StopRequest:
    """Set by SIGINT/SIGTERM.

    A flag, not an exception: an exception raised by a signal handler can land inside an
    rclpy C++ call and surface as an unrelated RuntimeError.
    """

    def __init__(self) -> None:
        self.signal: Optional[int] = None

    def __call__(self, signum: int, _frame: Any) -> None:
        self.signal = signum

    @property
    def requested(self) -> bool:
        """Tell whether SIGINT or SIGTERM came."""
        return self.signal is not None


def stop_on_signals() -> StopRequest:
    """Return a StopRequest that SIGINT and SIGTERM set from now on."""
    stop = StopRequest()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, stop)
    return stop


def realtime_priority(priority: int, thread_id: int = 0) -> Optional[str]:
    """Put a thread under SCHED_FIFO at ``priority`` (0: leave it as it is).

    ``thread_id``: the thread's native id (threading.get_native_id; 0: the calling
    thread). Threads and processes started before keep their scheduling, and so do
    processes forked from the thread later (SCHED_RESET_ON_FORK). Return why it was
    refused (no CAP_SYS_NICE, no rtprio limit, not Linux), or None.
    """
    if priority <= 0:
        return None
    try:
        policy = os.SCHED_FIFO | getattr(os, 'SCHED_RESET_ON_FORK', 0)
        os.sched_setscheduler(thread_id, policy, os.sched_param(priority))
    except (AttributeError, OSError) as err:   # AttributeError: no sched_* on this OS
        return str(err)
    return None


#: name prefix of the middleware's threads (Fast DDS, rmw_fastrtps_cpp: the receive
#: threads dds.udp.* and dds.shm.*, events dds.ev.*, asynchronous writes dds.asyn.*)
MIDDLEWARE_THREAD_PREFIX = 'dds.'
#: name prefix of the threads of Fast DDS's shared-memory transport
SHARED_MEMORY_THREAD_PREFIX = 'dds.shm.'
#: why the shared-memory transport is worth avoiding under realtime_priority (logged)
SHARED_MEMORY_WARNING = (
    "Fast DDS's shared-memory transport is in use: beside busy processes, while other "
    'nodes join the graph, it stopped every publication of a process for about 0.3 s '
    '(docs/robustness.md, "Stalls"); set FASTDDS_BUILTIN_TRANSPORTS=UDPv4, as the '
    "package's launch files do (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST forces shared "
    'memory whatever that says)')


def _thread_names(task_dir: Path) -> Dict[int, str]:
    """Return {native id: name} of the threads under ``task_dir`` ({}: none, not Linux)."""
    names = {}
    try:
        tasks = list(task_dir.iterdir())
    except OSError:
        return {}
    for task in tasks:
        try:
            name = (task / 'comm').read_text().strip()
        except OSError:   # the thread ended meanwhile
            continue
        if task.name.isdigit():
            names[int(task.name)] = name
    return names


def middleware_threads(task_dir: Path = Path('/proc/self/task'),
                       prefix: str = MIDDLEWARE_THREAD_PREFIX) -> List[int]:
    """Return the native ids of this process's middleware threads ([]: none, not Linux).

    They are created with the DDS participant, at normal scheduling whatever the thread
    that creates them runs at (SCHED_RESET_ON_FORK applies to threads too). ``prefix``:
    SHARED_MEMORY_THREAD_PREFIX lists those of the shared-memory transport only.
    """
    return sorted(tid for tid, name in _thread_names(task_dir).items()
                  if name.startswith(prefix))


def raise_middleware_threads(priority: int) -> Tuple[int, Dict[int, str]]:
    """Put the middleware's threads under SCHED_FIFO one level below ``priority``.

    For a thread that runs at ``priority`` and waits for what DDS delivers (the control
    thread, a benchmark's floor or probe). Return how many there are and why any was
    refused ({native id: reason}).
    """
    threads = middleware_threads()
    refused = {tid: why for tid in threads
               if (why := realtime_priority(max(1, priority - 1), tid))}
    return len(threads), refused


def take_realtime_priority(logger: Any, priority: int,
                           gil_threads: Iterable[int] = ()) -> bool:
    """Run the calling thread at ``priority`` (realtime_priority); log the outcome.

    ``gil_threads``: the native ids of the process's other threads that take the
    interpreter lock (the input thread); they run under SCHED_FIFO one level below
    (issue 25: at normal scheduling such a thread, kept off the CPU by other processes
    while it holds the lock, kept the control thread waiting for hundreds of ms). The
    middleware's threads (``middleware_threads``) run one level below too: a pose reaches
    the executor only through a DDS receive thread, and one at normal scheduling waits
    behind every busy process for the CPU while the control thread waits for the pose.
    Return whether the thread now runs under SCHED_FIFO (0: not asked, False).
    """
    if priority == 0:
        return False
    refused = realtime_priority(priority)
    if refused:
        logger.warning(
            f'realtime_priority {priority} refused ({refused}): normal scheduling. Grant '
            'CAP_SYS_NICE or an rtprio limit (limits.conf), or set realtime_priority 0')
        return False
    below = max(1, priority - 1)
    gil_threads = list(gil_threads)
    refusals = {tid: why for tid in gil_threads if (why := realtime_priority(below, tid))}
    dds, refused_dds = raise_middleware_threads(priority)
    for thread_id, why in {**refusals, **refused_dds}.items():
        logger.warning(f'thread {thread_id} stays at normal scheduling ({why})')
    if middleware_threads(prefix=SHARED_MEMORY_THREAD_PREFIX):
        logger.warning(SHARED_MEMORY_WARNING)
    logger.info(f'control steps under SCHED_FIFO, priority {priority}'
                + (', the input thread' if gil_threads else '')
                + f' and {dds} middleware thread(s) at {below}')
    return True


def run_node(factory: Callable[[], Node], args: Optional[List[str]] = None,
             before_spin: Optional[Callable[[Node], None]] = None) -> int:
    """init, spin until SIGINT/SIGTERM, then the node's ``on_exit``, destroy, shutdown.

    rclpy's own signal handlers are disabled so that the context is still valid when
    ``on_exit`` runs (a controller publishes its last zero command there).
    ``before_spin`` is called with the node on the thread that will spin it.
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = stop_on_signals()
    node: Optional[Node] = None
    status = 0
    try:
        node = factory()
        # what start-up allocated never needs collecting again: a full collection over it
        # would hold the GIL for tens of milliseconds in the middle of a control step
        gc.collect()
        gc.freeze()
        if before_spin is not None:
            before_spin(node)
        executor = LeanExecutor()
        executor.add_node(node)
        while rclpy.ok() and not stop.requested:
            executor.spin_once(timeout_sec=SPIN_PERIOD)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as err:  # invalid parameters at start-up (ParameterSet)
        print(f'error: {err}', file=sys.stderr)
        status = 2
    finally:
        if node is not None:
            on_exit = getattr(node, 'on_exit', None)
            if on_exit is not None:
                on_exit()
            node.destroy_node()
        rclpy.try_shutdown()
    return status


class SceneLog:
    """Log each scene issue of control.scene once: errors as errors, the rest as warnings.

    It remembers the SEEN_LIMIT issues logged last: a perception node's lists may word
    new issues for hours.
    """

    SEEN_LIMIT = 1000

    def __init__(self, node: Node) -> None:
        self._logger = node.get_logger()
        self._seen: Dict[str, None] = {}   # insertion-ordered: the oldest go first

    def report(self, issues: Iterable[SceneIssue]) -> List[SceneIssue]:
        """Log the issues not logged before; return them."""
        new = []
        for issue in issues:
            key = str(issue)
            if key in self._seen:
                continue
            self._seen[key] = None
            if len(self._seen) > self.SEEN_LIMIT:
                del self._seen[next(iter(self._seen))]
            new.append(issue)
            # one call site per severity: rclpy refuses a call site whose severity changes
            text = f'scene check {issue.code}: {issue.message}'
            if issue.level == 'error':
                self._logger.error(text)
            else:
                self._logger.warning(text)
        return new
