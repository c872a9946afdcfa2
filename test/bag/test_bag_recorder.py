"""The recorder node: in-process recording, QoS, sim time, discovery, signals and SIGKILL."""

from __future__ import annotations

from collections.abc import Callable, Iterator
import itertools
import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import time

from geometry_msgs.msg import PoseStamped
import pytest
import rclpy
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.rosbag2 import Reader
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, String
from vfo_avoid_ros.bag.reader import read_messages, to_plain
from vfo_avoid_ros.bag.recover import recover_bag
from vfo_avoid_ros.nodes.recorder import Recorder
import yaml

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
ROOT = Path(__file__).resolve().parents[2]
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
FLUSH_PERIOD = 0.5
MARGIN = 0.5
RATE = 50.0
#: wall-clock limit [s] for what a busy machine only delays: only a hang reaches it
HANG = 60.0
#: the numbers publisher keeps every message until the recorder acknowledged it
NUMBERS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


class Graph:
    """Nodes of one test on a private Context and DDS domain, spun by one executor."""

    def __init__(self, domain: int) -> None:
        self.domain = domain
        self.namespace = f'/t{domain}_{os.getpid()}'
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.nodes: list[Node] = []

    def node(self, name: str) -> Node:
        node = rclpy.create_node(name, namespace=self.namespace, context=self.ctx)
        return self._add(node)

    def recorder(self, output: Path, topics: list[str], **params: object) -> Recorder:
        overrides = [Parameter('output', value=str(output)), Parameter('topics', value=topics)]
        overrides += [Parameter(k, value=v) for k, v in params.items()]
        node = Recorder(namespace=self.namespace, context=self.ctx, parameter_overrides=overrides)
        return self._add(node)

    def _add(self, node: Node) -> Node:
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, done: Callable[[], bool], timeout: float = 20.0) -> bool:
        deadline = time.monotonic() + timeout
        while not done():
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.05)
        return True

    def close(self) -> None:
        for node in reversed(self.nodes):
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.ctx)


@pytest.fixture
def domain() -> int:
    return random.Random(time.time_ns() + os.getpid()).randint(100, 200)


@pytest.fixture
def graph(domain: int) -> Iterator[Graph]:
    g = Graph(domain)
    try:
        yield g
    finally:
        g.close()


def count(recorder: Recorder, topic: str) -> int:
    record = recorder.writer.topics.get(topic)
    return 0 if record is None else record.message_count


def topic_metadata(bag: Path) -> dict[str, dict]:
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}


def test_records_latched_and_live_topics(graph: Graph, tmp_path: Path) -> None:
    pub_node = graph.node('pubs')
    latched = pub_node.create_publisher(Float64MultiArray, 'obstacles', LATCHED)
    latched.publish(Float64MultiArray(data=[1.0, 2.0, 0.3]))  # before the recorder exists
    poses = pub_node.create_publisher(PoseStamped, 'pose', 10)
    bag = tmp_path / 'bag'
    before = time.time_ns()
    recorder = graph.recorder(bag, ['obstacles', 'pose'])
    obstacles, pose = f'{graph.namespace}/obstacles', f'{graph.namespace}/pose'
    assert recorder.subscribed_topics == sorted([obstacles, pose])
    assert graph.spin_until(lambda: count(recorder, obstacles) == 1)
    assert graph.spin_until(lambda: poses.get_subscription_count() == 1)
    for i in range(5):
        msg = PoseStamped()
        msg.pose.position.x = float(i)
        poses.publish(msg)
    assert graph.spin_until(lambda: count(recorder, pose) == 5)
    recorder.destroy_node()
    after = time.time_ns()

    messages = list(read_messages(bag))
    assert [m.topic for m in messages].count(obstacles) == 1
    first = next(m for m in messages if m.topic == obstacles)
    assert to_plain(first.msg)['data'] == [1.0, 2.0, 0.3]
    xs = [to_plain(m.msg)['pose']['position']['x'] for m in messages if m.topic == pose]
    assert xs == [0.0, 1.0, 2.0, 3.0, 4.0]
    assert all(before <= m.log_time <= after for m in messages)  # node clock = system time
    meta = topic_metadata(bag)
    assert meta[obstacles]['message_count'] == 1
    assert meta[pose]['message_count'] == 5
    offered = meta[obstacles]['topic_metadata']['offered_qos_profiles']
    assert [(q['reliability'], q['durability']) for q in offered] == [
        ('reliable', 'transient_local')
    ]
    offered = meta[pose]['topic_metadata']['offered_qos_profiles']
    assert [(q['reliability'], q['durability']) for q in offered] == [('reliable', 'volatile')]


