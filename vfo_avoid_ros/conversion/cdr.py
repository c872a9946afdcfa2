"""The CDR rule of serialized ROS 2 messages, once: a reader and a writer.

rmw_fastrtps and rmw_cyclonedds serialize a message as XCDR1: a 4-byte encapsulation
header whose second byte gives the byte order (CDR_LE 1, CDR_BE 0), then the fields in
order, each aligned to its own size (at most 8) counted from the end of that header; a
string is its length counting the terminating NUL, its bytes and the NUL, a sequence its
length and its elements. ``CdrReader`` reads fields from such bytes in either byte order:
scalars, strings and builtin_interfaces/Time stamps, float64 blocks as struct unpacks or
numpy views; bytes that end before a field raise ``InvalidMessageError``. ``CdrWriter``
writes fields with the same alignment. The message layouts are their callers'
(``cdr_counts``, ``pose_fields``, ``marker_cdr``).
"""

from __future__ import annotations

import struct
from typing import Any, Callable, List, Optional, Tuple

import numpy as np
from vfo_avoid_ros.conversion.messages import InvalidMessageError

#: XCDR1 representation identifiers (the encapsulation's first two bytes)
CDR_BE, CDR_LE = b'\x00\x00', b'\x00\x01'
#: both, for ``data[:2] in XCDR1`` (bytes, bytearray or memoryview)
XCDR1 = (CDR_LE, CDR_BE)
#: the encapsulation header's size [bytes]; alignment counts from its end
HEADER = 4


class _Float64Formats(dict):
    """count -> the Struct of ``count`` float64 in one byte order, compiled at first use."""

    def __init__(self, prefix: str) -> None:
        super().__init__()
        self._prefix = prefix

    def __missing__(self, count: int) -> struct.Struct:
        layout = self[count] = struct.Struct(f'{self._prefix}{count}d')
        return layout


class _ByteOrder:
    """The struct formats of one byte order, compiled once (their ``unpack_from``)."""

    def __init__(self, prefix: str) -> None:
        self.prefix = prefix
        self.uint32 = struct.Struct(prefix + 'I').unpack_from
        self.int32 = struct.Struct(prefix + 'i').unpack_from
        self.float64 = struct.Struct(prefix + 'd').unpack_from
        self.stamp = struct.Struct(prefix + 'iI').unpack_from   # builtin_interfaces/Time
        self.float64s = _Float64Formats(prefix)


_LITTLE, _BIG = _ByteOrder('<'), _ByteOrder('>')


def _malformed(reason: object) -> InvalidMessageError:
    return InvalidMessageError(f'malformed message: {reason}')


