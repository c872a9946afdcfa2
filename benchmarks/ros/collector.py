"""The measuring process's garbage collector, kept out of the measured windows.

The probe (benchmarks.ros.probe) and graph_run's listener are nodes in the benchmark's
own process, which by the later parts holds every earlier part's results. A full
(generation 2) collection of that heap stops the process for hundreds of milliseconds
(265-296 ms, seen with gc.callbacks in the probe during the contention part on a busy
machine): the pose source sends nothing and the subscriber takes nothing meanwhile, the
signature of the third-of-a-second pauses that the contention rows showed at the
subscriber, behind the echo floor as behind the controller (issue 25, item 1). A robot's
pose source and command subscriber (ros2_control's controller manager, a C++ drive) have
no such pauses, and the controller's own process freezes its start-up heap
(nodes.runtime.run_node). So each measured run keeps the collector off: the heap is
collected and frozen before it, the collector enabled and the heap unfrozen after.
"""

from __future__ import annotations

import contextlib
import gc
from typing import Iterator


@contextlib.contextmanager
def collector_off() -> Iterator[None]:
    """Collect and freeze the heap, run with no automatic collection, then restore."""
    gc.collect()
    gc.freeze()
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()
        gc.unfreeze()