def test_subscriptions_follow_publishers_they_cannot_match(graph: Graph,
                                                           tmp_path: Path) -> None:
    """Record publishers that appear after the recorder started, whatever their QoS.

    A best-effort pose (a robot's) and a volatile obstacles publisher (`ros2 topic pub`)
    that appear after the recorder started are recorded too (found in review).
    """
    bag = tmp_path / 'bag'
    recorder = graph.recorder(bag, ['obstacles', 'pose'])
    pub_node = graph.node('late_pubs')
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    poses = pub_node.create_publisher(PoseStamped, 'pose', best_effort)
    volatile = pub_node.create_publisher(Float64MultiArray, 'obstacles', 10)
    assert graph.spin_until(lambda: poses.get_subscription_count() == 1
                            and volatile.get_subscription_count() == 1)
    obstacles, pose = f'{graph.namespace}/obstacles', f'{graph.namespace}/pose'
    for i in range(5):
        poses.publish(PoseStamped())
        volatile.publish(Float64MultiArray(data=[float(i), 0.0, 0.1, 0.3]))
        graph.spin_until(lambda: False, timeout=0.05)
    assert graph.spin_until(lambda: count(recorder, pose) == 5 and count(recorder, obstacles) == 5)


def test_log_time_is_sim_time(graph: Graph, tmp_path: Path) -> None:
    pub_node = graph.node('sim')
    clock = pub_node.create_publisher(Clock, '/clock', 10)
    poses = pub_node.create_publisher(PoseStamped, 'pose', 10)
    bag = tmp_path / 'bag'
    recorder = graph.recorder(bag, ['pose', '/clock'], use_sim_time=True)
    sim_ns = 100_000_000_000 + 25

    def clock_seen() -> bool:
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = 100, 25
        clock.publish(msg)
        return recorder.get_clock().now().nanoseconds == sim_ns

    assert graph.spin_until(clock_seen)
    assert graph.spin_until(lambda: poses.get_subscription_count() == 1)
    poses.publish(PoseStamped())
    pose = f'{graph.namespace}/pose'
    assert graph.spin_until(lambda: count(recorder, pose) == 1)
    recorder.destroy_node()
    stamps = [m.log_time for m in read_messages(bag, topics=[pose])]
    assert stamps == [sim_ns]
    assert '/clock' in topic_metadata(bag)


def test_other_topics_are_discovered_when_they_appear(graph: Graph, tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    recorder = graph.recorder(bag, ['chatter'])
    chatter = f'{graph.namespace}/chatter'
    graph.spin_until(lambda: False, timeout=0.3)
    assert recorder.subscribed_topics == []  # unknown type: waits for the graph
    pub = graph.node('talker').create_publisher(String, 'chatter', 10)
    assert graph.spin_until(lambda: recorder.subscribed_topics == [chatter])
    assert graph.spin_until(lambda: pub.get_subscription_count() == 1)
    for word in ('a', 'b', 'c'):
        pub.publish(String(data=word))
    assert graph.spin_until(lambda: count(recorder, chatter) == 3)
    recorder.destroy_node()
    messages = list(read_messages(bag))
    assert [(m.msgtype, m.msg.data) for m in messages] == [
        ('std_msgs/msg/String', w) for w in 'abc'
    ]


# -- the recorder as its own process ---------------------------------------------------------
def start_recorder(bag: Path, topic: str, domain: int, log: Path) -> subprocess.Popen:
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
        PYTHONPATH=str(ROOT),
    )
    cmd = [
        sys.executable, '-m', 'vfo_avoid_ros.nodes.recorder', '--ros-args',
        '-p', f'output:={bag}', '-p', f'topics:=[{topic}]',
        '-p', f'flush_period:={FLUSH_PERIOD}',
    ]
    with log.open('w') as out:
        return subprocess.Popen(cmd, env=env, stdout=out, stderr=subprocess.STDOUT)


