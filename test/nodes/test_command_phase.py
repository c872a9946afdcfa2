"""The 'timer' trigger's commands held to a fixed phase of their tick (nodes.command_phase)."""

from __future__ import annotations

from typing import List, Optional

import pytest
from vfo_avoid_ros.nodes import command_phase
from vfo_avoid_ros.nodes.command_phase import CommandPhase

MS = 1_000_000
PERIOD_NS = 22 * MS


class FakeTimer:
    """The two things CommandPhase reads of an rclpy timer."""

    def __init__(self, until_next_ns: Optional[int]) -> None:
        self.until_next_ns = until_next_ns
        self.timer_period_ns = PERIOD_NS

    def time_until_next_call(self) -> Optional[int]:
        return self.until_next_ns


class Clock:
    """A clock that moves only when told to, or when the code under test sleeps."""

    def __init__(self, sleeps: List[float]) -> None:
        self.ns = 1_000 * MS
        self.sleeps = sleeps

    def now(self) -> int:
        return self.ns

    def sleep(self, seconds: float) -> None:
        self.sleeps.append(seconds)
        self.ns += int(round(seconds * 1e9))


@pytest.fixture
def clock(monkeypatch) -> Clock:
    sleeps: List[float] = []
    c = Clock(sleeps)
    monkeypatch.setattr(command_phase.time, 'sleep', c.sleep)
    return c


@pytest.mark.parametrize('late_ms, step_ms', [(0.0, 0.0), (0.3, 0.2), (0.9, 1.4), (0.1, 2.3)])
def test_a_command_goes_out_at_the_phase_whatever_the_dispatch_and_the_step_took(
        clock, late_ms, step_ms):
    due = clock.ns
    clock.ns += int(late_ms * MS)                     # the callback starts late
    timer = FakeTimer(due + PERIOD_NS - clock.ns)     # rcl: the next call one period on
    phase = CommandPhase(timer, clock.now, 0.0025)
    phase.tick()
    clock.ns += int(step_ms * MS)                     # the step
    phase.wait()
    assert clock.ns == due + 2_500_000 and phase.held == 1 and phase.overran == 0


def test_a_command_computed_after_its_phase_goes_out_at_once(clock):
    due = clock.ns
    timer = FakeTimer(PERIOD_NS)
    phase = CommandPhase(timer, clock.now, 0.002)
    phase.tick()
    clock.ns += 3 * MS
    phase.wait()
    assert clock.sleeps == [] and phase.overran == 1 and clock.ns == due + 3 * MS


def test_the_hold_is_at_most_the_phase_even_if_the_timer_looks_ahead(clock):
    """A callback more than a period late waits no longer than the phase.

    rcl skips the missed tick: the next call is due more than a period on.
    """
    timer = FakeTimer(PERIOD_NS + 15 * MS)
    phase = CommandPhase(timer, clock.now, 0.002)
    phase.tick()
    phase.wait()
    assert clock.sleeps == [pytest.approx(0.002)]


def test_the_phase_is_held_to_half_a_period(clock):
    phase = CommandPhase(FakeTimer(PERIOD_NS), clock.now, 0.05)
    start = clock.ns
    phase.tick()
    phase.wait()
    assert clock.ns - start == PERIOD_NS // 2


@pytest.mark.parametrize('value, until_next', [(0.0, PERIOD_NS), (0.002, None)],
                         ids=['phase 0', 'timer cancelled'])
def test_nothing_is_held_without_a_phase_or_a_running_timer(clock, value, until_next):
    phase = CommandPhase(FakeTimer(until_next), clock.now, value)
    phase.tick()
    phase.wait()
    assert clock.sleeps == [] and phase.held == phase.overran == 0


def test_a_wait_without_a_tick_sends_at_once_and_a_tick_is_used_once(clock):
    phase = CommandPhase(FakeTimer(PERIOD_NS), clock.now, 0.002)
    phase.wait()                       # a zero command outside a tick
    phase.tick()
    phase.wait()
    phase.wait()                       # a second publish of the same tick: not held again
    assert len(clock.sleeps) == 1 and phase.held == 1
