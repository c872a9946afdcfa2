"""The parts of the ROS benchmark, built from probe and graph runs.

latency, load, contention, jitter and cpu (``*_part``), recorder (``recorder_loss``), lockstep
(``lockstep_rtf``) and fuzz (``fuzz_controller``); the docstring of benchmarks.ros says
what each one measures and how.
"""

from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys
import tempfile
import time
from typing import Any, Dict, List

from benchmarks.ros.experiment import CONFIG, EXPERIMENT, PERIOD, RATE, rounded, SEC
from benchmarks.ros.graph import graph_run, RAW_FLOOR, RAW_SOURCES
from benchmarks.ros.probe import ECHOES, probe_run
from benchmarks.ros.processes import (
    child_env,
    lists,
    next_domain_id,
    next_namespace,
    Processes,
    scheduling,
)
from benchmarks.ros.streams import deviations, pooled, RAW_LATENCIES
from benchmarks.stamped import ROOT
from geometry_msgs.msg import PoseStamped
import numpy as np
import rclpy
from rclpy.context import Context
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.bag.reader import read_messages
from vfo_avoid_ros.config.nodes import REALTIME_PRIORITY
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from vfo_avoid_ros.conversion.messages import pose_msg, state_msg, time_msg, wheels_msg
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.drive_emulator import JOINT_NAMES
from vfo_avoid_ros.nodes.graph import run_lockstep

#: experiment 1's recorded topics, each at the 45 Hz vision rate (recorder part)
RECORDED = ('pose', 'joint_states', 'wheel_velocities', 'controller_state', '/clock')
#: the echo node and the controller take turns this many times (latency_part): a run's
#: median moves by +-0.2 ms with where the scheduler puts its processes, so the pooled
#: medians need many runs of each
LATENCY_ROUNDS = 16
#: the jitter's graph run is repeated and its periods pooled: one 60 s run's p99 moves by
#: several tenths of a millisecond between runs
JITTER_ROUNDS = 3
#: the jitter's second configuration besides the controller's default realtime_priority
NORMAL_SCHEDULING = 0
#: the key suffix of that configuration's jitter run
NORMAL_SUFFIX = '_normal_scheduling'
#: the contention part's second obstacle count, for the controller (issue 25: 100 and
#: 10,000 obstacles republished at 10 Hz)
SMALL_LIST = 100
#: the key suffix of the load and jitter runs whose obstacle lists change at every
#: republication (the load node's --vary)
VARIED_SUFFIX = '_varied'
#: the key suffix of the contention runs beside issue 25's mixed load (a loop of
#: ``vfo_avoid experiment`` on another domain id, a loop of ``vfo_avoid simulate``, nodes
#: joining), under which its 340 ms stalls came back
MIXED_SUFFIX = '_mixed_load'
#: the transport of every participant of a contention run (FASTDDS_BUILTIN_TRANSPORTS):
#: the launch files' default dds_transports (app.launch_actions.TRANSPORTS_ARGUMENT)
UDP_TRANSPORTS = 'UDPv4'
#: the key suffix of the contention runs left on Fast DDS's transports under local
#: discovery (shared memory and loopback UDP), for comparison: beside the mixed load
#: shared memory stopped every publication of a process for about 0.3 s
#: (docs/robustness.md); no goal judges them
SHARED_MEMORY_SUFFIX = '_shared_memory'
#: benchmarks.nodes.contention's options for that load
MIXED_LOAD = ('--busy', '0', '--churn-period', '0', '--experiment-period', '0.1',
              '--simulate-period', '0.1')


# -- (a) the probe: pose-to-command latency and the loop under input load -------------------
def latency_part(samples: int, big: int, rounds: int = LATENCY_ROUNDS,
                 tuned: bool = False) -> Dict[str, Any]:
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
                turns[target].append(probe_run(target, count, period, per_round,
                                               tuned=tuned))
        for target, runs in turns.items():
            out[f'{target}_{count}_obstacles'] = pooled(runs)
        print(f'... latency: timer, {count} obstacles', file=sys.stderr, flush=True)
        timer = probe_run('timer', count, PERIOD * (1.0 + 1.0 / samples), samples,
                          tuned=tuned)
        timer.pop(RAW_LATENCIES)
        out[f'timer_{count}_obstacles'] = timer
    return out


def load_part(seconds: float, big: int, republish_hz: float,
              tuned: bool = False) -> Dict[str, Any]:
    """Run the measured problem per trigger: 45 Hz poses, obstacles at 10 Hz, markers."""
    out: Dict[str, Any] = {}
    for target in ('pose', 'timer'):
        for vary in (False, True):
            print(f'... load: trigger {target}, {lists(vary)}', file=sys.stderr, flush=True)
            run = probe_run(target, big, PERIOD, int(round(seconds * RATE)),
                            republish_hz=republish_hz, vary=vary, tuned=tuned)
            run.pop(RAW_LATENCIES)
            out[f'{target}_{big}_obstacles' + (VARIED_SUFFIX if vary else '')] = run
    return out


