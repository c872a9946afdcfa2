"""Reference freezing while the robot is in Gamma (assumption A2) as three modes.

``none``   the reference runs on (experiments 2 and 4).
``jump``   the paper's A2: while p is in Gamma, q_d is held at its value on entry with
           zero derivatives; on leaving, q_d jumps to its value at the current time.
``resume`` held the same way, but the reference clock pauses while held, so on leaving
           the reference continues from where it was suspended: no jump.
"""

from __future__ import annotations

from typing import NamedTuple, Optional

from .params import FREEZE_MODES
from .reference_types import Reference, ReferenceSample


class ScheduledSample(NamedTuple):
    """The reference sample to use now, its reference time and whether it is held."""

    sample: ReferenceSample
    tau: float
    frozen: bool
    finished: bool


class ReferenceSchedule:
    """Maps clock time to the reference q_d as used, following the freeze mode."""

    def __init__(self, reference: Reference, start_time: float = 0.0,
                 mode: str = 'jump') -> None:
        if mode not in FREEZE_MODES:
            raise ValueError(f'freeze mode must be one of {FREEZE_MODES}, got {mode!r}')
        self.reference = reference
        self.start_time = float(start_time)
        self.mode = mode
        self._held: Optional[ReferenceSample] = None
        self._paused = 0.0
        self._last_t: Optional[float] = None

    def reference_time(self, t: float) -> float:
        """The reference's own time tau (clock time minus the paused time in ``resume``)."""
        return t - self.start_time - self._paused

    def hold(self, sample: ReferenceSample) -> None:
        """Replace the held sample (used to move a held reference out of a deadlock)."""
        self._held = sample.at_rest()

    def __call__(self, t: float, in_gamma: bool) -> ScheduledSample:
        """q_d at clock time t, given whether p is in Gamma now."""
        dt = 0.0 if self._last_t is None else max(0.0, t - self._last_t)
        self._last_t = t
        freeze = in_gamma and self.mode != 'none'
        if freeze and self.mode == 'resume' and self._held is not None:
            self._paused += dt
        tau = self.reference_time(t)
        finished = tau >= self.reference.duration
        if not freeze:
            self._held = None
            return ScheduledSample(self.reference.sample(tau), tau, False, finished)
        if self._held is None:
            self._held = self.reference.sample(tau).at_rest()
        return ScheduledSample(self._held, tau, True, finished)
