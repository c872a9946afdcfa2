"""Benchmarks of the ROS 2 nodes: load, latency, recording, lockstep speed, fuzzing.

realtime_rate(count)       controller (timer trigger, 45 Hz, wall clock) with ``count``
                           obstacles (plant.random_scenes.obstacle_field: packed round the
                           path, A1 and A3 kept), fed by the emulator on the system
                           clock: wheel_velocities rate over 10 s and the percentiles of
                           the inter-arrival time.
pose_to_command_latency()  a controller process (trigger 'pose'): time from publishing a
                           pose to receiving its command, 540 poses at 45 Hz.
recorder_loss()            a recorder process receiving 5x experiment 1's message rate
                           (pose, joint_states, wheel_velocities, controller_state and
                           /clock at 225 Hz each, 1125 msg/s) for 10 s, then SIGINT:
                           messages sent minus messages in the bag.
lockstep_rtf()             30 s of experiment 1 / wall time of run_lockstep (no recorder).
fuzz_controller(n, seed)   test/fuzz_engine.fuzz: inputs tried and bad outputs.

Run: python benchmarks/ros.py (prints a JSON dict); benchmarks/run.py runs them all.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time
from typing import Any, Callable, Dict, List, Optional

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as PathMsg
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.bag.reader import read_messages
from vfo_avoid_ros.control.references import make_reference
from vfo_avoid_ros.control.state_row import STATE_FIELDS
from vfo_avoid_ros.conversion.messages import (
    obstacles_msg,
    pose_msg,
    reference_path_msg,
    state_msg,
    time_msg,
    wheels_msg,
)
from vfo_avoid_ros.conversion.params_file import load_experiment
from vfo_avoid_ros.evaluation.provenance import stamp
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.drive_emulator import JOINT_NAMES
from vfo_avoid_ros.nodes.graph import run_lockstep
from vfo_avoid_ros.plant.experiment import obstacle_table
from vfo_avoid_ros.plant.random_scenes import obstacle_field

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config' / 'experiment1.yaml'
EXPERIMENT = load_experiment(CONFIG)
REFERENCE = make_reference(EXPERIMENT.scenario)
SEC = 1_000_000_000
#: wall-clock seconds discarded at the start of a real-time run
WARM_UP = 1.0
#: experiment 1's recorded topics, each at the 45 Hz vision rate
RECORDED = ('pose', 'joint_states', 'wheel_velocities', 'controller_state', '/clock')


def next_domain_id() -> int:
    """Return a DDS domain id of its own for each benchmark run (1..200)."""
    global _DOMAINS
    _DOMAINS += 1
    return 1 + (os.getpid() * 7 + _DOMAINS) % 200


_DOMAINS = 0


def obstacle_load(count: int) -> np.ndarray:
    """Experiment 1's obstacle and count - 1 small ones packed round its path."""
    first = obstacle_table(EXPERIMENT.scenario)[:1]
    if count <= 1:
        return first
    return obstacle_field(REFERENCE, count - 1, 60.0, keep=first,
                          start=EXPERIMENT.drive.initial_pose)


def _child_env(domain: int) -> Dict[str, str]:
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONPATH=str(ROOT),
                ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')


def _percentiles(values_s: List[float], prefix: str) -> Dict[str, float]:
    ms = np.asarray(values_s) * 1e3
    return {f'{prefix}_p50_ms': round(float(np.percentile(ms, 50)), 3),
            f'{prefix}_p99_ms': round(float(np.percentile(ms, 99)), 3),
            f'{prefix}_max_ms': round(float(ms.max()), 3)}


def _spin_until(node: Node, executor: Any, done: Callable[[], bool], timeout: float,
                what: str) -> None:
    deadline = time.monotonic() + timeout
    while not done():
        if time.monotonic() > deadline:
            raise TimeoutError(f'{what} did not happen within {timeout:g} s')
        executor.spin_once(timeout_sec=0.01)


