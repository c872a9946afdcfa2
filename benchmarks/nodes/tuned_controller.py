"""The controller node with the GC and GIL settings proposed for it: an experiment.

``python -m benchmarks.nodes.tuned_controller --ros-args ...`` runs what
``python -m vfo_avoid_ros.nodes.controller --ros-args ...`` runs, with two changes made
here, outside the package, so that benchmarks.ros (``--tuned-controller``) can measure
them side by side with the node as it is:

* ``gc.freeze()`` once the node is built: the start-up heap (modules, numpy, scipy,
  rclpy: ~100,000 objects) leaves the cyclic collector. A full collection, triggered by
  any thread's allocations (the input worker's 20,000 marker Points, a Path's poses),
  holds the GIL over the whole heap: ~90 ms on the shared 2-core machine, during which
  the control thread cannot run. After the freeze it scans only what was made since.
* ``sys.setswitchinterval(0.0005)``: a thread holding the GIL is asked to drop it after
  0.5 ms instead of 5 ms, so the control thread waits less at each hand-over while the
  worker prepares an input in Python.

Both were measured better and adopted by the package since (nodes.runtime.run_node
freezes the heap once a node is built; the controller's main sets the switch interval),
so the node run here is the package's one. What this script still adds, for experiments:
VFO_TUNED_SWITCH=<s> sets another switch interval (0.005 is Python's default), and
VFO_TUNED_GC_REPORT=<file> writes the collector's pauses (count, total, p99 and max per
generation, wall and CPU) there at exit. VFO_TUNED_FREEZE=0 only skips this script's own
freeze: run_node's stays.

Run: python -m benchmarks.nodes.tuned_controller --ros-args [--params-file F] [-p ...]
"""

from __future__ import annotations

import gc
import json
import os
from pathlib import Path
import sys
import time
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
from vfo_avoid_ros.nodes.controller import ControllerNode
from vfo_avoid_ros.nodes.runtime import run_node

#: seconds a thread may hold the GIL before it is asked to let another run (default 5 ms)
SWITCH_INTERVAL = 0.0005


class GcPauses:
    """Durations of the cyclic collector's runs by generation: wall and the thread's CPU."""

    def __init__(self) -> None:
        self.pauses: Dict[int, List[Tuple[float, float]]] = {0: [], 1: [], 2: []}
        self._start = (0.0, 0.0)

    def __call__(self, phase: str, info: Dict[str, Any]) -> None:
        if phase == 'start':
            self._start = (time.perf_counter(), time.thread_time())
        else:
            self.pauses[info['generation']].append(
                (time.perf_counter() - self._start[0], time.thread_time() - self._start[1]))

    def report(self) -> Dict[str, Any]:
        """Return count, total, p99 and max [ms] of the pauses of each generation."""
        out = {}
        for generation, pauses in self.pauses.items():
            ms = np.asarray(pauses).reshape(-1, 2) * 1e3
            entry: Dict[str, Any] = {'count': len(pauses)}
            for column, kind in ((0, 'wall'), (1, 'cpu')):
                v = ms[:, column]
                entry.update({f'{kind}_total_ms': round(float(v.sum()), 3),
                              f'{kind}_p99_ms': round(float(np.percentile(v, 99)), 3)
                              if v.size else None,
                              f'{kind}_max_ms': round(float(v.max()), 3) if v.size else None})
            out[f'gen{generation}'] = entry
        return out


def _frozen_node() -> ControllerNode:
    node = ControllerNode()
    if os.environ.get('VFO_TUNED_FREEZE', '1') != '0':
        gc.collect()
        gc.freeze()
    return node


def main(args: Optional[List[str]] = None) -> int:
    """Run the controller node with the start-up heap frozen and a short switch interval."""
    switch = float(os.environ.get('VFO_TUNED_SWITCH', SWITCH_INTERVAL))
    sys.setswitchinterval(switch)
    report = os.environ.get('VFO_TUNED_GC_REPORT')
    pauses = GcPauses()
    if report:
        gc.callbacks.append(pauses)
    status = run_node(_frozen_node, args)
    if report:
        gc.callbacks.remove(pauses)
        Path(report).write_text(json.dumps({
            'freeze': os.environ.get('VFO_TUNED_FREEZE', '1') != '0',
            'switch_interval_s': switch, **pauses.report()}, indent=2) + '\n')
    return status


if __name__ == '__main__':
    raise SystemExit(main())
