"""Every `vfo_avoid` verb on a short experiment through the ROS nodes."""

import json
from pathlib import Path
import threading
import time

from conftest import next_domain_id
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from vfo_avoid_ros.app.cli import main
from vfo_avoid_ros.bag.analysis import load_run
from vfo_avoid_ros.bag.reader import read_messages, read_messages_mcap, to_plain
from vfo_avoid_ros.evaluation.metrics import SUMMARY_KEYS
from vfo_avoid_ros.nodes import qos
from vfo_avoid_ros.nodes.replay import play, raw_messages
import yaml

CONFIG = Path(__file__).resolve().parents[1] / 'config'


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


def test_analysis_agrees_with_the_bag_messages(runs, tmp_path):
    bag = runs[1] / 'bag'
    assert main(['analyse', str(bag), '--out', str(tmp_path / 'a')]) == 0
    summary = json.loads((tmp_path / 'a' / 'summary.json').read_text())
    poses, obstacles, state = [], None, []
    for m in read_messages(bag):
        if m.topic == '/pose':
            poses.append((m.msg.pose.position.x, m.msg.pose.position.y))
        elif m.topic == '/obstacles':
            obstacles = np.asarray(m.msg.data).reshape(-1, 4)
        elif m.topic == '/controller_state':
            state.append(np.asarray(m.msg.data))
    p = np.asarray(poses)
    clearance = np.hypot(p[:, 0] - obstacles[0, 0], p[:, 1] - obstacles[0, 1]) - obstacles[0, 2]
    # every pose the controller used (all but a last one it had no time to answer)
    assert summary['min_clearance_m'] == pytest.approx(clearance[:len(state)].min(), abs=1e-12)
    assert summary['collisions'] == int(np.sum(clearance[:len(state)] <= 0.0))
    last = state[-1]
    assert summary['final_error_m'] == pytest.approx(np.hypot(last[7], last[8]), abs=1e-12)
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
    expected = sum(1 for m in raw_messages(bag) if m.topic == '/pose')
    node = rclpy.create_node('replay_listener', context=ros_context)
    got = []
    node.create_subscription(PoseStamped, 'pose', got.append, qos.RELIABLE)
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
                     wait_for_subscribers=5.0)
        deadline = time.monotonic() + 3.0
        while len(got) < expected and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        stop.set()
        spinner.join()
        node.destroy_node()
    assert count == expected and len(got) == expected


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
    # the summary leaves out the zero commands sent before the first pose arrived
    assert 0 < summary['samples'] <= run.trace['t'].size
    assert np.isnan(run.trace['x'][:run.trace['t'].size - summary['samples']]).all()
    assert np.all(np.abs(run.wheel_commands[:, 1:]) <= 10.0)
