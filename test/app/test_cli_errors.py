"""Every refusal of the CLI is one line on stderr with exit 2; a failed run 1; Ctrl-C 130.

The inputs are those issue 26 lists: broken YAML, wrong top levels, null / lists / .inf
where numbers go, empty files, misspelled sections and keys outside sections, out-of-
range flags, every kind of broken bag, a start inside Delta, a reference faster than the
robot. None may end in a traceback or in a run on the defaults.
"""

from __future__ import annotations

from pathlib import Path

from bag_rig import chunked_bag
from conftest import next_domain_id
import pytest
from rclpy.node import Node
from vfo_avoid_ros.app import experiment_run
from vfo_avoid_ros.app.cli import main
from vfo_avoid_ros.bag.reader import read_messages

CONFIG = Path(__file__).resolve().parents[2] / 'config'

BAD_FILES = {
    'syntax': ('experiment: [\n  bad', 'YAML syntax error at line'),
    'list': ('[1, 2]\n', 'not a list'),
    'string': ('"hello"\n', 'not a str'),
    'empty': ('', 'empty'),
    'comments only': ('# nothing\n', 'empty'),
    'misspelled section': ('vfo_controler:\n  ros__parameters:\n    k1: 2.0\n',
                           "did you mean 'vfo_controller'"),
    'key outside sections': ('durration: 5\n', "did you mean 'duration'"),
    'key outside ros__parameters': ('experiment:\n  duration: 5\n', 'outside ros__param'),
    'null duration': ('experiment:\n  ros__parameters:\n    duration: null\n', 'duration'),
    'list duration': ('experiment:\n  ros__parameters:\n    duration: [1]\n', 'duration'),
    'inf duration': ('experiment:\n  ros__parameters:\n    duration: .inf\n', 'duration'),
    'huge duration': ('experiment:\n  ros__parameters:\n    duration: 1.0e+7\n', '3600'),
    'inf seed': ('mtv3_emulator:\n  ros__parameters:\n    seed: .inf\n', 'seed'),
    'null seed': ('mtv3_emulator:\n  ros__parameters:\n    seed: null\n', 'seed'),
    'list gain': ('vfo_controller:\n  ros__parameters:\n    k1: [1, 2]\n', 'k1'),
    'null gain': ('vfo_controller:\n  ros__parameters:\n    k1: null\n', 'k1'),
    'experiment typo': ('experiment:\n  ros__parameters:\n    durration: 5\n',
                        "did you mean 'duration'"),
}


def _refused(capsys, argv, needle=''):
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count('\n') == 1 and err.startswith('vfo_avoid: error: '), err
    assert 'Traceback' not in err and needle in err, err
    return err


@pytest.mark.parametrize('name', sorted(BAD_FILES))
@pytest.mark.parametrize('verb', ['simulate', 'experiment'])
def test_a_bad_parameter_file_is_one_line_and_exit_2(tmp_path, capsys, name, verb):
    text, needle = BAD_FILES[name]
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    _refused(capsys, [verb, str(path), '--out', str(tmp_path / 'out')], needle)
    assert not (tmp_path / 'out').exists()


def test_a_start_inside_delta_and_a_too_fast_reference_are_refused(tmp_path, capsys):
    base = (CONFIG / 'experiment1.yaml').read_text()
    inside = base.replace('initial_pose: [0.679, -0.551, 2.24]',
                          'initial_pose: [0.48, -0.3, 0.0]')
    fast = base.replace('amplitude: [0.3, 0.8]', 'amplitude: [30.0, 80.0]')
    for text, needle in ((inside, 'start-in-Delta'), (fast, 'reference-speed')):
        assert text != base
        path = tmp_path / 'scene.yaml'
        path.write_text(text)
        for verb in ('simulate', 'experiment'):
            _refused(capsys, [verb, str(path), '--out', str(tmp_path / 'out')], needle)
    assert not (tmp_path / 'out').exists()


@pytest.mark.parametrize('argv', [
    ['replay', 'BAG', '--rate', '1e-300'], ['replay', 'BAG', '--rate', 'nan'],
    ['replay', 'BAG', '--rate', '0'], ['analyse', 'BAG', '--omega-max', '-5'],
    ['analyse', 'BAG', '--omega-max', '0'], ['analyse', 'BAG', '--omega-max', 'nan'],
    ['simulate', 'F', '--out', 'O', '--duration', '1e7'],
    ['simulate', 'F', '--out', 'O', '--duration', '-1'],
    ['campaign', 'F', '--out', 'O', '--scenes', '1000000000'],
    ['campaign', 'F', '--out', 'O', '--workers', '0'], ['no-such-verb'], []])
def test_out_of_range_flags_are_one_line_and_exit_2(capsys, argv):
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('vfo_avoid: error: '), err


