"""Every `vfo_avoid` verb on a short experiment through the ROS nodes."""

import json
import os
from pathlib import Path
import subprocess
import sys
import threading
import time

from conftest import next_domain_id
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from vfo_avoid_ros.app.cli import main
from vfo_avoid_ros.bag.analysis import load_run
from vfo_avoid_ros.bag.reader import read_messages, read_messages_mcap, to_plain
from vfo_avoid_ros.bag.writer import BagWriter
from vfo_avoid_ros.evaluation.metrics import SUMMARY_KEYS
from vfo_avoid_ros.nodes.replay import play, raw_messages, REPLAY_DEPTH
import yaml

CONFIG = Path(__file__).resolve().parents[2] / 'config'
#: a listener that loses nothing it was sent: every test here counts messages
EVERY_MESSAGE = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                           reliability=ReliabilityPolicy.RELIABLE)
#: wall-clock limit [s] that only a hang reaches
HANG = 120.0


@pytest.fixture(autouse=True)
def own_domain(monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(next_domain_id()))


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    """Experiments 1 and 2, 6 s each, through the nodes in lockstep."""
    root = tmp_path_factory.mktemp('runs')
    out = {}
    for n in (1, 2):
        mp = pytest.MonkeyPatch()
        mp.setenv('ROS_DOMAIN_ID', str(next_domain_id()))
        assert main(['experiment', str(CONFIG / f'experiment{n}.yaml'), '--out',
                     str(root / f'e{n}'), '--duration', '6']) == 0
        mp.undo()
        out[n] = root / f'e{n}'
    return out


