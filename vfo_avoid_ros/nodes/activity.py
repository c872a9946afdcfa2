"""What the controller node was doing between two commands: for a stall's log line.

A gap between fresh commands longer than two periods is logged once (throttled) with the
time the node spent in each ``Activity`` since the command before it: the control step,
an input swap, the markers, a garbage collection (``gc.callbacks``), the diagnostics. The
rest of the gap is time the node's thread did not run its own code (waiting for a pose,
or kept off the CPU or the interpreter lock by others).
"""

from __future__ import annotations

from contextlib import contextmanager
import enum
import gc
import time
from typing import Any, Dict, Iterator, Optional


class Activity(enum.Enum):
    """What the node's code was busy with."""

    STEP = 'step'
    INPUT_SWAP = 'input swap'
    MARKERS = 'markers'
    GC = 'garbage collection'
    DIAGNOSTICS = 'diagnostics'


class ActivityLog:
    """Time spent per Activity since the last ``reset``, on the steady clock."""

    def __init__(self) -> None:
        self._spent: Dict[Activity, float] = {}
        self._gc_start: Optional[float] = None
        self._watching = False

    @contextmanager
    def doing(self, activity: Activity) -> Iterator[None]:
        """Count the time of the ``with`` body as ``activity``."""
        start = time.monotonic()
        try:
            yield
        finally:
            self.add(activity, time.monotonic() - start)

    def add(self, activity: Activity, seconds: float) -> None:
        """Count ``seconds`` spent in ``activity``."""
        self._spent[activity] = self._spent.get(activity, 0.0) + seconds

    def reset(self) -> None:
        """Start counting anew (a fresh command went out)."""
        self._spent.clear()

    def spent(self) -> Dict[Activity, float]:
        """Return the seconds spent per activity since the last reset."""
        return dict(self._spent)

    def describe(self, gap: float) -> str:
        """Word what the node did during a gap of ``gap`` seconds (ms per activity)."""
        busy = sum(self._spent.values())
        parts = [f'{a.value} {s * 1e3:.1f} ms' for a, s in
                 sorted(self._spent.items(), key=lambda kv: -kv[1])]
        parts.append(f'outside the node code {max(0.0, gap - busy) * 1e3:.1f} ms')
        return ', '.join(parts)

    # -- garbage collections ------------------------------------------------------------
    def watch_gc(self) -> None:
        """Count the interpreter's garbage collections as Activity.GC."""
        if not self._watching:
            gc.callbacks.append(self._on_gc)
            self._watching = True

    def unwatch_gc(self) -> None:
        """Stop counting garbage collections."""
        if self._watching:
            gc.callbacks.remove(self._on_gc)
            self._watching = False

    def _on_gc(self, phase: str, _info: Dict[str, Any]) -> None:
        if phase == 'start':
            self._gc_start = time.monotonic()
        elif self._gc_start is not None:
            self.add(Activity.GC, time.monotonic() - self._gc_start)
            self._gc_start = None