class CdrReader:
    """Read the fields of one serialized message in order, each aligned as CDR aligns it.

    The byte order is the encapsulation's (its second byte's lowest bit: CDR_LE 1, CDR_BE
    0); which encapsulations a caller accepts is the caller's. Every read checks that the
    bytes hold the field and raises InvalidMessageError ('malformed message: ...') if not.
    The reads of a pose (``stamp_ns``, ``string``, ``float64s``) align and unpack inline,
    without a helper call: ``pose_fields`` reads every pose through three or four of them.
    """

    __slots__ = ('_data', '_order', '_at')

    def __init__(self, data: bytes) -> None:
        self._data = data
        self._order = _LITTLE if len(data) > 1 and data[1] & 1 else _BIG
        self._at = HEADER   # the next field's position in ``data``

    @property
    def little_endian(self) -> bool:
        """Tell whether the message is little endian (CDR_LE)."""
        return self._order is _LITTLE

    @property
    def offset(self) -> int:
        """Return the position of the next field, counted from the header's end."""
        return self._at - HEADER

    def align(self, size: int) -> None:
        """Move to the next position aligned to ``size`` (counted from the header's end)."""
        self._at += (HEADER - self._at) % size

    def skip(self, size: int) -> None:
        """Move ``size`` bytes on, unaligned and unchecked (the next read checks)."""
        self._at += size

    def _scalar(self, unpack: Callable[[bytes, int], Tuple], size: int) -> Any:
        at = self._at + (HEADER - self._at) % size
        try:
            (value,) = unpack(self._data, at)
        except struct.error as err:
            raise _malformed(err) from None
        self._at = at + size
        return value

    def uint32(self) -> int:
        """Read a uint32; strings and sequences begin with one, their length."""
        return self._scalar(self._order.uint32, 4)

    def int32(self) -> int:
        """Read an int32."""
        return self._scalar(self._order.int32, 4)

    def float64(self) -> float:
        """Read a float64."""
        return self._scalar(self._order.float64, 8)

    def float64s(self, count: int) -> Tuple[float, ...]:
        """Read ``count`` float64 in a row (a fixed array or a struct of float64)."""
        at = self._at + (HEADER - self._at) % 8
        layout = self._order.float64s[count]
        try:
            values = layout.unpack_from(self._data, at)
        except struct.error as err:
            raise _malformed(err) from None
        self._at = at + layout.size
        return values

    def stamp_ns(self) -> int:
        """Read a builtin_interfaces/Time (int32 sec, uint32 nanosec) as integer ns."""
        at = self._at + (HEADER - self._at) % 4
        try:
            sec, nanosec = self._order.stamp(self._data, at)
        except struct.error as err:
            raise _malformed(err) from None
        self._at = at + 8
        return sec * 1_000_000_000 + nanosec

    def octets(self, size: int) -> bytes:
        """Read ``size`` bytes, unaligned (a string's bytes, a uint8 sequence's)."""
        start = self._at
        end = start + size
        if end > len(self._data):
            raise _malformed(f'{size} bytes at offset {start - HEADER} run past the end')
        self._at = end
        return bytes(self._data[start:end])

    def string(self) -> str:
        """Read a string: its length (counting the NUL, so at least 1), UTF-8 bytes, NUL."""
        data = self._data
        at = self._at + (HEADER - self._at) % 4
        try:
            (size,) = self._order.uint32(data, at)
        except struct.error as err:
            raise _malformed(err) from None
        start = at + 4
        end = start + size
        if size == 0 or end > len(data):
            raise _malformed('bad string length')
        try:
            text = data[start:end - 1].decode('utf-8')
        except UnicodeDecodeError as err:
            raise _malformed(err) from None
        self._at = end
        return text

    def view(self, dtype: str, shape: Tuple[int, ...],
             strides: Optional[Tuple[int, ...]] = None, offset: int = 0) -> np.ndarray:
        """Return a numpy view of the bytes ``offset`` past the position, not moving it.

        ``dtype`` is without its byte order ('f8', 'u4', 'i4': the message's is used);
        ``strides`` as numpy's (None: contiguous). InvalidMessageError if the view would
        reach past the end of the bytes.
        """
        try:
            return np.ndarray(shape, dtype=self._order.prefix + dtype, buffer=self._data,
                              offset=self._at + offset, strides=strides)
        except (TypeError, ValueError) as err:
            raise _malformed(err) from None


class CdrWriter:
    """Append fields to a serialized message, each aligned to its size (at most 8).

    XCDR1, little endian (CDR_LE) unless ``little_endian`` is False, no options.
    """

    def __init__(self, little_endian: bool = True) -> None:
        self._prefix = '<' if little_endian else '>'
        self._parts: List[bytes] = [(CDR_LE if little_endian else CDR_BE) + b'\x00\x00']
        self._size = 0   # bytes after the encapsulation header

    def _put(self, data: bytes, alignment: int) -> None:
        pad = -self._size % alignment
        if pad:
            self._parts.append(bytes(pad))
        self._parts.append(data)
        self._size += pad + len(data)

    def values(self, fmt: str, *values: float) -> None:
        """Write ``values`` of one struct type (``fmt``: 'i', 'I', 'f', 'd' or '?')."""
        self._put(struct.pack(f'{self._prefix}{len(values)}{fmt}', *values),
                  struct.calcsize(fmt))

    def string(self, text: str) -> None:
        """Write a string: its length with the NUL, UTF-8 bytes, NUL."""
        data = text.encode() + b'\0'
        self.values('I', len(data))
        self._put(data, 1)

    def float64_rows(self, rows: np.ndarray) -> None:
        """Write a sequence of structs of float64 fields: the count, then the values."""
        self.values('I', len(rows))
        if len(rows):   # an empty sequence has no padding for its first element
            self._put(np.ascontiguousarray(rows, dtype=self._prefix + 'f8').tobytes(), 8)

    def getvalue(self) -> bytes:
        """Return the serialized message."""
        return b''.join(self._parts)
