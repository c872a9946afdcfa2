"""BagWriter, readers and recovery: format, round trips, crash safety (no ROS graph)."""

from __future__ import annotations

from pathlib import Path
import shutil

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from mcap.exceptions import EndOfFile
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from nav_msgs.msg import Path as PathMsg
import pytest
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.rosbag2.metadata import parse_qos
from rosbags.serde import SerdeError
from rosbags.typesys import get_typestore, Stores
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.bag.reader import (
    BagError,
    read_messages,
    read_messages_mcap,
    ReadStats,
    to_plain,
)
from vfo_avoid_ros.bag.recover import recover_bag
from vfo_avoid_ros.bag.writer import bag_metadata, BagWriter, BagWriterError, TopicRecord
from visualization_msgs.msg import Marker, MarkerArray
import yaml

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
INF = QosTime(9223372036, 854775807)
LATCHED = Qos(
    QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
    INF, INF, QosLiveliness.AUTOMATIC, INF, False,
)
VOLATILE = LATCHED._replace(depth=100, durability=QosDurability.VOLATILE)


def chunks_of(path: Path) -> list[Chunk]:
    """Return the complete chunk records of an MCAP file, footer or not."""
    chunks = []
    with path.open('rb') as stream:
        try:
            for record in StreamReader(stream, emit_chunks=True).records:
                if isinstance(record, Chunk):
                    chunks.append(record)
        except EndOfFile:
            pass
    return chunks


def sample_messages() -> list[tuple[str, str, object]]:
    """(topic, type, rclpy message) for every message type the package records."""
    pose = PoseStamped()
    pose.header.stamp = Time(sec=12, nanosec=345)
    pose.header.frame_id = 'odom'
    pose.pose.position.x, pose.pose.position.y = 1.25, -0.5
    pose.pose.orientation.z, pose.pose.orientation.w = 0.6, 0.8
    path = PathMsg()
    path.header.frame_id = 'map'
    path.poses = [pose, pose]
    joints = JointState(name=['left', 'right'], position=[0.1, 0.2], velocity=[1.0, -1.0])
    marker = Marker(ns='obstacles', id=3, type=Marker.CYLINDER, text='o')
    marker.scale.x = 0.4
    marker.color.a = 1.0
    return [
        ('/pose', 'geometry_msgs/msg/PoseStamped', pose),
        ('/reference', 'nav_msgs/msg/Path', path),
        ('/obstacles', 'std_msgs/msg/Float64MultiArray', Float64MultiArray(data=[1.0, 2.0, 0.5])),
        ('/wheel_velocities', 'std_msgs/msg/Float64MultiArray', Float64MultiArray(data=[3.0])),
        ('/joint_states', 'sensor_msgs/msg/JointState', joints),
        ('/obstacle_markers', 'visualization_msgs/msg/MarkerArray',
         MarkerArray(markers=[marker])),
        ('/clock', 'rosgraph_msgs/msg/Clock', Clock(clock=Time(sec=7, nanosec=9))),
    ]


def write_samples(path: Path, compression: str = 'none', repeat: int = 3) -> list:
    """Write ``repeat`` rounds of the sample messages; return (topic, time, bytes) written."""
    written = []
    with BagWriter(path, compression=compression) as bag:
        for topic, msgtype, _ in sample_messages():
            qos = [LATCHED] if topic in ('/reference', '/obstacles') else [VOLATILE]
            bag.add_topic(topic, msgtype, offered_qos=qos)
        stamp = 1_000_000_000
        for _ in range(repeat):
            for topic, _, msg in sample_messages():
                data = serialize_message(msg)
                bag.write(topic, data, stamp)
                written.append((topic, stamp, data))
                stamp += 1_000_000
    return written


@pytest.mark.parametrize('compression', ['none', 'zstd'])
def test_both_readers_decode_identical_messages(tmp_path: Path, compression: str) -> None:
    bag = tmp_path / 'bag'
    written = write_samples(bag, compression)
    via_rosbags = list(read_messages(bag))
    via_mcap = list(read_messages_mcap(bag))
    assert len(via_rosbags) == len(via_mcap) == len(written)
    originals = {topic: msg for topic, _, msg in sample_messages()}
    for ours, theirs, (topic, stamp, _) in zip(via_rosbags, via_mcap, written, strict=True):
        assert (ours.topic, ours.log_time) == (theirs.topic, theirs.log_time) == (topic, stamp)
        assert ours.msgtype == theirs.msgtype
        assert to_plain(ours.msg) == to_plain(theirs.msg) == to_plain(originals[topic])


