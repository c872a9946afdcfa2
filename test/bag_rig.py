"""Test helper: small MCAP bags written chunk by chunk (for the bag and CLI tests)."""

from __future__ import annotations

from pathlib import Path

from vfo_avoid_ros.bag.writer import BagWriter

#: a serialized std_msgs/Float64MultiArray: CDR header, empty layout, data [0.0]
FLOATS = bytes([0, 1, 0, 0]) + bytes(8) + bytes([1, 0, 0, 0]) + bytes(4) + bytes(8)


def chunked_bag(path: Path, topic: str, messages: int = 30, per_chunk: int = 10) -> Path:
    """Write a closed bag of ``messages`` FLOATS on ``topic``, a chunk every ``per_chunk``."""
    with BagWriter(path) as writer:
        writer.add_topic(topic, 'std_msgs/msg/Float64MultiArray')
        for i in range(messages):
            writer.write(topic, FLOATS, 1000 + i)
            if i % per_chunk == per_chunk - 1:
                writer.flush()
    return path
