"""The time from a Path's or obstacle list's arrival to its being in force (issue 25).

Kept per kind for the last one put in force, with the stages it went through (nodes.
input_prep.Stages: queued, parsed, ..., swap), logged at debug level and reported in
/diagnostics (nodes.controller_diagnostics) as '<kind>_in_force_s' and
'<kind>_in_force_stages'.
"""

from __future__ import annotations

import math
from typing import Any, Dict

from vfo_avoid_ros.nodes.input_prep import Stages, stages_text

#: the kinds whose time to in force is kept
KINDS = ('reference', 'obstacles')


class InForceTimes:
    """``seconds`` [s] and ``stages`` ({stage: s}) of the last input of each kind."""

    def __init__(self, logger: Any) -> None:
        """``logger``: the node's (a child per kind says each time at debug level)."""
        self._loggers = {kind: logger.get_child(kind) for kind in KINDS}
        self.seconds: Dict[str, float] = {}
        self.stages: Dict[str, Dict[str, float]] = {}

    def note(self, kind: str, stages: Stages) -> None:
        """Close the 'swap' stage of an input of ``kind`` just put in force, and keep it."""
        stages.mark('swap')
        self.seconds[kind] = sum(stages.seconds.values())
        self.stages[kind] = stages.seconds
        self._loggers[kind].debug(f'in force {1e3 * self.seconds[kind]:.1f} ms after '
                                  f'arrival: {stages.text()}')

    def values(self) -> Dict[str, Any]:
        """Return, per kind, '<kind>_in_force_s' (nan: none yet) and '<kind>_in_force_stages'."""
        out: Dict[str, Any] = {}
        for kind in KINDS:
            out[f'{kind}_in_force_s'] = self.seconds.get(kind, math.nan)
            out[f'{kind}_in_force_stages'] = stages_text(self.stages.get(kind, {}))
        return out
