"""The obstacle markers serialized straight from the obstacle table, without message objects.

``obstacle_markers`` (conversion.messages) makes a geometry_msgs/Point object per disk,
and rclpy's serialization converts each one again: for 10,000 obstacles (20,000 points)
that took the markers' process about 80 ms of CPU per MarkerArray, markers_rate times a
second, beside the machine's other normal processes (the robot's pose source among
them). ``obstacle_markers_cdr`` writes the same bytes as
``serialize_message(obstacle_markers(table, frame_id))`` with a ``conversion.cdr``
writer (XCDR1 little endian), the points as one block of float64 [x, y, z] rows.
"""

from __future__ import annotations

from typing import Tuple

import numpy as np
from vfo_avoid_ros.conversion.cdr import CdrWriter
from vfo_avoid_ros.conversion.messages import disk_groups, DiskGroup
from visualization_msgs.msg import Marker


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
