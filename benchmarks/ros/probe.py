"""The probe: a node in this process that sends poses to one node process and times it.

The probe publishes poses (time.perf_counter at publish and in the receiving callback), a
latched Path and the obstacles; the target is the echo node (benchmarks.nodes.echo, the
floor) or the controller with either trigger. ``probe_run`` measures pose-to-command
latency and the stream of commands, with or without the load node republishing the
obstacles.
"""

from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path
import tempfile
import time
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from benchmarks.ros.collector import collector_off
from benchmarks.ros.experiment import (
    GRAPH_WARM_UP,
    obstacle_load,
    PERIOD,
    probe_pose,
    RATE,
    READY_TIMEOUT,
    REFERENCE,
    rounded,
    WARM_UP,
)
from benchmarks.ros.processes import (
    child_env,
    granted_fifo,
    helper_argv,
    lists,
    load_argv,
    namespaced_params,
    next_domain_id,
    next_namespace,
    node_argv,
    own_middleware,
    Processes,
    scheduling,
)
from benchmarks.ros.streams import latency_stats, Listener, load_report, stream_stats
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as PathMsg
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.config.nodes import REALTIME_PRIORITY
from vfo_avoid_ros.conversion.messages import obstacles_msg, pose_msg, reference_path_msg
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.runtime import raise_middleware_threads, realtime_priority

#: what a run's participants use without ``transports`` (rmw_fastrtps under LOCALHOST)
SHARED_MEMORY_TRANSPORTS = 'shared memory + UDPv4 (LOCALHOST)'
#: the echo node's targets: each pose answered at once, or the newest on a timer at the
#: control rate (the floor of the controller's trigger 'timer')
ECHOES = {'echo': (), 'echo_timer': ('--timer-rate', RATE)}
#: the targets that answer on a timer at the control rate
TIMED = ('timer', 'echo_timer')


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

    def take_realtime_priority(self, priority: int) -> bool:
        """Send and listen under SCHED_FIFO at ``priority``, as a robot's drive loop does.

        ros2_control's controller manager runs its loop under SCHED_FIFO where it may:
        this thread and the DDS threads of this process (one level below) then wait for
        no busy process. ``release_priority`` undoes it for this thread. Return whether
        it was granted (0: not asked, False).
        """
        if priority <= 0 or realtime_priority(priority):
            return False
        raise_middleware_threads(priority)
        return True

    @staticmethod
    def release_priority() -> None:
        """Return this thread to normal scheduling (its DDS threads end with the probe)."""
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))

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


#: the controller's diagnostics a contention run reports (issue 25), as numbers
DIAGNOSED = ('largest_gap_minute_s', 'dropped_poses_minute', 'commands_deferred',
             'reference_in_force_s', 'obstacles_in_force_s')


#: the controller's diagnostics a contention run reports as text: where the time from
#: arrival to in force went (nodes.slow_inputs)
DIAGNOSED_TEXT = ('reference_in_force_stages', 'obstacles_in_force_stages')


def diagnosed(values: Dict[str, str]) -> Dict[str, Any]:
    """Return the DIAGNOSED values of the controller's last diagnostics (None: missing).

    Numbers, then the DIAGNOSED_TEXT as they are.
    """
    out: Dict[str, Any] = {key: float(values[key]) if key in values else None
                           for key in DIAGNOSED}
    out.update((key, values.get(key)) for key in DIAGNOSED_TEXT)
    return out


def target_name(target: str) -> str:
    """Return how a run's ``target`` (ECHOES, or a controller trigger) is called."""
    if target in ECHOES:
        return 'echo node' + (', timer' if target in TIMED else '')
    return f'controller, trigger {target}'


