"""nodes.after_step: prepared inputs wait for a step's end while steps run, else go at once."""

from __future__ import annotations

from rclpy.clock import Clock, ClockType
from vfo_avoid_ros.nodes.after_step import AfterStep
from vfo_avoid_ros.nodes.timers import OneShots


def _held(h, step_wait: float):
    put = []
    held = AfterStep(OneShots(h.node, Clock(clock_type=ClockType.STEADY_TIME)),
                     lambda: step_wait, lambda kind, prepared: put.append((kind, prepared)))
    return held, put


def test_with_no_step_yet_an_input_goes_in_at_once(h):
    held, put = _held(h, 600.0)
    held.take('obstacles', (b'o', 'result', 1.0))
    assert put == [('obstacles', (b'o', 'result', 1.0))] and held.waiting == []


def test_while_steps_run_inputs_wait_for_the_end_of_the_next_step_in_order(h):
    held, put = _held(h, 600.0)   # steps count as running long after one
    held.end_of_step()
    held.take('reference', (b'r', 1, 1.0))
    held.take('markers', (None, 2, 2.0))
    assert put == [] and [kind for kind, _ in held.waiting] == ['reference', 'markers']
    held.end_of_step()
    assert [kind for kind, _ in put] == ['reference', 'markers'] and held.waiting == []


def test_a_dropped_kind_never_goes_in(h):
    held, put = _held(h, 600.0)
    held.end_of_step()
    held.take('reference', (b'r', 1, 1.0))
    held.take('obstacles', (b'o', 2, 1.0))
    held.drop('reference')
    held.end_of_step()
    assert [kind for kind, _ in put] == ['obstacles']


def test_should_no_step_come_the_timer_puts_the_waiting_inputs_in(h):
    held, put = _held(h, 0.2)
    held.end_of_step()
    held.take('obstacles', (b'o', 2, 1.0))   # within the step wait of the last step
    h.spin_until(lambda: put, what='the overdue input')
    assert [kind for kind, _ in put] == ['obstacles'] and held.waiting == []


def test_a_second_input_waiting_for_a_step_does_not_put_the_first_off(h, monkeypatch):
    armed = []
    held, put = _held(h, 600.0)
    monkeypatch.setattr(held._shots, 'arm', lambda callback, seconds: armed.append(seconds))
    held.end_of_step()
    held.take('reference', (b'r', 1, 1.0))
    held.take('obstacles', (b'o', 2, 1.0))
    assert put == [] and armed == [600.0]   # armed by the first only: not later for it
    held.end_of_step()
    held.take('markers', (None, 3, 2.0))
    assert armed == [600.0, 600.0]          # the first after a step's end arms it again
