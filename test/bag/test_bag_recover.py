"""recover keeps every intact chunk whatever the damage, says what it dropped, refuses non-bags.

Bags of several chunks are written by BagWriter (closed: with summary and chunk index;
or crashed: without), then damaged: flipped bytes in the first chunk, random flips,
truncation. The expected messages are those of the chunks whose bytes are untouched.
"""

from __future__ import annotations

from pathlib import Path
import random
import struct

from mcap.opcode import Opcode
import pytest
from rosbags.rosbag2 import Reader
from vfo_avoid_ros.app.cli import main
from vfo_avoid_ros.bag.reader import BagError
from vfo_avoid_ros.bag.recover import recover_bag
from vfo_avoid_ros.bag.writer import BagWriter

#: CDR of std_msgs/msg/Float64MultiArray with no layout and data [k] (little endian)
HEAD = bytes([0, 1, 0, 0]) + bytes(8) + bytes([1, 0, 0, 0]) + bytes(4)


def _float_array(k: int) -> bytes:
    return HEAD + struct.pack('<d', float(k))


def write_bag(path: Path, chunks: int = 7, per_chunk: int = 20, close: bool = True,
              compression: str = 'none') -> list[tuple[str, int, bytes]]:
    """Write a bag of ``chunks`` chunks (flushed every ``per_chunk`` messages) on two topics."""
    writer = BagWriter(path, compression=compression).open()
    writer.add_topic('/a', 'std_msgs/msg/Float64MultiArray')
    writer.add_topic('/b', 'std_msgs/msg/Float64MultiArray')
    written = []
    for i in range(chunks * per_chunk):
        topic = '/a' if i % 2 else '/b'
        data = _float_array(i)
        writer.write(topic, data, 10_000 + i)
        written.append((topic, 10_000 + i, data))
        if i % per_chunk == per_chunk - 1:
            writer.flush()
    if close:
        writer.close()
    return written


def chunk_spans(path: Path) -> list[tuple[int, int]]:
    """(start, end) byte offsets of each complete chunk record of an undamaged file."""
    data = path.read_bytes()
    spans, pos = [], 8
    while pos + 9 <= len(data):
        (length,) = struct.unpack_from('<Q', data, pos + 1)
        end = pos + 9 + length
        if end > len(data):
            break
        if data[pos] == Opcode.CHUNK:
            spans.append((pos, end))
        pos = end
    return spans


def recovered(out: Path) -> list[tuple[str, int, bytes]]:
    with Reader(out) as reader:
        return [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]


def intact_messages(written, spans, damaged: set[int], per_chunk: int):
    """Return the written messages of the chunks whose byte ranges hold no damaged offset."""
    keep = []
    for k, (start, end) in enumerate(spans):
        if not any(start <= d < end for d in damaged):
            keep.extend(written[k * per_chunk:(k + 1) * per_chunk])
    return keep


@pytest.mark.parametrize('close', [True, False], ids=['closed', 'crashed'])
def test_flipped_bytes_in_the_first_chunk_lose_that_chunk_only(tmp_path, close):
    bag = tmp_path / 'bag'
    written = write_bag(bag, close=close)
    path = bag / 'bag_0.mcap'
    spans = chunk_spans(path)
    assert len(spans) == 7
    data = bytearray(path.read_bytes())
    start, end = spans[0]
    for offset in (start + 1, start + 30, (start + end) // 2):   # length, header, records
        data[offset] ^= 0x5A
    path.write_bytes(bytes(data))
    report = recover_bag(bag, tmp_path / 'out')
    assert recovered(tmp_path / 'out') == written[20:]
    assert report.messages == 120 and report.chunks == 6
    assert not report.complete and report.dropped


@pytest.mark.parametrize('seed', range(6))
def test_random_flips_keep_every_intact_chunk(tmp_path, seed):
    bag = tmp_path / 'bag'
    written = write_bag(bag, compression='zstd' if seed % 2 else 'none', close=seed < 3)
    path = bag / 'bag_0.mcap'
    spans = chunk_spans(path)
    data = bytearray(path.read_bytes())
    rng = random.Random(seed)
    damaged = {rng.randrange(8, len(data)) for _ in range(3)}
    for offset in damaged:
        data[offset] ^= 1 << rng.randrange(8)
    path.write_bytes(bytes(data))
    recover_bag(bag, tmp_path / 'out')
    got = recovered(tmp_path / 'out')
    expected = intact_messages(written, spans, damaged, 20)
    assert set(expected) <= set(got) <= set(written)


def test_truncation_keeps_every_complete_chunk(tmp_path):
    bag = tmp_path / 'bag'
    written = write_bag(bag)
    data = (bag / 'bag_0.mcap').read_bytes()
    spans = chunk_spans(bag / 'bag_0.mcap')
    for index, cut in enumerate(range(9, len(data), len(data) // 23)):
        src = tmp_path / f'cut{index}.mcap'
        src.write_bytes(data[:cut])
        recover_bag(src, tmp_path / f'out{index}')
        whole = sum(1 for _, end in spans if end <= cut)
        assert recovered(tmp_path / f'out{index}') == written[:20 * whole]


def test_a_path_without_a_bag_is_refused_and_nothing_is_written(tmp_path, capsys):
    (tmp_path / 'folder').mkdir()
    (tmp_path / 'text.mcap').write_text('not a bag\n')
    for given in (tmp_path / 'missing', tmp_path / 'folder', tmp_path / 'text.mcap'):
        with pytest.raises(BagError):
            recover_bag(given, tmp_path / 'never')
        assert main(['recover', str(given), '--out', str(tmp_path / 'out')]) == 2
        err = capsys.readouterr().err
        assert err.count('\n') == 1 and err.startswith('vfo_avoid: error: ')
    assert not (tmp_path / 'out').exists() and not (tmp_path / 'never').exists()


def test_recover_onto_its_input_is_refused_and_the_input_kept(tmp_path, capsys):
    bag = tmp_path / 'bag'
    write_bag(bag, close=False)
    before = (bag / 'bag_0.mcap').read_bytes()
    for out in (bag, bag / 'inner', tmp_path):
        assert main(['recover', str(bag), '--out', str(out), '--overwrite']) == 2
        assert 'overlaps the input' in capsys.readouterr().err
    assert (bag / 'bag_0.mcap').read_bytes() == before


def test_recover_overwrite_replaces_only_on_success(tmp_path, capsys):
    bag = tmp_path / 'bag'
    written = write_bag(bag, close=False)
    out = tmp_path / 'out'
    assert main(['recover', str(bag), '--out', str(out)]) == 0
    assert recovered(out) == written
    assert main(['recover', str(tmp_path / 'missing'), '--out', str(out), '--overwrite']) == 2
    assert recovered(out) == written          # the earlier recovery is still there
    assert main(['recover', str(bag), '--out', str(out)]) == 2     # no --overwrite
    assert main(['recover', str(bag), '--out', str(out), '--overwrite']) == 0
    assert recovered(out) == written
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith('.')] == []
