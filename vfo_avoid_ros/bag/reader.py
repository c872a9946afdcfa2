"""Read rosbag2 MCAP bags two independent ways: rosbags' AnyReader and mcap-ros2-support.

Both yield :class:`BagMessage` tuples in log-time order; :func:`to_plain` turns a
decoded message of either library (or an rclpy message) into plain dicts and
lists so that the two paths can be compared field by field.

rclpy's ``serialize_message`` may leave more trailing padding than rosbags'
strict size check accepts (an empty ``float64[]`` gets 4 extra bytes).  Such a
message is decoded again with the same rosbags deserialiser but without the
trailing-size check; a message that still does not decode is skipped, and both
cases are counted in :class:`ReadStats` and logged.
"""

from __future__ import annotations

import array
from collections.abc import Collection, Iterator
from contextlib import contextmanager
import dataclasses
import io
import logging
import mmap
from pathlib import Path
import struct
from typing import Any, NamedTuple

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag2 import ReaderError
from rosbags.serde import SerdeError
from rosbags.typesys import get_typestore, Stores
from rosbags.typesys.store import Typestore
import yaml
import zstandard

LOG = logging.getLogger(__name__)


class BagError(ValueError):
    """A path that holds no readable bag, or a bag whose bytes fail their checks."""


class BagMessage(NamedTuple):
    """One decoded message of a bag."""

    topic: str
    msgtype: str
    log_time: int
    msg: Any


@dataclasses.dataclass
class ReadStats:
    """What :func:`read_messages` had to work around."""

    lenient: int = 0
    skipped: int = 0


def leaf_name(topic: str) -> str:
    """Return the last component of a topic name: a bag recorded under a namespace matches."""
    return topic.rsplit('/', 1)[-1]


def mcap_files(bag_path: Path | str) -> list[Path]:
    """Return the MCAP files of a bag folder (from metadata.yaml when present) or a bare file."""
    path = Path(bag_path)
    if path.is_file():
        return [path]
    if not path.exists():
        raise BagError(f'{path} does not exist')
    meta = path / 'metadata.yaml'
    if meta.exists():
        try:
            info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
            names = [str(name) for name in info['relative_file_paths']]
        except (yaml.YAMLError, KeyError, TypeError, UnicodeDecodeError) as err:
            raise BagError(f'{meta}: not a rosbag2 metadata file ({one_line(err)})') from None
        return [path / Path(name).name for name in names]
    found = sorted(path.glob('*.mcap'))
    if not found:
        raise BagError(f'{path} holds no bag (no metadata.yaml, no .mcap file)')
    return found


#: what the readers raise on damaged, cut or foreign bytes
READ_ERRORS = (McapError, AnyReaderError, ReaderError, EOFError, struct.error, ValueError,
               zstandard.ZstdError, UnicodeDecodeError, OSError, KeyError, TypeError)


def damaged(path: Path, err: BaseException) -> BagError:
    """Return the BagError that refuses a bag whose bytes fail a check (``err``)."""
    return BagError(f'{path}: {one_line(err)}: the bag is damaged, cut or not a bag; refused '
                    '(vfo_avoid recover keeps its intact chunks)')


class _Mapped(mmap.mmap):
    """A read-only file mapping with the file API the mcap readers use.

    ``read(n)`` never returns (nor allocates) more than what is left of the file, so a
    damaged length field cannot make a reader allocate gigabytes.
    """

    def seekable(self) -> bool:
        return True


@contextmanager
def bounded(path: Path) -> Iterator[Any]:
    """Open ``path`` for the mcap readers as a mapping (BytesIO for an empty file)."""
    with path.open('rb') as f:
        if f.seek(0, 2) == 0:
            yield io.BytesIO(b'')
            return
        mapped = _Mapped(f.fileno(), 0, access=mmap.ACCESS_READ)
    try:
        yield mapped
    finally:
        mapped.close()