# -- (a) the real-time loop under load ------------------------------------------------------
class Arrivals(Node):
    """Wall-clock arrival times of wheel_velocities."""

    def __init__(self, context: Context, namespace: str) -> None:
        super().__init__('arrivals', context=context, namespace=namespace,
                         start_parameter_services=False)
        self.times: List[float] = []
        self.create_subscription(Float64MultiArray, 'wheel_velocities',
                                 lambda _m: self.times.append(time.monotonic()), qos.RELIABLE)


def realtime_rate(count: int, seconds: float = 10.0) -> Dict[str, Any]:
    """wheel_velocities rate [Hz] and inter-arrival percentiles with ``count`` obstacles."""
    nodes: List[Arrivals] = []

    def factory(context: Context, namespace: str) -> Arrivals:
        nodes.append(Arrivals(context, namespace))
        return nodes[-1]

    table = obstacle_load(count)
    t0 = time.monotonic()
    result = run_lockstep(CONFIG, WARM_UP + seconds, real_time=True, extra_nodes=[factory],
                          domain_id=next_domain_id(), timeout=120.0,
                          overrides={'scenario': {'obstacles': table.ravel().tolist()}})
    arrivals = np.array(nodes[0].times)
    start = t0 + result.setup_time + WARM_UP
    window = arrivals[(arrivals > start) & (arrivals <= start + seconds)]
    out = {'obstacles': count, 'rate_hz': round(len(window) / seconds, 3),
           'setup_s': round(result.setup_time, 2)}
    out.update(_percentiles(np.diff(window).tolist(), 'period'))
    return out


