"""nodes.after_step: prepared inputs go in within a step's slack, else after the next step."""

from __future__ import annotations

from rclpy.clock import Clock, ClockType
from vfo_avoid_ros.nodes.after_step import AfterStep, SLACK, STEP_WAIT
from vfo_avoid_ros.nodes.timers import OneShots


class Steady:
    """A steady time that moves only when told [s]."""

    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def _held(h, period: float, now: Steady):
    put = []
    held = AfterStep(OneShots(h.node, Clock(clock_type=ClockType.STEADY_TIME)),
                     lambda: period, lambda kind, prepared: put.append((kind, prepared)), now)
    return held, put


def _late_in_the_period(held: AfterStep, now: Steady, period: float) -> None:
    """End a step, then move the time past its slack (steps still run)."""
    held.end_of_step()
    now.t += 0.5 * (SLACK + STEP_WAIT) * period


def test_with_no_step_yet_an_input_goes_in_at_once(h):
    held, put = _held(h, 400.0, Steady())
    held.take('obstacles', (b'o', 'result', 1.0))
    assert put == [('obstacles', (b'o', 'result', 1.0))] and held.waiting == []


def test_in_the_slack_after_a_step_an_input_goes_in_at_once(h):
    now = Steady()
    held, put = _held(h, 400.0, now)
    held.end_of_step()
    now.t += 0.9 * SLACK * 400.0   # the next step is still more than a half period away
    held.take('reference', (b'r', 1, 1.0))
    assert [kind for kind, _ in put] == ['reference'] and held.waiting == []


def test_late_in_the_period_inputs_wait_for_the_end_of_the_next_step_in_order(h):
    now = Steady()
    held, put = _held(h, 400.0, now)
    _late_in_the_period(held, now, 400.0)
    held.take('reference', (b'r', 1, 1.0))
    held.take('markers', (None, 2, 2.0))
    assert put == [] and [kind for kind, _ in held.waiting] == ['reference', 'markers']
    held.end_of_step()
    assert [kind for kind, _ in put] == ['reference', 'markers'] and held.waiting == []


def test_once_steps_stopped_an_input_goes_in_at_once(h):
    now = Steady()
    held, put = _held(h, 400.0, now)
    held.end_of_step()
    now.t += 1.01 * STEP_WAIT * 400.0   # no step for the step wait: none to wait for
    held.take('obstacles', (b'o', 2, 1.0))
    assert [kind for kind, _ in put] == ['obstacles']


def test_a_dropped_kind_never_goes_in(h):
    now = Steady()
    held, put = _held(h, 400.0, now)
    _late_in_the_period(held, now, 400.0)
    held.take('reference', (b'r', 1, 1.0))
    held.take('obstacles', (b'o', 2, 1.0))
    held.drop('reference')
    held.end_of_step()
    assert [kind for kind, _ in put] == ['obstacles']


def test_should_no_step_come_the_timer_puts_the_waiting_inputs_in(h):
    now = Steady()
    held, put = _held(h, 0.1, now)
    _late_in_the_period(held, now, 0.1)
    held.take('obstacles', (b'o', 2, 1.0))   # within the step wait of the last step
    assert put == []
    now.t += STEP_WAIT * 0.1   # past the step wait: no step came
    h.spin_until(lambda: put, what='the overdue input')
    assert [kind for kind, _ in put] == ['obstacles'] and held.waiting == []


def test_the_overdue_check_goes_by_the_steps_time_not_the_timer_alone(h):
    """The timer woke while the steps' time says steps still run: it waits again.

    (A busy machine can hold a step back longer than the timer's wait; the steps' ends
    are what count, on one steady time.)
    """
    now = Steady()
    held, put = _held(h, 0.1, now)
    _late_in_the_period(held, now, 0.1)
    held.take('obstacles', (b'o', 2, 1.0))
    h.spin_for(1.0)   # the timer fired several times over; the steps' time stood still
    assert put == [] and [kind for kind, _ in held.waiting] == ['obstacles']
    assert held._shots.armed(held._overdue)
    held.end_of_step()
    assert [kind for kind, _ in put] == ['obstacles'] and not held.waiting


def test_a_second_input_waiting_for_a_step_does_not_put_the_first_off(h, monkeypatch):
    armed = []
    now = Steady()
    held, put = _held(h, 400.0, now)
    monkeypatch.setattr(held._shots, 'arm', lambda callback, seconds: armed.append(seconds))
    _late_in_the_period(held, now, 400.0)
    held.take('reference', (b'r', 1, 1.0))
    held.take('obstacles', (b'o', 2, 1.0))
    wait = STEP_WAIT * 400.0 - 0.5 * (SLACK + STEP_WAIT) * 400.0   # from the step's end
    assert put == [] and armed == [wait]   # armed by the first only: not later for it
    _late_in_the_period(held, now, 400.0)
    held.take('markers', (None, 3, 2.0))
    assert armed == [wait, wait]          # the first after a step's end arms it again


def test_holds_tells_which_kinds_wait_for_a_step(h):
    now = Steady()
    held, _ = _held(h, 400.0, now)
    _late_in_the_period(held, now, 400.0)
    held.take('obstacles', (b'o', 2, 1.0))
    assert held.holds('obstacles') and not held.holds('reference')
    held.end_of_step()
    assert not held.holds('obstacles')
