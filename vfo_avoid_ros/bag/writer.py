"""Crash-safe rosbag2 (version 9, MCAP storage) writer.

rosbags' own Writer keeps a whole 1 MiB chunk in memory, writes the summary and
metadata.yaml only at close and deletes the bag when used as a context manager
that sees an exception.  This writer drives ``mcap.writer.Writer`` directly:

* chunks are closed when they reach ``chunk_size`` *or* when their oldest message
  is ``flush_period`` seconds old: checked on every write, and by the owner
  calling :meth:`BagWriter.flush` from a timer for low message rates.
  ``mcap.writer.Writer.flush()`` (mcap >= 1.2) is the public way to finish the
  chunk in progress; every flush is followed by ``os.fsync``, so a SIGKILL or a
  power loss loses at most the last ``flush_period`` of messages;
* ``metadata.yaml`` exists from the start (zero counts) and is rewritten
  atomically (temporary file, fsync, rename) whenever a topic is added and at
  close;
* ``close()`` is idempotent and never deletes anything, so it belongs in a
  ``finally`` block.  A bag that never got closed is repaired by
  :func:`vfo_avoid_ros.bag.recover.recover_bag`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
import os
from pathlib import Path
import threading
import time
from types import TracebackType

from mcap.writer import CompressionType, IndexType
from mcap.writer import Writer as McapWriter
from rosbags.interfaces import Qos
from rosbags.rosbag2.metadata import dump_qos_v9
from rosbags.typesys import get_typestore, Stores
from rosbags.typesys.store import Typestore
from vfo_avoid_ros import __version__
import yaml

ROSBAG2_VERSION = 9
ROS_DISTRO = 'jazzy'
DEFAULT_CHUNK_SIZE = 768 * 1024
COMPRESSIONS = {'none': CompressionType.NONE, 'zstd': CompressionType.ZSTD}


class BagWriterError(RuntimeError):
    """Raised for invalid use of :class:`BagWriter`."""


@dataclass
class TopicRecord:
    """One topic (MCAP channel) of the bag and its running statistics."""

    name: str
    msgtype: str
    channel_id: int
    type_hash: str
    offered_qos: tuple[Qos, ...]
    serialization_format: str = 'cdr'
    message_count: int = 0


def qos_yaml(qos: Sequence[Qos]) -> str:
    """Serialise QoS profiles as the YAML string rosbag2 Jazzy keeps in MCAP channels."""
    if not qos:
        return ''
    text = yaml.safe_dump(dump_qos_v9(list(qos)), default_flow_style=False, sort_keys=False)
    return text.rstrip('\n')


def fsync_directory(path: Path) -> None:
    """Make a rename or file creation inside ``path`` durable."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_atomic(path: Path, text: str) -> None:
    """Replace ``path`` by ``text`` atomically (temporary file, fsync, rename)."""
    tmp = path.with_name(path.name + '.tmp')
    with tmp.open('w', encoding='utf8') as stream:
        stream.write(text)
        stream.flush()
        os.fsync(stream.fileno())
    tmp.replace(path)
    fsync_directory(path.parent)


def bag_metadata(topics: Iterable[TopicRecord], message_count: int, start: int, end: int,
                 mcap_name: str) -> dict:
    """Return a rosbag2 (version 9) metadata.yaml content: one MCAP file, these topics.

    ``start`` / ``end``: the first and last message stamps [ns] (ignored without messages).
    """
    duration = end - start if message_count else 0
    start = start if message_count else 0
    return {
        'rosbag2_bagfile_information': {
            'version': ROSBAG2_VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': message_count,
            'topics_with_message_count': [
                {
                    'topic_metadata': {
                        'name': rec.name,
                        'type': rec.msgtype,
                        'serialization_format': rec.serialization_format,
                        'offered_qos_profiles': dump_qos_v9(list(rec.offered_qos)),
                        'type_description_hash': rec.type_hash,
                    },
                    'message_count': rec.message_count,
                }
                for rec in topics
            ],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [mcap_name],
            'files': [
                {
                    'path': mcap_name,
                    'starting_time': {'nanoseconds_since_epoch': start},
                    'duration': {'nanoseconds': duration},
                    'message_count': message_count,
                }
            ],
            'custom_data': None,
            'ros_distro': ROS_DISTRO,
        }
    }


