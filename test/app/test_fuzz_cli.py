"""A property-based fuzzer of the CLI and the bag tools: no traceback, no lost input, ever.

Random YAML documents (sections and keys near the real ones, values of every YAML type)
go to ``simulate`` over an earlier run; random byte damage (flips, truncation) goes to
``recover``, ``analyse`` and the replay reader. Properties: the exit status is 0 or 2
(never 1: an unforeseen exception), a refusal is one line, the input files are left
byte for byte, an earlier output survives every refusal, and recover keeps every chunk
the damage did not touch. Bounded examples, no deadline: well under a minute.
"""

from __future__ import annotations

from contextlib import redirect_stderr, redirect_stdout
import io
from pathlib import Path
import shutil
import struct
import tempfile

from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
from mcap.opcode import Opcode
import pytest
from rosbags.rosbag2 import Reader
from vfo_avoid_ros.app.cli import main
from vfo_avoid_ros.bag.reader import BagError
from vfo_avoid_ros.bag.recover import recover_bag
from vfo_avoid_ros.bag.writer import BagWriter
from vfo_avoid_ros.nodes.replay import raw_messages
import yaml

CONFIG = Path(__file__).resolve().parents[2] / 'config'
FUZZ = settings(max_examples=40, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow,
                                       HealthCheck.function_scoped_fixture])

NAMES = ['experiment', 'vfo_controller', 'vfo_controler', 'mtv3_emulator', 'scenario',
         'recorder', 'law', '/**', '/**/scenario', 'robot1', 'ros__parameters', 'duration',
         'durration', 'k1', 'kp', 'seed', 'obstacles', 'initial_pose', 'trajectory',
         'omega_wheel_max', 'description', 'frequency', 'amplitude']
scalars = st.one_of(st.none(), st.booleans(), st.integers(-2**70, 2**70),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
                    st.sampled_from(['.inf', 'nan', '1e309', 'lissajous', 'jump']))
keys = st.one_of(st.sampled_from(NAMES), st.text(max_size=8))
documents = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(keys, inner, max_size=5)), max_leaves=12)
#: documents shaped like parameter files: sections of ros__parameters of random values
param_files = st.dictionaries(
    st.sampled_from(NAMES[:9]),
    st.fixed_dictionaries({'ros__parameters': st.dictionaries(keys, documents, max_size=4)}),
    max_size=3)


def run(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with redirect_stderr(err), redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as stop:   # argparse
            code = int(stop.code)
    return code, err.getvalue()


@pytest.fixture(scope='module')
def earlier_run(tmp_path_factory):
    """Make an earlier simulate output that no refused input may touch."""
    out = tmp_path_factory.mktemp('fuzz') / 'sim'
    code, err = run(['simulate', str(CONFIG / 'experiment1.yaml'), '--out', str(out),
                     '--duration', '0.2'])
    assert code == 0, err
    return out, (out / 'summary.json').read_bytes()


@FUZZ
@given(doc=st.one_of(documents, param_files))
def test_random_parameter_files_never_end_in_a_traceback(earlier_run, doc):
    out, summary = earlier_run
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / 'fuzz.yaml'
        path.write_text(yaml.safe_dump(doc))
        before = path.read_bytes()
        code, err = run(['simulate', str(path), '--out', str(out), '--duration', '0.2'])
        assert code in (0, 2), err
        assert 'Traceback' not in err
        if code == 2:
            assert err.count('\n') == 1 and err.startswith('vfo_avoid: error: '), err
        assert path.read_bytes() == before
    assert (out / 'summary.json').read_bytes() == summary   # refused: no --overwrite


@FUZZ
@given(text=st.binary(max_size=200))
def test_random_bytes_as_a_parameter_file_are_refused_in_one_line(text):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / 'fuzz.yaml'
        path.write_bytes(text)
        code, err = run(['simulate', str(path), '--out', str(Path(tmp) / 'out'),
                         '--duration', '0.2'])
        assert code in (0, 2), err
        if code == 2:
            assert err.count('\n') == 1, err
        assert path.read_bytes() == text


FLOATS = bytes([0, 1, 0, 0]) + bytes(8) + bytes([1, 0, 0, 0]) + bytes(4)


@pytest.fixture(scope='module')
def good_bag(tmp_path_factory):
    """Write a closed bag of 5 chunks of 8 messages; its bytes, messages and chunk spans."""
    bag = tmp_path_factory.mktemp('bag') / 'good'
    written = []
    with BagWriter(bag) as writer:
        writer.add_topic('/controller_state', 'std_msgs/msg/Float64MultiArray')
        for i in range(40):
            data = FLOATS + struct.pack('<d', float(i))
            writer.write('/controller_state', data, 1000 + i)
            written.append(data)
            if i % 8 == 7:
                writer.flush()
    data = (bag / 'good_0.mcap').read_bytes()
    spans, pos = [], 8
    while pos + 9 <= len(data):
        (length,) = struct.unpack_from('<Q', data, pos + 1)
        if data[pos] == Opcode.CHUNK:
            spans.append((pos, pos + 9 + length))
        pos += 9 + length
    assert len(spans) == 5
    return data, written, spans


damage = st.tuples(st.lists(st.tuples(st.integers(0, 10**6), st.integers(1, 255)),
                            max_size=4),
                   st.one_of(st.none(), st.integers(0, 10**6)))


@FUZZ
@given(damage=damage)
def test_random_damage_to_a_bag_loses_only_what_it_hit(good_bag, damage):
    data, written, spans = good_bag
    flips, cut = damage
    broken = bytearray(data)
    hit = set()
    for offset, xor in flips:
        broken[offset % len(data)] ^= xor
        hit.add(offset % len(data))
    if cut is not None:
        broken = broken[:cut % (len(data) + 1)]
    end = len(broken)
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / 'damaged.mcap'
        src.write_bytes(bytes(broken))
        try:
            report = recover_bag(src, Path(tmp) / 'out')
        except BagError:
            assert broken[:8] != data[:8] or len(broken) < 8
            return
        with Reader(Path(tmp) / 'out') as reader:
            got = [bytes(d) for _, _, d in reader.messages()]
        intact = [k for k, (a, b) in enumerate(spans)
                  if b <= end and not any(a <= h < b for h in hit)]
        expected = [m for k in intact for m in written[8 * k:8 * k + 8]]
        assert set(got) <= set(written)
        # an intact chunk's message is kept, or counted when the chunk that defined its
        # channel is lost (a bare .mcap cut before its summary: no metadata.yaml either)
        assert len(set(expected) - set(got)) <= report.orphaned_messages
        try:   # the replay's reader: everything it yields is what was recorded
            assert {m.data for m in raw_messages(src)} <= set(written)
        except BagError:
            pass
        code, err = run(['analyse', str(src), '--out', str(Path(tmp) / 'analysis')])
        assert code in (0, 2) and 'Traceback' not in err, err
        assert src.read_bytes() == bytes(broken)   # the input is never touched
        shutil.rmtree(Path(tmp) / 'out')
