"""The failure rule of a campaign: which results rows are failures, and why.

A row fails when its run raised (``error``), or by one of the kinds its campaign's
``failure_when`` names: ``collision`` (a drive step inside Delta), ``not_converged`` (not
converged within the window) or ``deadlock`` (held in Gamma at the end).
"""

from __future__ import annotations

import enum
from typing import Any, Mapping, Sequence, Tuple


class Failure(enum.Enum):
    """Why a run failed; the value is the name in ``failure_when`` ('error': always)."""

    ERROR = 'error'
    COLLISION = 'collision'
    NOT_CONVERGED = 'not_converged'
    DEADLOCK = 'deadlock'

    @property
    def text(self) -> str:
        """Return how a seed file's comment names it."""
        return _TEXT[self]


_TEXT = {Failure.ERROR: 'error', Failure.COLLISION: 'collisions',
         Failure.NOT_CONVERGED: 'not converged', Failure.DEADLOCK: 'deadlocked'}
#: what ``failure_when`` may name (every kind by default)
FAILURE_KINDS: Tuple[str, ...] = tuple(f.value for f in Failure if f is not Failure.ERROR)


def failures(failure_when: Sequence[str], row: Mapping[str, Any]) -> Tuple[Failure, ...]:
    """Return why a results row is a failure under ``failure_when`` (empty: it is not)."""
    found = {
        Failure.ERROR: bool(row.get('error')),
        Failure.COLLISION: (row.get('collisions') or 0) > 0,
        Failure.NOT_CONVERGED: not row.get('converged_in_window'),
        Failure.DEADLOCK: bool(row.get('deadlocked')),
    }
    return tuple(f for f, bad in found.items()
                 if bad and (f is Failure.ERROR or f.value in failure_when))
