"""Rebuild a valid bag from one left by a crash, a truncation or damaged bytes.

Every chunk of every MCAP file is found and checked on its own, so one bad record never
hides the ones after it:

* the chunk index of the summary (a bag that was closed) names where each chunk starts;
* the whole file is also scanned for chunk records (a crashed bag has no summary; a
  damaged length field hides where the next record starts): a candidate is kept only
  when its header is consistent (known compression, lengths that add up) and its
  records pass the chunk's CRC (our writer always stores it) and parse completely.

A chunk that fails is dropped as a whole (its bytes cannot be trusted) and reported.
Schemas and channels come from the intact chunks and the summary; a channel whose
defining chunk was dropped is taken from the bag's metadata.yaml when the file was
written by this package's writer (it registers channel k as the k-th topic there).
The messages kept are written, with their original times and bytes, in log-time order
into a fresh bag folder by :class:`BagWriter`. A path that holds no MCAP file, or only
files that are not MCAP, is refused (BagError): nothing is written.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from io import BytesIO
import mmap
from pathlib import Path
import struct

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Header, Message, Schema
from mcap.stream_reader import breakup_chunk
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import get_typestore, Stores
from rosbags.typesys.store import Typestore
from vfo_avoid_ros.bag.reader import BagError, bounded, mcap_files
from vfo_avoid_ros.bag.writer import BagWriter
import yaml
import zstandard

READ_ERRORS = (McapError, EOFError, struct.error, ValueError, zstandard.ZstdError, OSError,
               UnicodeDecodeError, MemoryError, OverflowError)
MAGIC = b'\x89MCAP0\r\n'
#: the fixed part of a Chunk record after opcode and length: times, size, crc, string len
_CHUNK_HEAD = struct.Struct('<QQQII')
#: the header's ``library`` of the files our writer makes (channel ids = metadata order)
OUR_LIBRARY = 'vfo_avoid_ros'


@dataclass
class RecoverReport:
    """What :func:`recover_bag` found and wrote."""

    source: Path
    output: Path
    messages: int = 0
    chunks: int = 0
    topics: dict[str, int] = field(default_factory=dict)
    complete: bool = False
    stopped_by: str = ''
    #: chunks found but refused (bad CRC, bad compression, records that do not parse)
    dropped_chunks: int = 0
    #: chunks the summary's index lists (None: no readable summary)
    indexed_chunks: int | None = None
    #: messages whose channel is defined nowhere intact
    orphaned_messages: int = 0
    #: bytes that are neither intact chunks nor whole records (damaged, or cut off)
    unreadable_bytes: int = 0

    @property
    def dropped(self) -> str:
        """What was lost, in words ('' when nothing)."""
        parts = []
        if self.dropped_chunks:
            parts.append(f'{self.dropped_chunks} corrupt chunk(s) dropped')
        if self.indexed_chunks is not None and self.indexed_chunks > self.chunks:
            parts.append(f'{self.indexed_chunks - self.chunks} of {self.indexed_chunks} '
                         'indexed chunk(s) missing')
        if self.unreadable_bytes:
            parts.append(f'{self.unreadable_bytes} unreadable byte(s) skipped')
        if self.orphaned_messages:
            parts.append(f'{self.orphaned_messages} message(s) of unknown channels dropped')
        return ', '.join(parts)

    def summary(self, shown_as: Path | None = None) -> str:
        """One human-readable line (``shown_as``: the output's name to print)."""
        state = 'complete' if self.complete else f'truncated ({self.stopped_by})'
        lost = f'; {self.dropped}' if self.dropped else ''
        return (
            f'{self.source} -> {shown_as or self.output}: {self.messages} messages in '
            f'{self.chunks} chunks, {len(self.topics)} topics, source {state}{lost}'
        )


@dataclass
class _Scan:
    """What one file holds."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    compression: str = ''
    chunks: int = 0
    dropped: int = 0
    indexed: int | None = None
    complete: bool = False
    library: str = ''
    unreadable: int = 0


def _chunk_at(data: mmap.mmap | bytes, pos: int) -> tuple[Chunk, int] | None:
    """Parse a structurally consistent Chunk record at ``pos``; None if there is none."""
    end = len(data)
    if pos + 9 + _CHUNK_HEAD.size > end or data[pos] != Opcode.CHUNK:
        return None
    (length,) = struct.unpack_from('<Q', data, pos + 1)
    body = pos + 9
    if length < _CHUNK_HEAD.size + 8 or body + length > end:
        return None
    start_time, end_time, size, crc, name_len = _CHUNK_HEAD.unpack_from(data, body)
    if name_len > 8:
        return None
    name_at = body + _CHUNK_HEAD.size
    compression = bytes(data[name_at:name_at + name_len])
    if compression not in (b'', b'zstd', b'lz4'):
        return None
    (records_len,) = struct.unpack_from('<Q', data, name_at + name_len)
    records_at = name_at + name_len + 8
    if records_at + records_len != body + length:
        return None
    chunk = Chunk(compression=compression.decode(), data=bytes(data[records_at:body + length]),
                  message_end_time=end_time, message_start_time=start_time,
                  uncompressed_crc=crc, uncompressed_size=size)
    return chunk, body + length


def _intact_records(chunk: Chunk) -> list | None:
    """Return the records of a chunk that passes its CRC and parses completely, else None."""
    try:
        if chunk.uncompressed_size > 1000 * len(chunk.data) + 2**20:
            return None   # a damaged size would allocate without bound
        return breakup_chunk(chunk, validate_crc=True)   # every record must parse
    except READ_ERRORS:
        return None


def _summary_of(path: Path, scan: _Scan) -> list[int]:
    """Take schemas and channels from a readable summary; return its chunk offsets."""
    try:
        with bounded(path) as stream:
            summary = make_reader(stream).get_summary()
    except READ_ERRORS:
        return []
    if summary is None:
        return []
    scan.schemas.update(summary.schemas)
    scan.channels.update(summary.channels)
    scan.indexed = len(summary.chunk_indexes)
    scan.complete = True
    return [index.chunk_start_offset for index in summary.chunk_indexes]


def _library(data: mmap.mmap) -> str:
    """Return the Header record's library, '' when it cannot be read."""
    try:
        if data[8] != Opcode.HEADER:
            return ''
        stream = ReadDataStream(BytesIO(bytes(data[17:17 + 4096])))
        return Header.read(stream).library
    except READ_ERRORS:
        return ''


def _scan_file(path: Path) -> _Scan:
    """Find every intact chunk of one MCAP file (BagError if it is not MCAP)."""
    scan = _Scan()
    with path.open('rb') as f:
        head = f.read(len(MAGIC))
        if len(head) < len(MAGIC) and MAGIC.startswith(head):
            return scan   # cut inside the magic: a crash right after the file was made
        if head != MAGIC:
            raise BagError(f'{path} is not an MCAP file (no MCAP magic at its start)')
        if f.seek(0, 2) == len(MAGIC):
            return scan
        data = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
    try:
        scan.library = _library(data)
        kept: dict[int, int] = {}    # start -> end of each intact chunk
        failed: set[int] = set()
        for at in sorted(_summary_of(path, scan)):   # the indexed chunks first
            _take_chunk(data, at, scan, kept, failed, indexed=True)
        pos = len(MAGIC)
        while (at := data.find(bytes([Opcode.CHUNK]), pos)) >= 0:   # then every other
            end = kept.get(at) or _take_chunk(data, at, scan, kept, failed, indexed=False)
            pos = end if end else at + 1
        scan.dropped = len(failed)
        scan.unreadable = _unreadable(data, kept)
    finally:
        data.close()
    return scan


def _unreadable(data: mmap.mmap, kept: dict[int, int]) -> int:
    """Bytes between the intact chunks that are not a whole sequence of records.

    The gaps hold the header, message indexes and the summary, each a record whose
    length field leads exactly to the next one; a gap that does not walk through to its
    end holds damaged or cut bytes.
    """
    total, start = 0, len(MAGIC)
    for at, end in sorted(kept.items()) + [(len(data), len(data))]:
        pos = start
        while pos + 9 <= at:
            (length,) = struct.unpack_from('<Q', data, pos + 1)
            if data[pos] not in _OPCODES or pos + 9 + length > at:
                break
            pos += 9 + length
            if data[pos - 9 - length] == Opcode.FOOTER:
                pos = at if data[pos:pos + len(MAGIC)] == MAGIC else pos
                break
        total += at - pos
        start = end
    return total


_OPCODES = frozenset(int(op) for op in Opcode)


def _take_chunk(data: mmap.mmap, at: int, scan: _Scan, kept: dict[int, int],
                failed: set[int], indexed: bool) -> int:
    """Keep the chunk at ``at`` if it is intact; return its end (0 if not intact).

    A consistent chunk header whose records fail the CRC, and an indexed start where no
    chunk parses, count as dropped (``failed``).
    """
    found = _chunk_at(data, at)
    records = None if found is None else _intact_records(found[0])
    if records is None:
        if indexed or found is not None:
            failed.add(at)
        return 0
    chunk, end = found
    kept[at] = end
    scan.chunks += 1
    scan.compression = scan.compression or chunk.compression
    for record in records:
        if isinstance(record, Schema):
            scan.schemas.setdefault(record.id, record)
        elif isinstance(record, Channel):
            scan.channels.setdefault(record.id, record)
        elif isinstance(record, Message):
            scan.messages.append(record)
    return end


def _metadata_topics(src: Path) -> list[dict]:
    """Return the topic entries of a bag folder's metadata.yaml, in their order ([] if none)."""
    meta = src / 'metadata.yaml'
    if not src.is_dir() or not meta.exists():
        return []
    try:
        info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
        return [t['topic_metadata'] for t in info.get('topics_with_message_count') or []]
    except (yaml.YAMLError, KeyError, TypeError, UnicodeDecodeError):
        return []


def _fallback_channel(topics: list[dict], channel_id: int, typestore: Typestore
                      ) -> tuple[Channel, Schema] | None:
    """Channel ``channel_id`` as our writer registered it (k-th topic of metadata.yaml)."""
    if not 0 < channel_id <= len(topics):
        return None
    entry = topics[channel_id - 1]
    name, msgtype = entry.get('name'), entry.get('type')
    if not isinstance(name, str) or msgtype not in typestore.fielddefs:
        return None
    msgdef = typestore.generate_msgdef(msgtype, ros_version=2)[0]
    schema = Schema(id=0, name=msgtype, encoding='ros2msg', data=msgdef.encode())
    channel = Channel(id=channel_id, topic=name, message_encoding='cdr', schema_id=0,
                      metadata={'topic_type_hash': entry.get('type_description_hash', '')})
    return channel, schema


def recover_bag(src: Path, dst: Path, *, compression: str | None = None) -> RecoverReport:
    """Copy every intact message of bag folder or .mcap ``src`` into a new bag ``dst``.

    ``compression`` ('none' or 'zstd') defaults to that of the source's chunks. BagError
    when ``src`` holds no MCAP file (nothing is written then).
    """
    src, dst = Path(src), Path(dst)
    if not src.exists():
        raise BagError(f'{src} does not exist')
    try:
        files = [p for p in mcap_files(src) if p.is_file()]
    except BagError:   # a broken metadata.yaml: the folder's .mcap files
        files = sorted(src.glob('*.mcap'))
    if not files:
        raise BagError(f'{src} holds no bag (no .mcap file)')
    scans = [(path, _scan_file(path)) for path in files]
    report = RecoverReport(src, dst, complete=True)
    topics = _metadata_topics(src)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    chosen = compression or ('zstd' if any(s.compression == 'zstd' for _, s in scans)
                             else 'none')
    with BagWriter(dst, compression=chosen) as writer:
        for path, scan in scans:
            report.chunks += scan.chunks
            report.dropped_chunks += scan.dropped
            report.unreadable_bytes += scan.unreadable
            if scan.indexed is not None:
                report.indexed_chunks = (report.indexed_chunks or 0) + scan.indexed
            if not scan.complete or scan.dropped or scan.unreadable:
                report.complete = False
                why = ('damaged bytes' if scan.dropped or scan.unreadable and scan.complete
                       else 'no summary: crashed or cut')
                report.stopped_by = report.stopped_by or f'{path.name}: {why}'
            ours = scan.library.startswith(OUR_LIBRARY)
            for message in sorted(scan.messages, key=lambda m: m.log_time):
                topic = _ensure_topic(writer, scan, message.channel_id,
                                      topics if ours else [], typestore)
                if topic is None:
                    report.orphaned_messages += 1
                    continue
                writer.write(topic, message.data, message.log_time, message.publish_time,
                             message.sequence)
                report.topics[topic] = report.topics.get(topic, 0) + 1
                report.messages += 1
    return report


def _ensure_topic(writer: BagWriter, scan: _Scan, channel_id: int, topics: list[dict],
                  typestore: Typestore) -> str | None:
    """Register the channel's topic in ``writer`` on first use; its name, None if unknown."""
    channel = scan.channels.get(channel_id)
    schema = None if channel is None else scan.schemas.get(channel.schema_id)
    if channel is None or schema is None:
        fallback = _fallback_channel(topics, channel_id, typestore)
        if fallback is None:
            return None
        channel, schema = fallback
    if writer.has_topic(channel.topic):
        return channel.topic
    hashes = {t.get('name'): t.get('type_description_hash', '') for t in topics}
    type_hash = channel.metadata.get('topic_type_hash') or hashes.get(channel.topic)
    if not type_hash:
        known = schema.name in typestore.fielddefs
        type_hash = typestore.hash_rihs01(schema.name) if known else ''
    try:
        qos = parse_qos(channel.metadata.get('offered_qos_profiles', ''))
    except (ValueError, TypeError, KeyError, yaml.YAMLError):
        qos = []
    writer.add_topic(channel.topic, schema.name, offered_qos=qos,
                     msgdef=schema.data.decode(errors='replace'), type_hash=type_hash,
                     serialization_format=channel.message_encoding)
    return channel.topic