class Publisher:
    """Publishes numbered Float64MultiArray messages at RATE from the test process."""

    def __init__(self, domain: int, topic: str) -> None:
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node('numbers', context=self.ctx)
        self.pub = self.node.create_publisher(Float64MultiArray, topic, NUMBERS)
        self.sent: list[float] = []  # monotonic send time by sequence number

    def wait_for_recorder(self, proc: subprocess.Popen, log: Path) -> None:
        deadline = time.monotonic() + HANG
        while self.pub.get_subscription_count() == 0:
            assert proc.poll() is None, log.read_text()
            assert time.monotonic() < deadline, log.read_text()
            time.sleep(0.05)
        time.sleep(0.5)  # let the reliable match settle in both directions

    def publish_for(self, seconds: float) -> None:
        start = time.monotonic()
        while time.monotonic() - start < seconds:
            self.pub.publish(Float64MultiArray(data=[float(len(self.sent))]))
            self.sent.append(time.monotonic())
            time.sleep(max(0.0, start + len(self.sent) / RATE - time.monotonic()))

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def sequence_numbers(bag: Path) -> list[int]:
    return [int(m.msg.data[0]) for m in read_messages(bag)]


def wait_until_on_disk(bag: Path, n: int, probes: Path, log: Path) -> None:
    """Wait until the running recorder has flushed ``n`` messages into its MCAP file."""
    deadline = time.monotonic() + HANG
    for k in itertools.count():
        if recover_bag(bag, probes / f'probe{k}').messages >= n:
            return
        assert time.monotonic() < deadline, log.read_text()
        time.sleep(0.1)


def test_sigkill_then_recover_loses_only_the_last_flush_period(
    domain: int, tmp_path: Path
) -> None:
    topic = f'/numbers_{domain}_{os.getpid()}'
    bag, log = tmp_path / 'killed', tmp_path / 'recorder.log'
    proc = start_recorder(bag, topic, domain, log)
    publisher = Publisher(domain, topic)
    try:
        publisher.wait_for_recorder(proc, log)
        publisher.publish_for(3.3)  # not a multiple of flush_period: a real unflushed tail
        killed_at = time.monotonic()
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
        publisher.close()
    report = recover_bag(bag, tmp_path / 'recovered')
    got = sequence_numbers(tmp_path / 'recovered')
    old = [i for i, sent in enumerate(publisher.sent) if sent < killed_at - FLUSH_PERIOD - MARGIN]
    print(
        f'\nSIGKILL: published {len(publisher.sent)}, recovered {len(got)} '
        f'({report.chunks} chunks), older than {FLUSH_PERIOD + MARGIN} s: {len(old)}, '
        f'lost {len(publisher.sent) - len(got)} = last '
        f'{killed_at - publisher.sent[len(got)] if len(got) < len(publisher.sent) else 0:.2f} s'
    )
    assert proc.returncode == -signal.SIGKILL
    assert not report.complete
    assert got == list(range(len(got)))  # no gaps, no duplicates, in order
    assert len(got) >= len(old) > 0  # everything older than flush_period + margin survived


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_sigint_and_sigterm_leave_a_complete_bag(
    domain: int, tmp_path: Path, signum: signal.Signals
) -> None:
    topic = f'/numbers_{domain}_{os.getpid()}'
    bag, log = tmp_path / 'stopped', tmp_path / 'recorder.log'
    proc = start_recorder(bag, topic, domain, log)
    publisher = Publisher(domain, topic)
    try:
        publisher.wait_for_recorder(proc, log)
        publisher.publish_for(1.0)
        # the signal comes once the recorder has every message (not after a fixed time
        # that a busy machine can exceed): acknowledged, then written and flushed
        assert publisher.pub.wait_for_all_acked(Duration(seconds=HANG))
        wait_until_on_disk(bag, len(publisher.sent), tmp_path / 'probes', log)
        proc.send_signal(signum)
        assert proc.wait(timeout=30) == 0, log.read_text()
    finally:
        if proc.poll() is None:
            proc.kill()
        publisher.close()
    sent = len(publisher.sent)
    with Reader(bag) as reader:  # a summary and footer exist: no recovery needed
        assert reader.message_count == sent
    assert sequence_numbers(bag) == list(range(sent))
    assert topic_metadata(bag)[topic]['message_count'] == sent


