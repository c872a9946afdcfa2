"""A bag is data: replay and analyse check its checksums, and its type names import nothing.

Choice (issue 26 item 3): a bag with a corrupt chunk is refused as a whole by replay
and analyse (BagError, exit 2, one line naming the file and `vfo_avoid recover`);
nothing of it is published. `vfo_avoid recover` is the tool that keeps its intact part.
"""

from __future__ import annotations

from pathlib import Path
import sys

from bag_rig import chunked_bag, FLOATS
from mcap.writer import Writer
import pytest
from vfo_avoid_ros.app.cli import main
from vfo_avoid_ros.bag.reader import BagError, read_messages
from vfo_avoid_ros.conversion.message_types import message_class, UnknownMessageTypeError
from vfo_avoid_ros.nodes.replay import play, raw_messages


def corrupt_bag(path: Path) -> Path:
    """Write a closed bag of 3 chunks, then flip one byte inside the second's records."""
    chunked_bag(path, '/reference')
    mcap = path / f'{path.name}_0.mcap'
    data = bytearray(mcap.read_bytes())
    second = [i for i in range(len(data)) if data[i:i + len(FLOATS)] == FLOATS][12]
    data[second + 14] ^= 0x40
    mcap.write_bytes(bytes(data))
    return path


def test_replay_and_analyse_refuse_a_corrupt_chunk(tmp_path, ros_context, capsys):
    bag = corrupt_bag(tmp_path / 'bag')
    with pytest.raises(BagError, match='damaged'):
        list(raw_messages(bag))
    with pytest.raises(BagError, match='damaged'):
        list(read_messages(bag))
    with pytest.raises(BagError):
        play(bag, context=ros_context, wait_for_subscribers=0.0)
    for verb in ('replay', 'analyse'):
        assert main([verb, str(bag)]) == 2
        err = capsys.readouterr().err
        assert err.count('\n') == 1 and 'vfo_avoid recover' in err
    assert not (tmp_path / 'bag_analysis').exists()


def crafted_bag(path: Path, schema_name: str) -> Path:
    """Write a valid MCAP file whose only schema names ``schema_name``."""
    with path.open('wb') as stream:
        writer = Writer(stream)
        writer.start(profile='ros2')
        schema = writer.register_schema(schema_name, 'ros2msg', b'float64[] data')
        channel = writer.register_channel('/reference', 'cdr', schema)
        writer.add_message(channel, 1, FLOATS, 1)
        writer.finish()
    return path


@pytest.mark.parametrize('name', ['unittest/__main__/x', 'os/msg/System',
                                  'this_pkg_does_not_exist/msg/X', 'std_msgs/msg/NoSuch'])
def test_a_schema_name_never_imports_a_module(tmp_path, capsys, name):
    bag = crafted_bag(tmp_path / 'crafted.mcap', name)
    before = set(sys.modules)
    with pytest.raises(UnknownMessageTypeError):
        message_class(name)
    assert main(['replay', str(bag)]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'ROS 2' in err
    assert set(sys.modules) - before <= {m for m in sys.modules if m.startswith('rclpy')
                                         or m.startswith('rosgraph') or m.startswith('std_')
                                         or m.startswith('builtin_') or 'msg' in m}
    assert 'unittest.__main__' not in sys.modules


def test_installed_messages_resolve():
    assert message_class('nav_msgs/msg/Path').__name__ == 'Path'
    assert message_class('std_msgs/msg/Float64MultiArray').__name__ == 'Float64MultiArray'
