"""Tell a continuation of the current Path from a new mission.

A trajectory source may republish its Path: the same one again (a latched topic on
reconnection), a rolling window of a long or periodic trajectory, or a trajectory with a
changed frame. Those continue the mission: the freezing's schedule (the pause accumulated
in ``resume``, a held point) carries over. A different trajectory is a new mission and
starts a new schedule.

The rule, which needs no convention from the publisher: a Path continues the current
reference when their time spans (absolute stamps) overlap and the two agree, within
``tolerance``, in position at every checked common instant. Anything else is a new
mission. A rolling window that arrives after the robot has fallen behind it (the pause
of ``resume`` grew longer than the window) keeps working because the samples still
needed are carried over from the old Path: ``merge_windows``.
"""

from __future__ import annotations

from typing import Tuple

import numpy as np
from vfo_avoid_ros.control.reference_types import Reference

#: positions of the two Paths at common instants must agree within this [m]
CONTINUATION_TOLERANCE = 1e-3
#: common instants compared
CHECKED_INSTANTS = 9

Samples = Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]   # stamps [ns], x, y, theta


def continues(current: Reference, current_start: float, new: Reference, new_start: float,
              tolerance: float = CONTINUATION_TOLERANCE) -> bool:
    """Tell whether ``new`` (time 0 at ``new_start``) continues ``current``.

    True when their absolute time spans overlap and p_d agrees within ``tolerance`` at
    CHECKED_INSTANTS instants spread over the overlap.
    """
    lo = max(current_start, new_start)
    hi = min(current_start + current.duration, new_start + new.duration)
    if not hi >= lo:
        return False
    t = np.linspace(lo, hi, CHECKED_INSTANTS)
    gap = current.positions(t - current_start) - new.positions(t - new_start)
    return bool(np.all(np.hypot(gap[:, 0], gap[:, 1]) <= tolerance))


def merge_windows(old: Samples, new: Samples, keep_from_ns: int) -> Samples:
    """Return ``new`` preceded by the samples of ``old`` from ``keep_from_ns`` on.

    Only old samples stamped before the new window's first one are taken, so the result
    is strictly increasing in time; samples older than ``keep_from_ns`` (the reference
    time the schedule has passed, less a margin) are dropped, which bounds the memory.
    """
    stamps = old[0]
    keep = (stamps >= keep_from_ns) & (stamps < new[0][0])
    return tuple(np.concatenate([o[keep], n]) for o, n in zip(old, new, strict=True))
