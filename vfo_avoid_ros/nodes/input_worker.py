"""Slow input handling off the control path: a worker thread, latest wins, atomic swap.

A perception node may republish 10,000 obstacles every frame; a planner a Path of
hundreds of thousands of poses. Parsing, checking (A1, A3, margins) and marker building
then take far longer than a control period. The subscription callback only drops the
message into a slot (a newer message replaces one not yet started: latest wins, work
never queues up); one worker thread prepares it (the controller's ``prepare`` hands it to
a child process, nodes.input_prep); the prepared result is handed to the executor's
thread through a guard condition, where it is applied between two control steps. Until
then the controller keeps running with what it had, and a refused input changes nothing.
"""

from __future__ import annotations

import threading
from typing import Any, Callable, Collection, Dict, Optional, Tuple

from rclpy.node import Node

#: (kind, message) -> prepared result, or raises to refuse (the exception is reported)
Prepare = Callable[[str, Any], Any]
#: (kind, prepared result) -> None, run on the executor's thread
Apply = Callable[[str, Any], None]
#: (kind, exception) -> None, run on the worker thread
Refuse = Callable[[str, BaseException], None]


class InputWorker:
    """One thread that prepares the latest message of each kind; results applied in order."""

    def __init__(self, node: Node, prepare: Prepare, apply: Apply, refuse: Refuse,
                 interrupt: Optional[Callable[[], None]] = None,
                 later: Collection[str] = (), name: str = 'inputs') -> None:
        """``interrupt`` (called by stop) makes a ``prepare`` in progress return or raise.

        ``name``: the thread is called ``<node name>-<name>``.

        ``later``: kinds begun only when no other kind waits (the markers: an input that
        comes meanwhile is not kept waiting behind them).
        """
        self._prepare, self._apply, self._refuse = prepare, apply, refuse
        self._interrupt = interrupt
        self._later = frozenset(later)
        self._cond = threading.Condition()
        self._inbox: Dict[str, Any] = {}
        self._order: list = []
        self._done: list = []
        self._busy: Optional[str] = None   # the kind being prepared
        self._stopping = False
        self.prepared = 0
        self.superseded = 0
        self._guard = node.create_guard_condition(self._apply_done)
        self._thread = threading.Thread(target=self._run, name=f'{node.get_name()}-{name}',
                                        daemon=True)
        self._thread.start()

    def submit(self, kind: str, msg: Any) -> None:
        """Queue ``msg`` for preparation; replaces a message of the same kind not yet begun."""
        with self._cond:
            if kind in self._inbox:
                self.superseded += 1
                self._order.remove(kind)
            self._inbox[kind] = msg
            self._order.append(kind)
            self._cond.notify()

    @property
    def thread_id(self) -> int:
        """Return the native id of the thread (its scheduling can be set by it)."""
        return self._thread.native_id

    @property
    def waiting(self) -> bool:
        """Tell whether a message waits to be begun."""
        with self._cond:
            return bool(self._inbox)

    @property
    def idle(self) -> bool:
        """Tell whether nothing is waiting, being prepared or waiting to be applied."""
        with self._cond:
            return not (self._inbox or self._busy or self._done)

    def pending(self, kind: str) -> bool:
        """Tell whether a message of ``kind`` waits, is being prepared or waits to be applied."""
        with self._cond:
            return (kind in self._inbox or self._busy == kind
                    or any(done == kind for done, _ in self._done))

    def _next(self) -> Optional[Tuple[str, Any]]:
        with self._cond:
            while not self._inbox and not self._stopping:
                self._cond.wait()
            if self._stopping:
                return None
            kind = next((k for k in self._order if k not in self._later), self._order[0])
            self._order.remove(kind)
            self._busy = kind
            return kind, self._inbox.pop(kind)

    def _run(self) -> None:
        while True:
            item = self._next()
            if item is None:
                return
            kind, msg = item
            try:
                result = self._prepare(kind, msg)
            except Exception as err:  # any failure refuses this input, and only it
                with self._cond:
                    self._busy = None
                    if self._stopping:
                        return   # interrupted by stop(): nothing to report
                self._refuse(kind, err)
                continue
            with self._cond:
                self._done.append((kind, result))
                self._busy = None
                self.prepared += 1
            self._guard.trigger()

    def _apply_done(self) -> None:
        with self._cond:
            done, self._done = self._done, []
        for kind, result in done:
            self._apply(kind, result)

    def stop(self) -> None:
        """Stop the thread (what is pending is dropped)."""
        with self._cond:
            self._stopping = True
            self._cond.notify()
        if self._interrupt is not None:
            self._interrupt()
        self._thread.join(timeout=5.0)