def contention_part(seconds: float, big: int, republish_hz: float,
                    tuned: bool = False) -> Dict[str, Any]:
    """Run the load part's problem beside other programs (benchmarks.nodes.contention).

    Two loads at normal priority: busy processes, a churn of short Python processes and
    nodes joining the graph (``load_kind`` 'busy'), or issue 25's mixed load (MIXED_LOAD,
    key suffix MIXED_SUFFIX: loops of ``vfo_avoid experiment`` and ``simulate``, nodes
    joining). Beside each, the echo node answering each pose and answering the newest on
    a timer (the floors of the two triggers under the same contention) and both
    triggers, with the default realtime_priority and under normal scheduling (key suffix
    NORMAL_SUFFIX: what a user without CAP_SYS_NICE or an rtprio limit gets); the
    controller with ``big`` obstacles and, beside the busy processes, SMALL_LIST. Every
    participant of a run is on UDPv4 as the launch files start the nodes (UDP_TRANSPORTS;
    the nodes that join keep Fast DDS's defaults, as from a user's shell), and the probe
    (pose source and subscriber) sends and listens under SCHED_FIFO, as a robot's drive
    loop (ros2_control's controller manager) runs where it may: the gaps are the
    controller's, not the probe's. Then, for comparison and judged by no goal, the
    realtime rows again on Fast DDS's transports under local discovery (key suffix
    SHARED_MEMORY_SUFFIX). Each controller run also reports its diagnostics (the stale
    poses dropped, the largest gap of the minute, the arrival-to-in-force times and
    where they went).
    """
    out: Dict[str, Any] = {}
    configurations = [(priority, scheduled + loaded, load, UDP_TRANSPORTS)
                      for loaded, load in (('', ()), (MIXED_SUFFIX, MIXED_LOAD))
                      for priority, scheduled in ((REALTIME_PRIORITY, ''),
                                                  (NORMAL_SCHEDULING, NORMAL_SUFFIX))]
    configurations += [(REALTIME_PRIORITY, loaded + SHARED_MEMORY_SUFFIX, load, '')
                       for loaded, load in (('', ()), (MIXED_SUFFIX, MIXED_LOAD))]
    for priority, suffix, load, transports in configurations:
        for target in ('echo', 'echo_timer', 'pose', 'timer'):
            small = [] if target in ECHOES or load or not transports else [SMALL_LIST]
            for count in sorted({big, *small}, reverse=True):
                print(f'... contention: {target}, {count} obstacles, '
                      f'{scheduling(priority, True)}' + (', mixed load' if load else '')
                      + f', {transports or "shared memory"}', file=sys.stderr, flush=True)
                run = probe_run(target, count, PERIOD, int(round(seconds * RATE)),
                                republish_hz=republish_hz, tuned=tuned, priority=priority,
                                contention=True, contention_args=load,
                                probe_priority=REALTIME_PRIORITY, transports=transports)
                run['load_kind'] = 'mixed' if load else 'busy'
                run.pop(RAW_LATENCIES)
                out[f'{target}_{count}_obstacles{suffix}'] = run
    return out


# -- (b) the whole graph as processes: jitter and CPU -------------------------------------
def jitter_part(seconds: float, big: int, republish_hz: float,
                rounds: int = JITTER_ROUNDS, tuned: bool = False) -> Dict[str, Any]:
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
                                          vary=vary, tuned=tuned))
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
                    'pooled_jitter_at_controller_p99_ms': rounded(np.percentile(pooled, 99) * 1e3),
                    'pooled_periods': int(pooled.size),
                    'floor_round_p99_ms': [rounded(np.percentile(f, 99) * 1e3) if f.size else None
                                           for f in floors],
                    'floor_pooled_jitter_p99_ms': (rounded(np.percentile(floor, 99) * 1e3)
                                                   if floor.size else None),
                    'floor_periods': int(floor.size)})
        run['realtime_granted'] = all(r['realtime_granted'] for r in done)
        run['scheduling'] = scheduling(priority, run['realtime_granted'])
        out[f'timer_{big}_obstacles{suffix}'] = run
    return out


def cpu_part(seconds: float, tuned: bool = False) -> Dict[str, Any]:
    """CPU share of each node at experiment 1's rates, with its 1 obstacle, per trigger.

    'pose' first: experiment 1 runs the controller's default trigger.
    """
    return {f'{trigger}_1_obstacles': graph_run(1, seconds, trigger, tuned=tuned)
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
        sent = dict.fromkeys(RECORDED, 0)
        with Processes(child_env(domain), Path(tmp)) as procs:
            try:
                recorder = procs.start('recorder', [
                    sys.executable, '-m', 'vfo_avoid_ros.nodes.recorder', '--ros-args', '-r',
                    f'__ns:={namespace}', '-p', f'output:={bag}', '-p',
                    f'topics:=[{",".join(RECORDED)}]'])
                deadline = time.monotonic() + 60.0
                while not all(p.get_subscription_count() for p in pubs.values()):
                    recorder.check()
                    if time.monotonic() > deadline:
                        raise RuntimeError('recorder did not start: ' + recorder.log_tail())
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
                code = recorder.stop(timeout=60.0)   # SIGINT: the recorder closes its bag
            finally:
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
    """Run benchmarks.fuzz (hypothesis, a live controller node) and read its report."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / 'fuzz.json'
        subprocess.run([sys.executable, '-m', 'benchmarks.fuzz', '--inputs', str(n_inputs),
                        '--seed', str(seed), '--out', str(out)],
                       env=child_env(next_domain_id()), check=True, cwd=ROOT)
        return json.loads(out.read_text())
