"""The caps on the controller's large inputs: refused from their serialized header.

A Path of 1,000,000 poses took the input process more than 40 s and was neither applied
nor refused meanwhile. Above ``max_path_poses`` poses or ``max_obstacles`` rows an input
is refused at once, on the executor's thread, from the counts at the start of its
serialized bytes (conversion.cdr_counts: a few integers read, nothing proportional to
the message's size), before it is compared, copied to the input process or parsed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from vfo_avoid_ros.conversion.cdr_counts import float64_array_length, path_pose_count, ROW
from vfo_avoid_ros.conversion.messages import InvalidMessageError


@dataclass(frozen=True)
class InputCaps:
    """The most poses of a Path and rows of an obstacle list (the node's parameters)."""

    path_poses: int
    obstacles: int


def too_large(kind: str, data: bytes, caps: InputCaps) -> Optional[str]:
    """Say why a serialized input of ``kind`` is above its cap (None: it is not).

    Only 'reference' (nav_msgs/Path) and 'obstacles' (Float64MultiArray rows) are capped;
    a header that cannot be read is refused as well.
    """
    try:
        if kind == 'reference':
            poses = path_pose_count(data)
            if poses > caps.path_poses:
                return (f'a Path of {poses} poses, more than max_path_poses '
                        f'({caps.path_poses}): refused unparsed')
        elif kind == 'obstacles':
            rows = float64_array_length(data) / ROW
            if rows > caps.obstacles:
                return (f'an obstacle list of {rows:g} rows, more than max_obstacles '
                        f'({caps.obstacles}): refused unparsed')
    except InvalidMessageError as err:
        return f'unreadable header ({err})'
    return None