def test_a_recorder_that_lags_by_seconds_loses_nothing(graph: Graph, tmp_path: Path) -> None:
    """Block the bag writer for 2 s while 400 messages are published: all are recorded.

    The publisher has the package's reliable profile (depth 100); a depth-100 recorder
    subscription kept the first and the last 100 only.
    """
    import threading

    from vfo_avoid_ros.nodes import qos

    sent = 400
    pub_node = graph.node('lagged_pub')
    numbers = pub_node.create_publisher(Float64MultiArray, 'wheel_velocities', qos.RELIABLE)
    bag = tmp_path / 'bag'
    recorder = graph.recorder(bag, ['wheel_velocities'])
    topic = f'{graph.namespace}/wheel_velocities'
    assert graph.spin_until(lambda: numbers.get_subscription_count() == 1, HANG)
    write = recorder.writer.write
    blocked = threading.Event()

    def slow_write(*args: object, **kwargs: object) -> None:
        if not blocked.is_set():
            blocked.set()
            time.sleep(2.0)   # a disk or a machine that stalls the recorder for 2 s
        write(*args, **kwargs)

    recorder.writer.write = slow_write
    done = threading.Event()
    spinner = threading.Thread(target=lambda: (graph.spin_until(
        lambda: count(recorder, topic) >= sent, HANG), done.set()))
    spinner.start()
    try:
        numbers.publish(Float64MultiArray(data=[0.0]))
        assert blocked.wait(HANG)
        for i in range(1, sent):   # all of them while the recorder is stuck
            numbers.publish(Float64MultiArray(data=[float(i)]))
    finally:
        spinner.join(HANG + 5.0)
    assert done.is_set()
    recorder.destroy_node()
    values = [to_plain(m.msg)['data'][0] for m in read_messages(bag)]
    assert values == [float(i) for i in range(sent)]


def test_a_shutdown_racing_a_callback_ends_the_spin_and_an_error_before_it_does_not(
        graph: Graph, tmp_path: Path) -> None:
    """The launch test once saw "context is invalid" from the discovery timer at SIGINT."""
    from vfo_avoid_ros.nodes.recorder import spin_until_shutdown

    recorder = graph.recorder(tmp_path / 'bag', ['x'])

    def shutdown_then_ask() -> None:
        rclpy.shutdown(context=graph.ctx)   # as rclpy's SIGINT handler does
        recorder.get_publishers_info_by_topic('/x')   # raises: the context is invalid

    recorder.create_timer(0.01, shutdown_then_ask)
    spin_until_shutdown(recorder, graph.executor)   # returns: the error is the shutdown
    recorder.close()
    assert recorder.writer.closed
    assert list(read_messages(tmp_path / 'bag')) == []


def test_an_error_while_the_context_is_ok_is_raised(graph: Graph, tmp_path: Path) -> None:
    from vfo_avoid_ros.nodes.recorder import spin_until_shutdown

    recorder = graph.recorder(tmp_path / 'bag', ['x'])

    def broken() -> None:
        raise RuntimeError('a bug')

    recorder.create_timer(0.01, broken)
    with pytest.raises(RuntimeError, match='a bug'):
        spin_until_shutdown(recorder, graph.executor)