def _good_bag(path: Path) -> Path:
    return chunked_bag(path, '/controller_state')


def _broken_bags(root: Path) -> dict:
    good = _good_bag(root / 'good')
    data = (good / 'good_0.mcap').read_bytes()
    bags = {}

    def mcap(name: str, content: bytes) -> None:
        bags[name] = root / f'{name}.mcap'
        bags[name].write_bytes(content)

    mcap('truncated', data[:len(data) // 2])
    flipped = bytearray(data)
    flipped[len(data) // 3] ^= 0xFF
    mcap('flipped', bytes(flipped))
    mcap('empty', b'')
    mcap('text', b'hello, this is text\n' * 10)
    broken = root / 'broken_metadata'
    broken.mkdir()
    (broken / 'metadata.yaml').write_text('rosbag2_bagfile_information: [: :\n')
    bags['broken metadata.yaml'] = broken
    folder = root / 'not_a_bag'
    folder.mkdir()
    (folder / 'notes.txt').write_text('x')
    bags['a folder without a bag'] = folder
    bags['missing'] = root / 'missing'
    bags['wrong message types'] = good   # no pose, no state rows the analysis can use
    return bags


def test_every_broken_bag_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(next_domain_id()))
    for name, bag in _broken_bags(tmp_path).items():
        verbs = [['analyse', str(bag), '--out', str(tmp_path / 'a')],
                 ['compare', str(bag), str(tmp_path / 'good')]]
        if name != 'wrong message types':
            verbs.append(['replay', str(bag)])
        for argv in verbs:
            _refused(capsys, argv)
        assert not (tmp_path / 'a').exists(), name


def test_ctrl_c_during_experiment_is_130_and_the_bag_is_closed(tmp_path, capsys,
                                                               monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(next_domain_id()))
    real = experiment_run.run_lockstep

    def interrupted(config, T, extra_nodes=(), **kwargs):
        def stopper(context, namespace):
            node = Node('ctrl_c', context=context, namespace=namespace,
                        start_parameter_services=False)
            node.create_timer(1.0, lambda: (_ for _ in ()).throw(KeyboardInterrupt()))
            return node
        return real(config, T, extra_nodes=[*extra_nodes, stopper], **kwargs)

    monkeypatch.setattr(experiment_run, 'run_lockstep', interrupted)
    out = tmp_path / 'exp'
    assert main(['experiment', str(CONFIG / 'experiment1.yaml'), '--out', str(out),
                 '--duration', '30']) == 130
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'interrupted' in err and str(out) in err
    assert sum(1 for _ in read_messages(out / 'bag')) > 0   # closed: checksums, footer
    assert (out / 'params.yaml').exists() and not (out / 'summary.json').exists()


def test_limits_on_obstacles_path_poses_and_file_size(tmp_path, capsys):
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path as PathMsg
    import numpy as np
    from std_msgs.msg import Float64MultiArray
    from vfo_avoid_ros.config.params import MAX_OBSTACLES
    from vfo_avoid_ros.config.params_file import MAX_FILE_BYTES
    from vfo_avoid_ros.conversion.messages import (
        InvalidMessageError,
        MAX_PATH_POSES,
        obstacles_from_msg,
        path_from_msg,
    )

    many = np.tile([10.0, 10.0, 0.01, 0.02], MAX_OBSTACLES + 1)
    many[0::4] = np.arange(MAX_OBSTACLES + 1)   # disjoint, far from everything
    with pytest.raises(InvalidMessageError, match='more than'):
        obstacles_from_msg(Float64MultiArray(data=many.tolist()))
    path = PathMsg()
    path.poses = [PoseStamped()] * (MAX_PATH_POSES + 1)
    with pytest.raises(InvalidMessageError, match='more than'):
        path_from_msg(path)
    text = ('scenario:\n  ros__parameters:\n    obstacles: ['
            + ', '.join(f'{v:g}' for v in many) + ']\n')
    crowded = tmp_path / 'crowded.yaml'
    crowded.write_text(text)
    _refused(capsys, ['simulate', str(crowded), '--out', str(tmp_path / 'o')], 'more than')
    big = tmp_path / 'big.yaml'
    big.write_text('# ' + 'x' * MAX_FILE_BYTES + '\n')
    _refused(capsys, ['simulate', str(big), '--out', str(tmp_path / 'o')], 'bytes')


@pytest.mark.parametrize('name', ['list', 'syntax', 'misspelled section', 'null gain'])
def test_rerun_controller_refuses_a_bad_parameter_file(tmp_path, capsys, name):
    path = tmp_path / 'params.yaml'
    path.write_text(BAD_FILES[name][0])
    _refused(capsys, ['replay', str(_good_bag(tmp_path / 'bag')), '--rerun-controller',
                      '--params', str(path)], BAD_FILES[name][1])
