"""The whole graph as processes: scenario, controller, emulator and recorder on the wall clock.

``graph_run`` starts them from experiment 1's file (and, as asked, the load node and the
tick floor beside them), waits for fresh commands, and measures the commands' stream and
every process's CPU share over a window.
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path
import tempfile
import time
from typing import Any, Callable, Dict

from benchmarks.ros.collector import collector_off
from benchmarks.ros.experiment import (
    GRAPH_WARM_UP,
    obstacle_load,
    RATE,
    READY_TIMEOUT,
    rounded,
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
    Processes,
    scheduling,
)
from benchmarks.ros.streams import fresh, Listener, load_report, stream_stats
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from vfo_avoid_ros.config.nodes import REALTIME_PRIORITY
from vfo_avoid_ros.config.topics import PACKAGE_TOPICS

#: the key under which graph_run hands the fresh commands' source times to the jitter part
RAW_SOURCES = '_sources_s'
#: the same for the ticks of benchmarks.nodes.tick_floor beside the controller
RAW_FLOOR = '_floor_s'


def spin_until(executor: Any, done: Callable[[], bool], timeout: float, what: str,
               check: Callable[[], None] = lambda: None) -> None:
    """Spin ``executor`` until ``done()``; TimeoutError after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while not done():
        check()
        if time.monotonic() > deadline:
            raise TimeoutError(f'{what} did not happen within {timeout:g} s')
        executor.spin_once(timeout_sec=0.01)


def graph_run(count: int, seconds: float, trigger: str = 'timer',
              republish_hz: float = 0.0, keep_sources: bool = False,
              realtime_priority: int = REALTIME_PRIORITY,
              vary: bool = False, tuned: bool = False) -> Dict[str, Any]:
    """Scenario, controller, emulator (system clock) and recorder as processes.

    ``realtime_priority``: the controller's parameter of that name (0: normal scheduling;
    given on the command line only when it is not the default).

    ``keep_sources``: also return the DDS source times of the fresh commands in the window
    (under RAW_SOURCES, for the jitter part to pool), and run benchmarks.nodes.tick_floor
    beside the controller (its ticks in the window under RAW_FLOOR: the floor of the
    jitter).

    With ``republish_hz``, the load node republishes ``count`` obstacles (``vary``: a new
    list each time) and listens to the markers. ``tuned``: benchmarks.nodes.tuned_controller
    runs instead of the package's controller. Once the controller sends fresh commands with
    the table in force: GRAPH_WARM_UP s of warm-up, then ``seconds`` of commands and of
    each process's CPU time.
    """
    domain, namespace = next_domain_id(), next_namespace('graph')
    table = obstacle_load(count)
    with tempfile.TemporaryDirectory() as tmp, contextlib.ExitStack() as stack:
        work = Path(tmp)
        stack.enter_context(collector_off())   # the listener is this process: no pauses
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
        procs = stack.enter_context(Processes(child_env(domain), work))
        procs.start('scenario', node_argv('scenario', params, namespace))
        priority_args = ([] if realtime_priority == REALTIME_PRIORITY
                         else ['-p', f'realtime_priority:={realtime_priority}'])
        procs.start('controller', node_argv('controller', params, namespace, '-p',
                                            f'trigger:={trigger}', *priority_args,
                                            tuned=tuned))
        procs.start('emulator', node_argv('drive_emulator', params, namespace))
        procs.start('recorder', node_argv('recorder', params, namespace))
        if republish_hz:
            procs.start('load', load_argv(work, table, republish_hz, vary, namespace))
        floor_out = work / 'floor.json'
        if keep_sources:
            procs.start('floor', helper_argv('tick_floor', '--rate', RATE, '--priority',
                                             realtime_priority, '--out', floor_out))
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        stack.callback(rclpy.try_shutdown, context=context)
        node = rclpy.create_node('listener', namespace=namespace, context=context,
                                 start_parameter_services=False)
        stack.callback(node.destroy_node)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        listen = Listener(node, namespace)
        t_start = time.perf_counter()
        with procs.logs_on_timeout():
            spin_until(executor, lambda: listen.controls_with(len(table)), READY_TIMEOUT,
                       f'fresh commands with {len(table)} obstacles in force', procs.check)
        setup = time.perf_counter() - t_start
        warm_end = time.perf_counter() + GRAPH_WARM_UP
        spin_until(executor, lambda: time.perf_counter() >= warm_end, GRAPH_WARM_UP + 5,
                   'warm-up')
        cpu0 = procs.cpu()
        t0 = time.perf_counter()
        end = t0 + seconds
        while (wait := end - time.perf_counter()) > 0:
            executor.spin_once(timeout_sec=min(wait, 0.5))
            procs.check()
        t1 = time.perf_counter()
        cpu1 = procs.cpu()
        executor.spin_once(timeout_sec=0.2)
        granted = bool(realtime_priority) and granted_fifo(procs['controller'])
        stack.close()
        commands, unpaired = listen.commands()
        out: Dict[str, Any] = {'obstacles': len(table), 'trigger': trigger,
                               'realtime_priority': realtime_priority,
                               'realtime_granted': granted,
                               'scheduling': scheduling(realtime_priority, granted),
                               'republish_hz': republish_hz, 'setup_s': rounded(setup, 2)}
        out['stream'] = stream_stats(commands, t0, t1)
        out['stream'].update(unpaired)
        if keep_sources:
            out[RAW_SOURCES] = [c.source_ns * 1e-9 for c in commands
                                if t0 <= c.arrival <= t1 and fresh(c)]
            floor = json.loads(floor_out.read_text()) if floor_out.exists() else {}
            out[RAW_FLOOR] = [t for t in floor.get('ticks', []) if t0 <= t <= t1]
            out['floor_granted'] = floor.get('granted')
        out['cpu_share'] = {name: (rounded((cpu1[name] - cpu0[name]) / (t1 - t0), 4)
                                   if cpu0[name] is not None and cpu1[name] is not None
                                   else None) for name in cpu0}
        out['exit_codes'] = procs.exit_codes()
        out['bag_mb'] = rounded(sum(f.stat().st_size for f in bag.rglob('*') if f.is_file())
                                / 1e6, 1) if bag.exists() else None
        if republish_hz:
            out['load'] = load_report(work / 'load.json', t0, t1)
            out['lists'] = lists(vary)
        return out