def test_experiment_writes_bag_summary_and_figures(runs):
    d = runs[1]
    meta = yaml.safe_load((d / 'bag' / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    topics = {t['topic_metadata']['name'] for t in info['topics_with_message_count']}
    assert {'/pose', '/reference', '/obstacles', '/wheel_velocities', '/controller_state',
            '/joint_states', '/obstacle_markers', '/clock'} <= topics
    summary = json.loads((d / 'summary.json').read_text())
    assert set(SUMMARY_KEYS) <= set(summary)
    assert summary['duration_s'] == pytest.approx(6.0, abs=0.05)
    assert len(list((d / 'figures').glob('*.png'))) == 5
    assert (d / 'params.yaml').exists()


def test_analysis_measures_on_the_recorded_ground_truth(runs, tmp_path):
    """The clearance is the emulator's drive-rate truth; errors use the true pose."""
    bag = runs[1] / 'bag'
    assert main(['analyse', str(bag), '--out', str(tmp_path / 'a')]) == 0
    summary = json.loads((tmp_path / 'a' / 'summary.json').read_text())
    poses, truth, truth_state, obstacles, state = [], {}, None, None, []
    for m in read_messages(bag):
        if m.topic == '/pose':
            poses.append((m.msg.pose.position.x, m.msg.pose.position.y))
        elif m.topic == '/ground_truth':
            s = m.msg.header.stamp
            position = m.msg.pose.pose.position
            truth[s.sec * 10**9 + s.nanosec] = (position.x, position.y)
        elif m.topic == '/ground_truth_state':
            truth_state = dict(zip(m.msg.layout.dim[0].label.split(','), m.msg.data))
        elif m.topic == '/obstacles':
            obstacles = np.asarray(m.msg.data).reshape(-1, 4)
        elif m.topic == '/controller_state':
            labels = m.msg.layout.dim[0].label.split(',')
            state.append(dict(zip(labels, m.msg.data)))
    assert summary['measured_on'] == 'ground truth' and summary['pose_source'] == 'true'
    assert summary['min_clearance_m'] == pytest.approx(truth_state['min_clearance'], abs=1e-12)
    assert summary['collisions'] == int(truth_state['delta_steps']) == 0
    p = np.asarray(poses)
    sampled = np.hypot(p[:, 0] - obstacles[0, 0], p[:, 1] - obstacles[0, 1]) - obstacles[0, 2]
    assert summary['min_clearance_m'] <= sampled.min() + 1e-12   # the truth sees between frames
    last = state[-1]
    x, y = truth[round(last['t'] * 1e9)]
    expect = np.hypot(last['xd_nominal'] - x, last['yd_nominal'] - y)
    assert summary['final_error_m'] == pytest.approx(expect, abs=1e-9)
    assert summary['samples'] == len(state)


def test_readers_agree_on_the_recorded_bag(runs):
    bag = runs[1] / 'bag'
    a = [(m.topic, m.log_time, to_plain(m.msg)) for m in read_messages(bag)]
    b = [(m.topic, m.log_time, to_plain(m.msg)) for m in read_messages_mcap(bag)]
    assert len(a) == len(b) > 0
    key = lambda item: (item[1], item[0])  # noqa: E731
    assert sorted(a, key=key) == sorted(b, key=key)


def test_compare_prints_both_runs(runs, tmp_path, capsys):
    assert main(['compare', str(runs[1] / 'bag'), str(runs[2] / 'bag'), '--out',
                 str(tmp_path / 'c')]) == 0
    text = capsys.readouterr().out
    assert 'e1/bag' in text and 'e2/bag' in text and 'min_clearance_m' in text
    assert {p.name for p in (tmp_path / 'c').glob('*.png')} == {'compare_xy.png',
                                                                'compare_error.png'}


def test_rerun_controller_reproduces_a_lockstep_run_exactly(runs, capsys):
    assert main(['replay', str(runs[1] / 'bag'), '--rerun-controller']) == 0
    out = capsys.readouterr().out
    assert '(0 poses unanswered)' in out
    assert 'recorded wheel_velocities: 0 rad/s' in out


def test_replay_publishes_every_message_with_its_timing(runs, ros_context):
    bag = runs[1] / 'bag'
    recorded = [m.log_time for m in raw_messages(bag) if m.topic == '/pose']
    node = rclpy.create_node('replay_listener', context=ros_context)
    got, sent = [], []

    def on_pose(msg, info):
        got.append(msg)
        sent.append(info.get('source_timestamp'))

    node.create_subscription(PoseStamped, 'pose', on_pose, EVERY_MESSAGE)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.02)

    spinner = threading.Thread(target=spin)
    spinner.start()
    try:
        count = play(bag, rate=4.0, context=ros_context, topics=['pose'],
                     wait_for_subscribers=HANG)
        deadline = time.monotonic() + HANG  # play() returned: everything is delivered
        while len(got) < len(recorded) and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        stop.set()
        spinner.join()
        node.destroy_node()
    assert count == len(recorded) and len(got) == len(recorded)
    # the recorded timing, scaled by the rate: a message may be late (a busy machine),
    # never early. Each one's offset from its due time is the schedule's start plus its own
    # lateness; the start is estimated by the typical offset, not by the first message's
    # (itself late by milliseconds on a loaded machine, which made the later ones look
    # early). A replay that ignored the timing would put messages a second ahead.
    due = (np.asarray(recorded) - recorded[0]) / 4.0
    published = np.asarray(sent, dtype=np.int64) - sent[0]
    offsets = published - due
    assert np.all(offsets >= np.median(offsets) - 20e6), offsets
    assert published[-1] >= 0.9 * due[-1]


#: a listener in its own process: KEEP_ALL, a slow callback, prints what it received
SLOW_LISTENER = """
import json, sys, time
from geometry_msgs.msg import PoseStamped
import rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
n, delay, idle = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
rclpy.init()
node = rclpy.create_node('slow_listener')
got, last = [], [time.monotonic()]
def on_pose(msg):
    got.append(int(msg.pose.position.x))
    last[0] = time.monotonic()
    time.sleep(delay)
node.create_subscription(PoseStamped, 'slow_pose', on_pose, QoSProfile(
    history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE))
while len(got) < n and time.monotonic() < last[0] + idle:  # idle: no progress for so long
    rclpy.spin_once(node, timeout_sec=0.05)
print(json.dumps(got), flush=True)
"""


def test_replay_loses_nothing_to_a_slow_subscriber(ros_context, tmp_path):
    """A listener in another process that takes 2 ms per message gets a 10 kHz burst.

    Its reader fills up and stops acknowledging, so the player has to keep every
    message until it is acknowledged (its history depth) and stay until then (with a
    depth of 10 and no waiting at the end, about a third of these 1000 was lost).
    """
    n = REPLAY_DEPTH
    bag = tmp_path / 'bag'
    with BagWriter(bag) as writer:
        writer.add_topic('/slow_pose', 'geometry_msgs/msg/PoseStamped')
        for k in range(n):
            msg = PoseStamped()
            msg.pose.position.x = float(k)
            writer.write('/slow_pose', serialize_message(msg), 10**9 + k * 100_000)
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_context.get_domain_id()))
    proc = subprocess.Popen([sys.executable, '-c', SLOW_LISTENER, str(n), '0.002', '30'],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        count = play(bag, context=ros_context, wait_for_subscribers=HANG,
                     wait_for_acknowledgements=HANG)
        out, err = proc.communicate(timeout=HANG)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert count == n
    got = json.loads(out.splitlines()[-1])
    assert len(got) == n and got == list(range(n)), err


def test_recover_of_a_complete_bag_keeps_every_message(runs, tmp_path, capsys):
    bag = runs[2] / 'bag'
    assert main(['recover', str(bag), '--out', str(tmp_path / 'r')]) == 0
    before = sum(1 for _ in raw_messages(bag))
    after = sum(1 for _ in raw_messages(tmp_path / 'r'))
    assert before == after > 0
    assert load_run(tmp_path / 'r').trace['t'].size == load_run(bag).trace['t'].size


def test_experiment_in_real_time_records_and_analyses(tmp_path):
    out = tmp_path / 'rt'
    assert main(['experiment', str(CONFIG / 'experiment1.yaml'), '--out', str(out),
                 '--duration', '3', '--real-time']) == 0
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['collisions'] == 0 and summary['samples'] > 0
    assert 'real time' in summary['source']
    run = load_run(out / 'bag')
    # the summary leaves out the steps without a pose (the zero commands sent before the
    # first one) and those without a recorded ground truth near them (on a busy machine
    # the first truth can go out before the recorder has matched its topic)
    covered = np.isfinite(run.trace['x'])
    if run.true_pose is not None:
        covered &= np.isfinite(run.true_pose[:, 1])
    assert 0 < summary['samples'] == int(covered.sum()) <= run.trace['t'].size
    assert np.all(np.abs(run.wheel_commands[:, 1:]) <= 10.0)