def verify_checksums(bag_path: Path | str) -> None:
    """Read every record of the bag's files, checking each chunk's and the data CRC.

    BagError names the first file that fails: a truncated file (no footer), a chunk
    whose CRC does not match, a record that does not parse.
    """
    for path in mcap_files(bag_path):
        try:
            with bounded(path) as stream:
                for _ in StreamReader(stream, validate_crcs=True).records:
                    pass
        except READ_ERRORS as err:
            raise damaged(path, err) from None


def one_line(err: BaseException) -> str:
    """Return an exception's text on one line."""
    return ' '.join(str(err).split()) or type(err).__name__


def decode_cdr(
    typestore: Typestore, raw: bytes, msgtype: str, stats: ReadStats | None = None
) -> Any | None:
    """Deserialize CDR with rosbags, tolerating excess trailing padding; None if undecodable."""
    stats = stats if stats is not None else ReadStats()
    try:
        return typestore.deserialize_cdr(raw, msgtype)
    except SerdeError as err:
        first_error = err
    try:
        msgdef = typestore.get_msgdef(msgtype)
        func = msgdef.deserialize_cdr_le if raw[1] == 1 else msgdef.deserialize_cdr_be
        msg, _ = func(raw[4:], 0, msgdef.cls, typestore)
    except Exception as err:  # any failure means the bytes are unusable
        stats.skipped += 1
        LOG.warning('skipping undecodable %s message (%s; %s)', msgtype, first_error, err)
        return None
    stats.lenient += 1
    LOG.warning('%s message has excess trailing bytes (%s); decoded anyway', msgtype, first_error)
    return msg


def read_messages(
    bag_path: Path | str,
    topics: Collection[str] | None = None,
    *,
    stats: ReadStats | None = None,
) -> Iterator[BagMessage]:
    """Decode a bag (folder or .mcap) with rosbags' AnyReader and the Jazzy typestore.

    The checksums are verified first (:func:`verify_checksums`): a damaged bag is
    refused with a BagError before anything is decoded.
    """
    verify_checksums(bag_path)
    default = get_typestore(Stores.ROS2_JAZZY)
    try:
        with AnyReader([Path(bag_path)], default_typestore=default) as reader:
            connections = [c for c in reader.connections
                           if topics is None or c.topic in topics]
            if not connections:
                return
            for conn, log_time, raw in reader.messages(connections=connections):
                msg = decode_cdr(reader.typestore, raw, conn.msgtype, stats)
                if msg is not None:
                    yield BagMessage(conn.topic, conn.msgtype, log_time, msg)
    except READ_ERRORS as err:
        raise damaged(Path(bag_path), err) from None


def read_messages_mcap(
    bag_path: Path | str, topics: Collection[str] | None = None
) -> Iterator[BagMessage]:
    """Decode a bag (folder or .mcap) with the mcap reader and mcap-ros2-support."""
    for path in mcap_files(bag_path):
        with bounded(path) as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            wanted = None if topics is None else list(topics)
            for schema, channel, message, decoded in reader.iter_decoded_messages(
                topics=wanted, log_time_order=True
            ):
                yield BagMessage(channel.topic, schema.name, message.log_time, decoded)


def to_plain(value: Any) -> Any:
    """Turn a rosbags, mcap-ros2 or rclpy message into nested dicts/lists of scalars."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, (bytes, bytearray, memoryview)):
        return list(bytes(value))
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple, array.array)):
        return [to_plain(item) for item in value]
    if dataclasses.is_dataclass(value):
        # rosbags lists constants (UPPER_CASE by ROS rules) and __msgtype__ as fields too
        names = [
            f.name
            for f in dataclasses.fields(value)
            if not f.name.startswith('__') and not f.name.isupper()
        ]
    elif hasattr(value, 'get_fields_and_field_types'):
        names = list(value.get_fields_and_field_types())
    elif hasattr(type(value), '__slots__'):
        names = list(type(value).__slots__)
    else:
        raise TypeError(f'cannot convert {type(value).__name__} to plain data')
    return {name: to_plain(getattr(value, name)) for name in names}
