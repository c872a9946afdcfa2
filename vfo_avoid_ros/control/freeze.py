"""Reference freezing while the robot is in Gamma (assumption A2) as three modes.

``none``   the reference runs on (experiments 2 and 4).
``jump``   the paper's A2: while p is in Gamma, q_d is held at its value on entry with
           zero derivatives; on leaving, q_d jumps to its value at the current time.
``resume`` held the same way, but the reference clock pauses while held, so on leaving
           the reference continues from where it was suspended: no jump.

Beyond the paper: with deadlock-free freezing (``control.advance``) the held point is
moved forward out of every zone D, to q_d(tau_f) with tau_f > tau the reference time on
entry, and on release the reference never goes back behind it. How it goes on from there
depends on the mode (``ReferenceSchedule.__call__``): in ``resume`` the reference clock
skips forward to tau_f (the pause shrinks: ``resume`` is a time-shifted p_d by design); in
``jump`` the moved point stays held until p_d(t) reaches it, so q_d is p_d(t) again from
then on and no time offset remains.

Moving zones (``control.moving``): a held point checked outside every D on entry may be
covered later by an obstacle that moves onto it. The rule: with deadlock-free freezing,
while a point is held (frozen, or the moved point of ``jump``) and the zones move, it is
tested again at every step against the zones at that step's time; once some D_i(t),
widened by the margin, holds it, it moves forward along p_d to the first point outside
every D_i(t) (never backwards, the floor moving with it). Without deadlock-free freezing
the paper's A2 holds the point where it was taken.
"""

from __future__ import annotations

from typing import NamedTuple, Optional

from vfo_avoid_ros.config.params import FREEZE_MODES
from vfo_avoid_ros.control.advance import AdvanceOutOfD
from vfo_avoid_ros.control.records import record
from vfo_avoid_ros.control.reference_types import Reference, ReferenceSample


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
        self._held_tau = 0.0                        # reference time of the held point
        self._paused = 0.0
        self._last_t: Optional[float] = None
        self.advance = AdvanceOutOfD()                 # deadlock-free freezing
        self._floor: Optional[float] = None        # reference time of a moved held point

    def reference_time(self, t: float) -> float:
        """Return the reference's own time tau (clock time minus the paused time in ``resume``)."""
        return t - self.start_time - self._paused

    @property
    def moved_point_time(self) -> Optional[float]:
        """Return the reference time of a moved held point not yet passed (None: none)."""
        return self._floor

    @property
    def last_time(self) -> Optional[float]:
        """Return the clock time of the last call (None before the first)."""
        return self._last_t

    @property
    def reached_time(self) -> float:
        """Return the absolute reference time the schedule has reached at its last call.

        start_time + tau of the last call (start_time before the first): where a Path that
        continues this mission must still hold samples.
        """
        clock = self.start_time if self._last_t is None else self._last_t
        return self.start_time + self.reference_time(clock)

    def nominal(self, t: float, scheduled: Optional[ScheduledSample] = None) -> ReferenceSample:
        """Return p_d at clock time t as the user gave it: no freezing, no pause.

        ``scheduled``: the schedule's sample of this step; when it runs (not held) at that
        same reference time it is that very sample, not sampled again.
        """
        tau = t - self.start_time
        if scheduled is not None and not scheduled.frozen and scheduled.tau == tau:
            return scheduled.sample
        return self.reference.sample(tau)

    def peek(self, t: float, frozen: bool) -> ReferenceSample:
        """Return the scheduled reference at clock time t without changing the schedule.

        ``frozen``: whether the schedule holds its point now (the held point is returned).
        """
        if frozen and self._held is not None:
            return self._held
        return self.reference.sample(self.reference_time(t))

    def retarget(self, reference: Reference, start_time: float) -> None:
        """Follow a new (or re-published) reference, keeping the schedule's state.

        The paused time, a held point and a moved-forward point carry over, so a Path
        published again (a rolling window, a changed frame id) neither resets ``resume``'s
        pause nor re-takes the hold in ``jump`` (A2 keeps q_d(t) = q_d(t-)).
        """
        if self._floor is not None:
            self._floor += self.start_time - float(start_time)
        self._held_tau += self.start_time - float(start_time)
        self.reference = reference
        self.start_time = float(start_time)

    def __call__(self, t: float, in_gamma: bool, zones_move: bool = False) -> ScheduledSample:
        """q_d at clock time t, given whether p is in Gamma now.

        ``zones_move``: the obstacles move, so a held point is tested again (``_moved_onto``).
        """
        last, self._last_t = self._last_t, t
        freeze = in_gamma and self.mode != 'none'
        if freeze and self.mode == 'resume' and self._held is not None:
            self._paused += 0.0 if last is None else max(0.0, t - last)   # dt
        tau = self.reference_time(t)
        finished = tau >= self.reference.duration
        if not freeze and self._floor is not None and tau < self._floor:
            if self.mode == 'jump':
                return self._hold_moved_point(tau, finished, zones_move)
            self._paused -= self._floor - tau   # resume: continue from the moved point
            tau = self._floor
        if not freeze:
            self._held = None
            self._floor = None
            return record(ScheduledSample, (self.reference.sample(tau), tau, False,
                                            tau >= self.reference.duration))
        if self._held is None:
            held_tau = self.advance.held_time(self.reference, tau)
            if held_tau > tau:
                self._floor = held_tau
            self._held = self.reference.sample(held_tau).at_rest()
            self._held_tau = held_tau
        elif zones_move:
            self._moved_onto()
        return record(ScheduledSample, (self._held, tau, True, finished))

    def _moved_onto(self) -> None:
        """Move the held point forward when a moving zone D has come to hold it."""
        if self._held is None or not self.advance.inside_d(self._held):
            return
        moved = self.advance.first_outside(self.reference, self._held_tau)
        if moved > self._held_tau:
            self.advance.advances += 1
            self._floor = moved if self._floor is None else max(self._floor, moved)
            self._held_tau = moved
            self._held = self.reference.sample(moved).at_rest()

    def _hold_moved_point(self, tau: float, finished: bool,
                          zones_move: bool = False) -> ScheduledSample:
        """Keep q_d = q_d(tau_f) at rest after release in ``jump`` while tau < tau_f.

        In ``jump`` A2 asks for q_d(t) = p_d(t) outside Gamma: no pause, tau = t - t_0.
        Once the held point has been moved forward to q_d(tau_f) (out of every D), going
        on from tau_f at release would shift the reference by tau_f - tau for the rest of
        the run (the robot would converge to p_d(t + tau_f - tau), never to p_d(t)); going
        back to p_d(tau) would lead it into D again. So the moved point stays held, with
        zero derivatives, until p_d(t) reaches it (tau >= tau_f): from then on q_d(t) =
        p_d(t), continuous in position at the hand-over, and the time offset is zero.
        """
        if self._held is None:
            self._held = self.reference.sample(self._floor).at_rest()
            self._held_tau = self._floor
        elif zones_move:
            self._moved_onto()
        return record(ScheduledSample, (self._held, tau, True, finished))