def probe_run(target: str, count: int, period: float, poses: int,
              republish_hz: float = 0.0, vary: bool = False,
              tuned: bool = False, priority: int = REALTIME_PRIORITY,
              contention: bool = False,
              contention_args: Sequence[str] = (),
              probe_priority: int = 0, transports: str = '') -> Dict[str, Any]:
    """Run ``target`` (an echo of ECHOES, or a controller trigger) against the probe.

    The probe publishes a latched Path and, unless ``republish_hz``, the obstacle table
    latched; with ``republish_hz`` the load node republishes it (``vary``: a new list each
    time) and listens to the markers. ``tuned``: benchmarks.nodes.tuned_controller runs
    instead of the package's controller. ``priority``: the target's realtime_priority;
    ``contention``: benchmarks.nodes.contention runs beside it (busy processes, a churn
    of short ones, nodes joining the graph; ``contention_args``: its options, e.g. the
    issue's mixed load of experiment and simulate loops). ``probe_priority``: the probe
    (the pose source and the subscriber) sends and listens under SCHED_FIFO at it, as a
    robot's drive loop would (0: normal scheduling). ``transports``: every participant of
    the run (the target, the probe, the load and contention nodes) on Fast DDS's
    FASTDDS_BUILTIN_TRANSPORTS=``transports`` ('': local discovery, shared memory and
    UDP; processes.middleware_environment).
    Once the target answers (and the controller has the table in force), a warm-up of
    poses (1 s; GRAPH_WARM_UP with the load node, a third process to discover), then
    ``poses`` poses every ``period`` s: the latency of each and the stream of commands
    during them.
    """
    domain, namespace = next_domain_id(), next_namespace(target)
    table = obstacle_load(count)
    echo = target in ECHOES
    with tempfile.TemporaryDirectory() as tmp, contextlib.ExitStack() as stack:
        work = Path(tmp)
        stack.enter_context(collector_off())   # the probe is this process: no pauses
        procs = stack.enter_context(Processes(child_env(domain, transports), work))
        if echo:   # with the scheduling the controller asks for by default
            node = procs.start('echo', helper_argv('echo', '--priority', priority,
                                                   *ECHOES[target], namespace=namespace))
        else:
            params = namespaced_params(work / 'params.yaml', namespace)
            node = procs.start('controller', node_argv(
                'controller', params, namespace, '-p', f'trigger:={target}', '-p',
                f'realtime_priority:={priority}', tuned=tuned))
        if contention:
            procs.start('contention', helper_argv('contention', '--out',
                                                  work / 'contention.json', '--namespace',
                                                  namespace, *contention_args))
        if republish_hz:
            procs.start('load', load_argv(work, table, republish_hz, vary, namespace))
        with own_middleware(transports):
            probe = Probe(domain, namespace)
        stack.callback(probe.close)
        probe_fifo = probe.take_realtime_priority(probe_priority)
        if probe_fifo:
            stack.callback(probe.release_priority)
        listen = probe.listener
        horizon = max(60.0, 2.0 * (WARM_UP + poses * period) + 30.0)
        probe.ref_pub.publish(reference_path_msg(REFERENCE, probe.now_ns(), horizon, 0.02,
                                                 'map'))
        if not republish_hz:
            probe.obs_pub.publish(obstacles_msg(table))

        def ready() -> bool:
            return bool(listen.wheels) if echo else listen.controls_with(len(table))

        t_start = time.perf_counter()
        with procs.logs_on_timeout():
            probe.stream(PERIOD, ready, procs.check, READY_TIMEOUT, f'{target} answering '
                         f'with {len(table)} obstacles in force')
        setup = time.perf_counter() - t_start
        warm_up = GRAPH_WARM_UP if republish_hz else WARM_UP
        warm_end = time.perf_counter() + warm_up
        probe.stream(PERIOD, lambda: time.perf_counter() >= warm_end, procs.check,
                     2 * warm_up + 5, 'the warm-up')
        first = len(probe.sent)
        cpu0, wall0 = node.cpu(), time.perf_counter()
        probe.stream(period, lambda: len(probe.sent) >= first + poses, procs.check,
                     2 * poses * period + 10, f'{poses} poses')
        # the last pose's answer comes while the probe spins, as every other one's: reading
        # the CPU times walks /proc for milliseconds, and an answer that arrived meanwhile
        # would be stamped late (it was the slowest answer of every round)
        probe.spin_for(period)
        cpu1, wall1 = node.cpu(), time.perf_counter()
        t0 = probe.sent[first][1]
        t1 = t0 + poses * period
        probe.spin_for(0.5)
        granted = granted_fifo(node)
        stack.close()   # stops the processes: the load node writes its report
        commands, unpaired = listen.commands(echo)
        window = [(t, x, y) for _k, t, x, y in probe.sent[first:]]
        out: Dict[str, Any] = {'target': target_name(target), 'obstacles': len(table),
                               'setup_s': rounded(setup, 2),
                               'pose_period_ms': rounded(period * 1e3, 4),
                               'realtime_priority': priority, 'realtime_granted': granted,
                               'scheduling': scheduling(priority, granted),
                               'probe_scheduling': scheduling(probe_priority, probe_fifo),
                               'dds_transports': transports or SHARED_MEMORY_TRANSPORTS}
        out.update(latency_stats(window, commands))
        if cpu0 is not None and cpu1 is not None:   # the target's CPU work, load or not
            out['target_cpu_share'] = rounded((cpu1 - cpu0) / (wall1 - wall0), 4)
            out['target_cpu_ms_per_pose'] = rounded((cpu1 - cpu0) / poses * 1e3, 4)
        # the timer steps at the control period, the rest answer each pose
        out['stream'] = stream_stats(commands, t0, t1, PERIOD if target in TIMED else period)
        out['stream'].update(unpaired)
        # the pose source's own pauses (this process, kept off the CPU by the load): a gap
        # in the commands that follows one of these is not the controller's
        sends = np.array([t for _k, t, _x, _y in probe.sent[first:]])
        out['stream']['source_largest_gap_ms'] = (rounded(np.diff(sends).max() * 1e3)
                                                  if sends.size > 1 else None)
        if republish_hz:
            out['load'] = load_report(work / 'load.json', t0, t1)
            out['lists'] = lists(vary)
        if not echo:
            out['diagnostics'] = diagnosed(listen.diagnostics)
        if contention:
            out['contention'] = json.loads((work / 'contention.json').read_text())
        out['exit_codes'] = procs.exit_codes()
        return out