class BagWriter:
    """Write a rosbag2 bag folder ``<path>/metadata.yaml`` + ``<path>/<name>_0.mcap``.

    Messages are stored exactly as given (CDR bytes); nothing is re-serialised.
    Thread-safe: every public method takes an internal lock.
    """

    def __init__(
        self,
        path: Path | str,
        *,
        compression: str = 'none',
        flush_period: float = 0.5,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        typestore: Typestore | None = None,
        monotonic: Callable[[], float] = time.monotonic,
    ) -> None:
        if compression not in COMPRESSIONS:
            raise BagWriterError(f'compression must be one of {sorted(COMPRESSIONS)}')
        if not flush_period > 0.0:
            raise BagWriterError('flush_period must be > 0')
        self.path = Path(path)
        self.compression = compression
        self.flush_period = float(flush_period)
        self.chunk_size = int(chunk_size)
        self.mcap_path = self.path / f'{self.path.name}_0.mcap'
        self.metadata_path = self.path / 'metadata.yaml'
        self._typestore = typestore or get_typestore(Stores.ROS2_JAZZY)
        self._monotonic = monotonic
        self._lock = threading.RLock()
        self._topics: dict[str, TopicRecord] = {}
        self._schemas: dict[str, int] = {}
        self._stream = None
        self._mcap: McapWriter | None = None
        self._closed = False
        self._oldest: float | None = None
        self._start = 0
        self._end = 0
        self.message_count = 0

    # -- life cycle -------------------------------------------------------------------------
    def open(self) -> BagWriter:  # noqa: A003 - a method, the usual name for a file-like open
        """Create the bag folder, the MCAP header and a first metadata.yaml."""
        with self._lock:
            if self._mcap is not None or self._closed:
                raise BagWriterError(f'{self.path} was already opened')
            try:
                self.path.mkdir(parents=True)
            except FileExistsError:
                raise BagWriterError(f'{self.path} exists already, not overwriting') from None
            self._stream = self.mcap_path.open('xb')
            self._mcap = McapWriter(
                self._stream,
                chunk_size=self.chunk_size,
                compression=COMPRESSIONS[self.compression],
                index_types=IndexType.ALL,
                enable_crcs=True,
            )
            self._mcap.start(profile='ros2', library=f'vfo_avoid_ros-{__version__}')
            self._sync()
            write_atomic(self.metadata_path, self.metadata_yaml())
            return self

    @property
    def closed(self) -> bool:
        """True once :meth:`close` ran."""
        return self._closed

    def close(self) -> None:
        """Write the MCAP summary and the final metadata.yaml; idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            if self._mcap is None:
                return
            mcap, stream, self._mcap = self._mcap, self._stream, None
            try:
                mcap.flush()
                info = self.metadata()['rosbag2_bagfile_information']
                mcap.add_metadata(
                    'rosbag2',
                    {
                        'serialized_metadata': yaml.safe_dump(info, sort_keys=False),
                        'ros_distro': ROS_DISTRO,
                    },
                )
                mcap.finish()
                stream.flush()
                os.fsync(stream.fileno())
            finally:
                stream.close()
            write_atomic(self.metadata_path, self.metadata_yaml())

    def __enter__(self) -> BagWriter:
        """Open (if needed) on entering a ``with`` block."""
        if self._mcap is None and not self._closed:
            self.open()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Close and keep the bag whatever happened."""
        self.close()

    # -- topics -----------------------------------------------------------------------------
    @property
    def topics(self) -> dict[str, TopicRecord]:
        """Registered topics by name (a copy)."""
        with self._lock:
            return dict(self._topics)

    def has_topic(self, topic: str) -> bool:
        """Whether ``topic`` is registered."""
        return topic in self._topics

    def knows_type(self, msgtype: str) -> bool:
        """Whether the typestore can describe ``msgtype`` (msgdef and RIHS01 hash)."""
        return msgtype in self._typestore.fielddefs

    def add_topic(
        self,
        topic: str,
        msgtype: str,
        *,
        offered_qos: Sequence[Qos] = (),
        msgdef: str | None = None,
        type_hash: str | None = None,
        serialization_format: str = 'cdr',
    ) -> TopicRecord:
        """Register ``topic``; the msgdef and hash come from the typestore unless given."""
        with self._lock:
            mcap = self._require_open()
            if (known := self._topics.get(topic)) is not None:
                if known.msgtype != msgtype:
                    raise BagWriterError(
                        f'{topic} already recorded as {known.msgtype}, not {msgtype}'
                    )
                return known
            if msgdef is None or type_hash is None:
                if not self.knows_type(msgtype):
                    raise BagWriterError(f'unknown message type {msgtype}')
                msgdef = msgdef or self._typestore.generate_msgdef(msgtype, ros_version=2)[0]
                type_hash = type_hash or self._typestore.hash_rihs01(msgtype)
            if msgtype not in self._schemas:
                self._schemas[msgtype] = mcap.register_schema(
                    msgtype, 'ros2msg', msgdef.encode()
                )
            qos = tuple(offered_qos)
            channel_id = mcap.register_channel(
                topic,
                serialization_format,
                self._schemas[msgtype],
                {'offered_qos_profiles': qos_yaml(qos), 'topic_type_hash': type_hash},
            )
            record = TopicRecord(
                topic, msgtype, channel_id, type_hash, qos, serialization_format
            )
            self._topics[topic] = record
            write_atomic(self.metadata_path, self.metadata_yaml())
            return record

    # -- messages ---------------------------------------------------------------------------
    def write(
        self,
        topic: str,
        data: bytes,
        log_time: int,
        publish_time: int | None = None,
        sequence: int = 0,
    ) -> None:
        """Append one serialised message; flushes when the period has elapsed."""
        with self._lock:
            mcap = self._require_open()
            record = self._topics.get(topic)
            if record is None:
                raise BagWriterError(f'topic {topic} was not added')
            log_time = int(log_time)
            mcap.add_message(
                record.channel_id,
                log_time,
                bytes(data),
                log_time if publish_time is None else int(publish_time),
                sequence,
            )
            record.message_count += 1
            self._start = log_time if self.message_count == 0 else min(self._start, log_time)
            self._end = max(self._end, log_time)
            self.message_count += 1
            if self._oldest is None:
                self._oldest = self._monotonic()
            self.flush_if_due()

    def flush(self) -> None:
        """Close the chunk in progress, write it out and fsync the file (no-op when clean)."""
        with self._lock:
            if self._mcap is None or self._oldest is None:
                return
            self._mcap.flush()
            self._sync()
            self._oldest = None

    def flush_if_due(self) -> bool:
        """Flush when the oldest unflushed message is ``flush_period`` old; True if flushed."""
        with self._lock:
            if self._oldest is None or self._monotonic() - self._oldest < self.flush_period:
                return False
            self.flush()
            return True

    # -- metadata ---------------------------------------------------------------------------
    def metadata(self) -> dict:
        """Return the metadata.yaml content for the current state."""
        with self._lock:
            return bag_metadata(self._topics.values(), self.message_count, self._start,
                                self._end, self.mcap_path.name)

    def metadata_yaml(self) -> str:
        """:meth:`metadata` as YAML text."""
        return yaml.safe_dump(self.metadata(), default_flow_style=False, sort_keys=False)

    # -- helpers ----------------------------------------------------------------------------
    def _require_open(self) -> McapWriter:
        if self._mcap is None:
            state = 'closed' if self._closed else 'not opened'
            raise BagWriterError(f'bag {self.path} is {state}')
        return self._mcap

    def _sync(self) -> None:
        self._stream.flush()
        os.fsync(self._stream.fileno())
