"""Refused inputs of the controller: counted per kind, the last kept, logged by reason.

A Path or obstacle list is refused above its cap (an error from its header, nodes.
input_caps), when it does not parse or check (InvalidMessageError: a warning once per
reason and period, nodes.log_throttle), or when its preparation failed otherwise (an
error, throttled). A refused input changes nothing in force (nodes.slow_inputs). The
scene checks of an obstacle list already in force that failed are an error, not a
refusal (``answer_failed``).
"""

from __future__ import annotations

from collections import Counter
from typing import Any, Dict, Tuple

from rclpy.node import Node
from vfo_avoid_ros.conversion.messages import InvalidMessageError
from vfo_avoid_ros.nodes.log_throttle import reason_of, ReasonThrottle, ThrottledLog

#: throttle period of the errors of inputs above their caps or failed [s]
THROTTLE = 1.0


class InputRefusals:
    """The refusals of the slow inputs: ``refused`` (per kind) and ``last`` (per kind)."""

    def __init__(self, node: Node, log_period: float) -> None:
        """``log_period``: each reason of a refusal is logged once per period [s]."""
        self._logger = node.get_logger()
        self._log = ThrottledLog(self._logger, ReasonThrottle(log_period))
        # a logger per kind: rclpy throttles per call site and logger
        self._loggers = {kind: self._logger.get_child(kind)
                         for kind in ('reference', 'obstacles')}
        self.refused: Counter = Counter()
        #: the last refused message of each kind (serialized) and why (kept by the caller)
        self.last: Dict[str, Tuple[Any, BaseException]] = {}

    def too_large(self, kind: str, problem: str) -> None:
        """Refuse a 'reference' or 'obstacles' message above its cap (``problem``: why)."""
        self.refused[kind] += 1
        self._loggers[kind].error(f'{kind} refused: {problem}', throttle_duration_sec=THROTTLE)

    def refuse(self, kind: str, err: BaseException) -> None:
        """Refuse an input: invalid (InvalidMessageError) or its preparation failed."""
        self.refused[kind] += 1
        if not isinstance(err, InvalidMessageError):
            self._logger.error(f'{kind} could not be prepared ({err!r}): ignored',
                               throttle_duration_sec=THROTTLE)
            return
        self._log.warning((kind, reason_of(str(err))), f'{kind} refused: {err}')

    def answer_failed(self, kind: str, err: BaseException) -> None:
        """Say the child failed: an input (refused), or the checks of a list in force.

        The child answers kind 'obstacles' with the checks of the list in force, which
        stays in force: not a refusal (nodes.slow_inputs).
        """
        if kind != 'obstacles':
            self.refuse(kind, err)
            return
        self._loggers['obstacles'].error(f'the scene checks of the obstacle list in force '
                                         f'failed ({err!r}); the list stays in force',
                                         throttle_duration_sec=THROTTLE)
