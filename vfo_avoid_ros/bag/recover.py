"""Rebuild a valid bag from one left behind by SIGKILL or power loss.

Such an MCAP file has no summary and no footer, and may end inside a record.
It is read front to back with ``mcap.stream_reader.StreamReader``; every chunk
that is complete and passes its CRC is kept, and reading stops at the first
incomplete or corrupt record.  The messages found are written, with their
original times and bytes, into a fresh bag folder by :class:`BagWriter`.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
import struct

from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Schema
from mcap.stream_reader import breakup_chunk, StreamReader
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import get_typestore, Stores
from rosbags.typesys.store import Typestore
from vfo_avoid_ros.bag.reader import mcap_files
from vfo_avoid_ros.bag.writer import BagWriter
import yaml
import zstandard

READ_ERRORS = (McapError, EOFError, struct.error, ValueError, zstandard.ZstdError)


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

    def summary(self) -> str:
        """One human-readable line."""
        state = 'complete' if self.complete else f'truncated ({self.stopped_by})'
        return (
            f'{self.source} -> {self.output}: {self.messages} messages in {self.chunks} '
            f'chunks, {len(self.topics)} topics, source {state}'
        )


@dataclass
class _Scan:
    """State of one file's scan."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    compression: str = ''
    chunks: int = 0
    complete: bool = False
    stopped_by: str = ''


def _records(path: Path, scan: _Scan) -> Iterator[Schema | Channel | Message]:
    """Yield the data records of every complete chunk; record in ``scan`` why it stopped."""
    with path.open('rb') as stream:
        try:
            for record in StreamReader(stream, emit_chunks=True).records:
                if isinstance(record, Chunk):
                    inner = breakup_chunk(record, validate_crc=True)
                    scan.chunks += 1
                    scan.compression = scan.compression or record.compression
                    yield from inner
                elif isinstance(record, (Schema, Channel, Message)):
                    yield record
                elif isinstance(record, (DataEnd, Footer)):
                    scan.complete = True
                    return
        except READ_ERRORS as err:
            scan.stopped_by = f'{type(err).__name__}: {err}' if str(err) else type(err).__name__
            return
    scan.stopped_by = 'end of file'


def _known_hashes(src: Path) -> dict[str, str]:
    """Type hashes by topic from a bag folder's metadata.yaml, if there is one."""
    meta = src / 'metadata.yaml'
    if not src.is_dir() or not meta.exists():
        return {}
    try:
        info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
        return {
            t['topic_metadata']['name']: t['topic_metadata'].get('type_description_hash', '')
            for t in info.get('topics_with_message_count') or []
        }
    except (yaml.YAMLError, KeyError, TypeError):
        return {}


def recover_bag(src: Path, dst: Path, *, compression: str | None = None) -> RecoverReport:
    """Copy every complete message of bag folder or .mcap ``src`` into a new bag ``dst``.

    ``compression`` ('none' or 'zstd') defaults to that of the source's chunks.
    """
    src, dst = Path(src), Path(dst)
    report = RecoverReport(src, dst)
    hashes = _known_hashes(src)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    writer: BagWriter | None = None
    report.complete = True
    try:
        for path in mcap_files(src):
            scan = _Scan()
            for record in _records(path, scan):
                if isinstance(record, Schema):
                    scan.schemas[record.id] = record
                elif isinstance(record, Channel):
                    scan.channels[record.id] = record
                elif record.channel_id in scan.channels:
                    if writer is None:
                        chosen = compression or ('zstd' if scan.compression == 'zstd' else 'none')
                        writer = BagWriter(dst, compression=chosen).open()
                    topic = _ensure_topic(writer, scan, record.channel_id, hashes, typestore)
                    writer.write(
                        topic, record.data, record.log_time, record.publish_time, record.sequence
                    )
                    report.topics[topic] = report.topics.get(topic, 0) + 1
                    report.messages += 1
            report.chunks += scan.chunks
            if not scan.complete:  # the bag is complete only if every file was
                report.complete = False
                report.stopped_by = report.stopped_by or f'{path.name}: {scan.stopped_by}'
        if writer is None:
            writer = BagWriter(dst, compression=compression or 'none').open()
    finally:
        if writer is not None:
            writer.close()
    return report


def _ensure_topic(
    writer: BagWriter, scan: _Scan, channel_id: int, hashes: dict[str, str], typestore: Typestore
) -> str:
    """Register the channel's topic in ``writer`` on first use; return its name."""
    channel = scan.channels[channel_id]
    if not writer.has_topic(channel.topic):
        schema = scan.schemas[channel.schema_id]
        type_hash = channel.metadata.get('topic_type_hash') or hashes.get(channel.topic)
        if not type_hash:
            known = schema.name in typestore.fielddefs
            type_hash = typestore.hash_rihs01(schema.name) if known else ''
        writer.add_topic(
            channel.topic,
            schema.name,
            offered_qos=parse_qos(channel.metadata.get('offered_qos_profiles', '')),
            msgdef=schema.data.decode(),
            type_hash=type_hash,
            serialization_format=channel.message_encoding,
        )
    return channel.topic
