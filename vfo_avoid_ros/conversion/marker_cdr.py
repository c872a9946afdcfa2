"""The obstacle markers serialized straight from the obstacle table, without message objects.

``obstacle_markers`` (conversion.messages) makes a geometry_msgs/Point object per disk,
and rclpy's serialization converts each one again: for 10,000 obstacles (20,000 points)
that took the markers' process about 80 ms of CPU per MarkerArray, markers_rate times a
second, beside the machine's other normal processes (the robot's pose source among
them). ``obstacle_markers_cdr`` writes the same bytes as
``serialize_message(obstacle_markers(table, frame_id))``: XCDR1 little endian (the
encapsulation header, then each field aligned to its size counted from the end of that
header, as rmw_fastrtps and rmw_cyclonedds write it), the points as one block of float64
[x, y, z] rows.
"""

from __future__ import annotations

import struct
from typing import List, Tuple

import numpy as np
from vfo_avoid_ros.conversion.messages import disk_groups, DiskGroup
from visualization_msgs.msg import Marker

#: XCDR1, little endian (CDR_LE), no options
ENCAPSULATION = b'\x00\x01\x00\x00'


class CdrWriter:
    """Append fields to a serialized message, each aligned to its size (at most 8)."""

    def __init__(self) -> None:
        self._parts: List[bytes] = [ENCAPSULATION]
        self._size = 0   # bytes after the encapsulation header

    def _put(self, data: bytes, alignment: int) -> None:
        pad = -self._size % alignment
        if pad:
            self._parts.append(bytes(pad))
        self._parts.append(data)
        self._size += pad + len(data)

    def values(self, fmt: str, *values: float) -> None:
        """Write ``values`` of one struct type (``fmt``: 'i', 'I', 'f', 'd' or '?')."""
        self._put(struct.pack(f'<{len(values)}{fmt}', *values), struct.calcsize(fmt))

    def string(self, text: str) -> None:
        """Write a string: its length with the NUL, UTF-8 bytes, NUL."""
        data = text.encode() + b'\0'
        self.values('I', len(data))
        self._put(data, 1)

    def float64_rows(self, rows: np.ndarray) -> None:
        """Write a sequence of structs of float64 fields: the count, then the values."""
        self.values('I', len(rows))
        if len(rows):   # an empty sequence has no padding for its first element
            self._put(np.ascontiguousarray(rows, dtype='<f8').tobytes(), 8)

    def getvalue(self) -> bytes:
        """Return the serialized message."""
        return b''.join(self._parts)


def _marker(w: CdrWriter, frame_id: str, head: Tuple[str, int, int, int],
            scale: Tuple[float, float, float], color: Tuple[float, ...],
            points: np.ndarray) -> None:
    """Write one visualization_msgs/Marker; ``head``: (ns, id, type, action).

    Every field not given is the message's default (orientation w = 1, the rest zero or
    empty), as the markers of ``obstacle_markers`` leave them.
    """
    w.values('i', 0)
    w.values('I', 0)                    # header.stamp 0: the latest transform
    w.string(frame_id)
    w.string(head[0])
    w.values('i', *head[1:])            # id, type, action
    w.values('d', 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)   # pose: position, orientation
    w.values('d', *scale)
    w.values('f', *color)
    w.values('i', 0)
    w.values('I', 0)                    # lifetime
    w.values('?', False)                # frame_locked
    w.float64_rows(points)
    w.values('I', 0)                    # colors
    w.string('')                        # texture_resource
    w.values('i', 0)
    w.values('I', 0)
    w.string('')                        # texture.header
    w.string('')                        # texture.format
    w.values('I', 0)                    # texture.data
    w.values('I', 0)                    # uv_coordinates
    w.string('')                        # text
    w.string('')                        # mesh_resource
    w.string('')                        # mesh_file.filename
    w.values('I', 0)                    # mesh_file.data
    w.values('?', False)                # mesh_use_embedded_materials


def _disk_points(group: DiskGroup) -> np.ndarray:
    """Return the (K, 3) points [x, y, height / 2] of one group's disks."""
    return np.column_stack([group.centres, np.full(len(group.centres), 0.5 * group.height)])


def obstacle_markers_cdr(table: np.ndarray, frame_id: str) -> bytes:
    """Return ``serialize_message(obstacle_markers(table, frame_id))``, written directly."""
    groups = disk_groups(table)
    w = CdrWriter()
    w.values('I', 1 + len(groups))
    _marker(w, frame_id, ('', 0, Marker.ARROW, Marker.DELETEALL), (0.0, 0.0, 0.0),
            (0.0,) * 4, np.zeros((0, 3)))
    for g in groups:
        diameter = 2.0 * float(g.radius)
        _marker(w, frame_id, (g.ns, g.index, Marker.SPHERE_LIST, Marker.ADD),
                (diameter, diameter, g.height), g.color, _disk_points(g))
    return w.getvalue()
