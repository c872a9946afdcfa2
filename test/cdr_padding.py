"""Serialized Float64MultiArray with chosen padding bytes (a serializer leaves them as is)."""

from __future__ import annotations


def with_padding(data: bytes, fill: int) -> bytes:
    """Return little-endian ``data`` with the padding after each dim label set to ``fill``."""
    out, at = bytearray(data), 8   # the header, then the dims' count
    for _ in range(int.from_bytes(data[4:8], 'little')):
        size = int.from_bytes(data[at:at + 4], 'little')
        end = at + 4 + size
        aligned = end + (-(end - 4) % 4)
        out[end:aligned] = bytes([fill]) * (aligned - end)
        at = aligned + 8   # size, stride
    return bytes(out)