# -- (b) pose-to-command latency ------------------------------------------------------------
def pose_to_command_latency(samples: int = 540, rate: float = 45.0) -> Dict[str, Any]:
    """Publish a pose, wait for its command: percentiles over ``samples`` poses [ms]."""
    domain = next_domain_id()
    namespace = f'/latency{os.getpid()}'
    proc = subprocess.Popen(
        [sys.executable, '-m', 'vfo_avoid_ros.nodes.controller', '--ros-args', '--params-file',
         str(CONFIG), '-r', f'__ns:={namespace}', '-p', 'trigger:=pose'],
        env=_child_env(domain), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node('latency_probe', namespace=namespace, context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    answers: List[tuple] = []
    node.create_subscription(Float64MultiArray, 'wheel_velocities',
                             lambda m: answers.append((time.perf_counter(), tuple(m.data))),
                             qos.RELIABLE)
    pose_pub = node.create_publisher(PoseStamped, 'pose', qos.RELIABLE)
    ref_pub = node.create_publisher(PathMsg, 'reference', qos.LATCHED)
    obs_pub = node.create_publisher(Float64MultiArray, 'obstacles', qos.LATCHED)
    now = node.get_clock().now
    try:
        ref_pub.publish(reference_path_msg(REFERENCE, now().nanoseconds, 60.0, 0.02, 'map'))
        obs_pub.publish(obstacles_msg(np.asarray(EXPERIMENT.scenario.obstacles)))

        def send(k: int) -> float:
            a = 2.24 + 0.02 * k  # around obstacle 1, in and out of its Gamma
            pose = pose_msg(now().nanoseconds, 0.48 + 0.28 * math.cos(0.05 * k),
                            -0.3 + 0.28 * math.sin(0.05 * k), a, 'map')
            n = len(answers)
            sent = time.perf_counter()
            pose_pub.publish(pose)
            _spin_until(node, executor, lambda: len(answers) > n, 5.0, 'a command')
            return answers[-1][0] - sent

        def controlling() -> bool:  # the process is up and has the reference and obstacles
            if pose_pub.get_subscription_count() == 0:
                return False
            n = len(answers)
            pose_pub.publish(pose_msg(now().nanoseconds, 0.0, 0.1, 0.0, 'map'))
            deadline = time.monotonic() + 0.2
            while len(answers) == n and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.01)
            return len(answers) > n and answers[-1][1] != (0.0, 0.0)

        _spin_until(node, executor, controlling, 60.0, 'the controller process answering')
        latencies = []
        start = time.perf_counter()
        for k in range(samples):
            latencies.append(send(k))
            time.sleep(max(0.0, start + (k + 1) / rate - time.perf_counter()))
        out = {'samples': samples}
        out.update(_percentiles(latencies, 'pose_to_command'))
        return out
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
        node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=context)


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
    domain = next_domain_id()
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node('load', context=context)
    types = {'pose': PoseStamped, 'joint_states': JointState,
             'wheel_velocities': Float64MultiArray, 'controller_state': Float64MultiArray,
             '/clock': Clock}
    pubs = {topic: node.create_publisher(types[topic], topic,
                                         qos.CLOCK if topic == '/clock' else qos.RELIABLE)
            for topic in RECORDED}
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'bag'
        log = Path(tmp) / 'recorder.log'
        with log.open('w') as out:
            proc = subprocess.Popen(
                [sys.executable, '-m', 'vfo_avoid_ros.nodes.recorder', '--ros-args', '-p',
                 f'output:={bag}', '-p', f'topics:=[{",".join(RECORDED)}]'],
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
        for m in read_messages(bag):
            recorded[m.topic.lstrip('/') if m.topic != '/clock' else m.topic] += 1
    lost = {topic: sent[topic] - recorded[topic] for topic in RECORDED}
    return {'recorder_rate_msg_s': round(sum(sent.values()) / wall, 1),
            'recorder_sent': sum(sent.values()), 'recorder_recorded': sum(recorded.values()),
            'recorder_lost_messages': sum(lost.values()), 'recorder_lost_by_topic': lost,
            'recorder_exit_code': code}


# -- (d) lockstep speed; fuzzing -------------------------------------------------------------
def lockstep_rtf(duration: float = 30.0) -> Dict[str, Any]:
    """Time run_lockstep: simulated seconds per wall-clock second (experiment 1, no recorder)."""
    result = run_lockstep(CONFIG, duration, domain_id=next_domain_id())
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


def realtime_part(seconds: float) -> Dict[str, Any]:
    """Run realtime_rate with 1,000 and 10,000 obstacles."""
    out: Dict[str, Any] = {}
    for count in (1000, 10000):
        r = realtime_rate(count, seconds)
        out[f'rate_hz_{count}_obstacles'] = r['rate_hz']
        out[f'realtime_period_p99_ms_{count}_obstacles'] = r['period_p99_ms']
        out[f'realtime_{count}_obstacles'] = r
    return out


PARTS = ('lockstep', 'fuzz', 'latency', 'recorder', 'realtime')


def main(argv: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--parts', default=','.join(PARTS),
                        help=f'comma-separated subset of {",".join(PARTS)}')
    parser.add_argument('--fuzz-inputs', type=int, default=10_000)
    parser.add_argument('--fuzz-seed', type=int, default=0)
    parser.add_argument('--seconds', type=float, default=10.0,
                        help='measuring window of the real-time runs [s]')
    parser.add_argument('--out', type=Path, default=ROOT / 'benchmarks' / 'ros.json')
    args = parser.parse_args(argv)
    run = {'lockstep': lockstep_rtf,
           'fuzz': lambda: fuzz_controller(args.fuzz_inputs, args.fuzz_seed),
           'latency': pose_to_command_latency, 'recorder': recorder_loss,
           'realtime': lambda: realtime_part(args.seconds)}
    results: Dict[str, Any] = {}
    for part in args.parts.split(','):
        print(f'... {part}', file=sys.stderr, flush=True)
        results.update(run[part]())
    results['provenance'] = stamp(ROOT)
    print(json.dumps(results, indent=2))
    args.out.write_text(json.dumps(results, indent=2) + '\n')


if __name__ == '__main__':
    main()