def test_bytes_are_stored_exactly_as_given(tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    written = write_samples(bag, 'zstd')
    with Reader(bag) as reader:
        stored = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
    assert stored == written


def test_metadata_yaml_is_rosbag2_version_9(tmp_path: Path) -> None:
    bag = tmp_path / 'run1'
    written = write_samples(bag)
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['run1_0.mcap']
    assert (bag / 'run1_0.mcap').is_file()
    assert info['message_count'] == len(written)
    assert info['starting_time']['nanoseconds_since_epoch'] == written[0][1]
    assert info['duration']['nanoseconds'] == written[-1][1] - written[0][1]
    assert info['files'][0]['path'] == 'run1_0.mcap'
    assert info['files'][0]['message_count'] == len(written)
    assert info['compression_format'] == info['compression_mode'] == ''
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert set(topics) == {topic for topic, _, _ in sample_messages()}
    for topic, msgtype, _ in sample_messages():
        meta = topics[topic]['topic_metadata']
        assert meta['type'] == msgtype
        assert meta['serialization_format'] == 'cdr'
        assert meta['type_description_hash'] == TYPESTORE.hash_rihs01(msgtype)
        assert topics[topic]['message_count'] == 3
        assert isinstance(meta['offered_qos_profiles'], list)
    assert parse_qos(topics['/obstacles']['topic_metadata']['offered_qos_profiles']) == [LATCHED]
    assert topics['/pose']['topic_metadata']['offered_qos_profiles'][0]['durability'] == (
        'volatile'
    )


def test_rosbags_reader_sees_types_hashes_and_qos(tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    write_samples(bag)
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert conns['/reference'].ext.offered_qos_profiles == [LATCHED]
        assert conns['/pose'].digest == TYPESTORE.hash_rihs01('geometry_msgs/msg/PoseStamped')
        assert reader.message_count == 3 * len(sample_messages())


def test_same_content_as_rosbags_writer(tmp_path: Path) -> None:
    """Schemas, connections and messages match what rosbags' own Writer produces."""
    ours = tmp_path / 'ours'
    written = write_samples(ours, repeat=1)
    theirs = tmp_path / 'theirs'
    writer = Writer(theirs, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conns = {}
    for topic, msgtype, _ in sample_messages():
        qos = [LATCHED] if topic in ('/reference', '/obstacles') else [VOLATILE]
        conns[topic] = writer.add_connection(
            topic, msgtype, typestore=TYPESTORE, offered_qos_profiles=qos
        )
    for topic, stamp, data in written:
        writer.write(conns[topic], stamp, data)
    writer.close()

    def summary(path: Path) -> tuple:
        with Reader(path) as reader:
            topics = sorted(
                (c.topic, c.msgtype, c.digest, c.msgdef, c.ext) for c in reader.connections
            )
            messages = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
            return topics, messages, reader.message_count

    assert summary(ours) == summary(theirs)
    info_ours = yaml.safe_load((ours / 'metadata.yaml').read_text())
    info_theirs = yaml.safe_load((theirs / 'metadata.yaml').read_text())
    keys_ours = set(info_ours['rosbag2_bagfile_information'])
    assert keys_ours == set(info_theirs['rosbag2_bagfile_information'])


@pytest.mark.parametrize('compression', ['none', 'zstd'])
def test_compression_is_per_chunk(tmp_path: Path, compression: str) -> None:
    bag = tmp_path / 'bag'
    write_samples(bag, compression)
    chunks = chunks_of(bag / 'bag_0.mcap')
    assert chunks
    assert {c.compression for c in chunks} == {'' if compression == 'none' else 'zstd'}
    with Reader(bag) as reader:
        assert not reader.compression_mode  # no message compression
        first = next(iter(reader.messages()))[2]
    assert bytes(first[:4]) == b'\x00\x01\x00\x00'  # plain CDR, not zstd frames


def test_empty_float64_array_from_rclpy_is_read(tmp_path: Path) -> None:
    """Read rclpy's empty float64[], padded with 4 extra bytes; rosbags alone rejects that."""
    bag = tmp_path / 'bag'
    raw = serialize_message(Float64MultiArray(data=[]))
    with pytest.raises(SerdeError, match='size mismatch'):
        TYPESTORE.deserialize_cdr(raw, 'std_msgs/msg/Float64MultiArray')
    with BagWriter(bag) as writer:
        writer.add_topic('/controller_state', 'std_msgs/msg/Float64MultiArray')
        writer.write('/controller_state', raw, 5)
        writer.write('/controller_state', serialize_message(Float64MultiArray(data=[4.0])), 6)
    stats = ReadStats()
    ours = list(read_messages(bag, stats=stats))
    theirs = list(read_messages_mcap(bag))
    assert stats == ReadStats(lenient=1, skipped=0)
    assert [to_plain(m.msg)['data'] for m in ours] == [[], [4.0]]
    assert [to_plain(m.msg) for m in ours] == [to_plain(m.msg) for m in theirs]


def test_undecodable_message_is_skipped_and_counted(tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    with BagWriter(bag) as writer:
        writer.add_topic('/pose', 'geometry_msgs/msg/PoseStamped')
        writer.write('/pose', b'\x00\x01\x00\x00\x01', 1)
        writer.write('/pose', serialize_message(PoseStamped()), 2)
    stats = ReadStats()
    assert [m.log_time for m in read_messages(bag, stats=stats)] == [2]
    assert stats.skipped == 1


def test_topic_filter(tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    write_samples(bag)
    assert {m.topic for m in read_messages(bag, topics=['/pose'])} == {'/pose'}
    assert {m.topic for m in read_messages_mcap(bag, topics=['/clock'])} == {'/clock'}
    assert list(read_messages(bag, topics=['/missing'])) == []


def test_metadata_exists_from_open_and_close_is_idempotent(tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    writer = BagWriter(bag).open()
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['message_count'] == 0
    assert info['topics_with_message_count'] == []
    writer.add_topic('/pose', 'geometry_msgs/msg/PoseStamped')
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert [t['topic_metadata']['name'] for t in info['topics_with_message_count']] == ['/pose']
    writer.write('/pose', serialize_message(PoseStamped()), 10)
    writer.close()
    writer.close()
    assert writer.closed
    assert not list(bag.glob('*.tmp'))
    with pytest.raises(BagWriterError):
        writer.write('/pose', b'', 11)
    assert [m.log_time for m in read_messages(bag)] == [10]


def test_exception_inside_with_block_keeps_the_bag(tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    with pytest.raises(KeyboardInterrupt), BagWriter(bag) as writer:
        writer.add_topic('/pose', 'geometry_msgs/msg/PoseStamped')
        writer.write('/pose', serialize_message(PoseStamped()), 10)
        raise KeyboardInterrupt
    assert [m.log_time for m in read_messages(bag)] == [10]


def test_misuse_is_rejected(tmp_path: Path) -> None:
    with pytest.raises(BagWriterError):
        BagWriter(tmp_path / 'a', compression='lz4')
    (tmp_path / 'exists').mkdir()
    with pytest.raises(BagWriterError):
        BagWriter(tmp_path / 'exists').open()
    with BagWriter(tmp_path / 'b') as writer:
        with pytest.raises(BagWriterError):
            writer.add_topic('/x', 'no_pkg/msg/Nothing')
        writer.add_topic('/x', 'std_msgs/msg/Float64MultiArray')
        with pytest.raises(BagWriterError):
            writer.add_topic('/x', 'geometry_msgs/msg/PoseStamped')
        with pytest.raises(BagWriterError):
            writer.write('/not_added', b'', 1)


class FakeClock:
    """A monotonic clock the test advances by hand."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def snapshot_recover(bag: Path, tmp_path: Path, name: str) -> int:
    """Copy the open bag as a crash would leave it, recover it, return the message count."""
    crashed = tmp_path / f'crash_{name}'
    shutil.copytree(bag, crashed)
    return recover_bag(crashed, tmp_path / f'rec_{name}').messages


def test_flush_period_bounds_what_a_crash_loses(tmp_path: Path) -> None:
    clock = FakeClock()
    bag = tmp_path / 'bag'
    writer = BagWriter(bag, flush_period=0.5, monotonic=clock).open()
    writer.add_topic('/pose', 'geometry_msgs/msg/PoseStamped')
    data = serialize_message(PoseStamped())
    writer.write('/pose', data, 1)
    clock.now += 0.2
    writer.write('/pose', data, 2)
    assert not writer.flush_if_due()
    assert snapshot_recover(bag, tmp_path, 'a') == 0  # still in the chunk in memory
    clock.now += 0.3
    writer.write('/pose', data, 3)  # the oldest unflushed message is now 0.5 s old
    assert snapshot_recover(bag, tmp_path, 'b') == 3
    writer.write('/pose', data, 4)
    assert snapshot_recover(bag, tmp_path, 'c') == 3
    clock.now += 0.5
    assert writer.flush_if_due()  # what a timer does at low message rates
    assert snapshot_recover(bag, tmp_path, 'd') == 4
    writer.write('/pose', data, 5)
    writer.flush()
    assert snapshot_recover(bag, tmp_path, 'e') == 5
    writer.close()


def crashed_bag(tmp_path: Path, messages: int = 60, per_chunk: int = 6) -> tuple[Path, list]:
    """Write a bag whose writer flushed every ``per_chunk`` messages and then died."""
    bag = tmp_path / 'crashed'
    writer = BagWriter(bag, compression='zstd').open()
    writer.add_topic('/obstacles', 'std_msgs/msg/Float64MultiArray', offered_qos=[LATCHED])
    writer.add_topic('/pose', 'geometry_msgs/msg/PoseStamped')
    written = []
    for i in range(messages):
        topic = '/pose' if i % 3 else '/obstacles'
        msg = PoseStamped() if i % 3 else Float64MultiArray(data=[float(i)])
        data = serialize_message(msg)
        writer.write(topic, data, 1000 + i)
        written.append((topic, 1000 + i, data))
        if i % per_chunk == per_chunk - 1:
            writer.flush()
    return bag, written  # never closed: no summary, no footer, stale metadata.yaml


def test_recover_bag_of_killed_writer(tmp_path: Path) -> None:
    bag, written = crashed_bag(tmp_path)
    with pytest.raises(BagError, match='vfo_avoid recover'):  # no summary, no footer
        list(read_messages(bag))
    report = recover_bag(bag, tmp_path / 'out')
    assert report.messages == len(written)
    assert report.topics == {'/obstacles': 20, '/pose': 40}
    assert not report.complete
    with Reader(tmp_path / 'out') as reader:
        assert [(c.topic, t, bytes(d)) for c, t, d in reader.messages()] == written
        conns = {c.topic: c for c in reader.connections}
        assert conns['/obstacles'].ext.offered_qos_profiles == [LATCHED]
        assert conns['/pose'].digest == TYPESTORE.hash_rihs01('geometry_msgs/msg/PoseStamped')
    assert to_plain(next(read_messages(tmp_path / 'out')).msg)['data'] == [0.0]


def test_recover_truncated_anywhere_gives_a_prefix(tmp_path: Path) -> None:
    bag, written = crashed_bag(tmp_path)
    data = (bag / 'crashed_0.mcap').read_bytes()
    previous = 0
    for index, cut in enumerate(range(0, len(data) + 1, max(1, len(data) // 40))):
        src = tmp_path / f'cut{index}.mcap'
        src.write_bytes(data[:cut])
        report = recover_bag(src, tmp_path / f'out{index}')
        with Reader(tmp_path / f'out{index}') as reader:
            got = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
        assert got == written[: len(got)]
        assert report.messages == len(got) >= previous
        assert len(got) % 6 == 0  # whole chunks only
        previous = len(got)
    assert previous == len(written)


def test_recover_drops_only_a_corrupt_chunk(tmp_path: Path) -> None:
    bag, written = crashed_bag(tmp_path)
    path = bag / 'crashed_0.mcap'
    chunks = chunks_of(path)
    assert len(chunks) == 10
    data = bytearray(path.read_bytes())
    fourth = data.find(chunks[3].data)
    data[fourth + len(chunks[3].data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    report = recover_bag(bag, tmp_path / 'out')
    assert report.chunks == 9 and report.dropped_chunks == 1
    assert report.messages == 54          # the 6 of the fourth chunk are lost, no more
    with Reader(tmp_path / 'out') as reader:
        got = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
    assert got == written[:18] + written[24:]
    assert '1 corrupt chunk(s) dropped' in report.summary()


def test_recover_complete_bag_is_lossless(tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    written = write_samples(bag, 'zstd')
    report = recover_bag(bag / 'bag_0.mcap', tmp_path / 'out')
    assert report.complete
    assert report.messages == len(written)
    with Reader(tmp_path / 'out') as reader:
        assert [(c.topic, t, bytes(d)) for c, t, d in reader.messages()] == written
    assert {c.compression for c in chunks_of(tmp_path / 'out' / 'out_0.mcap')} == {'zstd'}


def test_bag_metadata_counts_the_topics_and_has_no_span_without_messages():
    record = TopicRecord('/a', 'std_msgs/msg/String', 1, 'RIHS01_x', (), message_count=0)
    info = bag_metadata([record], 0, 5, 9, 'b_0.mcap')['rosbag2_bagfile_information']
    assert info['duration'] == {'nanoseconds': 0}
    assert info['starting_time'] == {'nanoseconds_since_epoch': 0}
    assert info['relative_file_paths'] == ['b_0.mcap']
    assert [t['topic_metadata']['name'] for t in info['topics_with_message_count']] == ['/a']
    info = bag_metadata([record], 3, 5, 9, 'b_0.mcap')['rosbag2_bagfile_information']
    assert info['duration'] == {'nanoseconds': 4} and info['files'][0]['message_count'] == 3
