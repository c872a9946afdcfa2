"""nodes.polled: subscriptions the executor never runs, taken by their owner."""

from __future__ import annotations

import time

from nodes_harness import EVERY_MESSAGE
from std_msgs.msg import Float64MultiArray
from vfo_avoid_ros.nodes.polled import monotonic_of, PolledGroup, take_all


def test_polled_messages_are_never_dispatched_and_are_taken_oldest_first(h):
    dispatched = []
    sub = h.node.create_subscription(Float64MultiArray, 'polled', dispatched.append,
                                     EVERY_MESSAGE, callback_group=PolledGroup())
    pub = h.publisher(Float64MultiArray, 'polled')
    h.spin_until(lambda: h.matched(pub) and h.matched(sub), what='discovery')
    before_ns = time.time_ns()
    for k in range(5):
        pub.publish(Float64MultiArray(data=[float(k)]))
    taken = []
    # the executor spins (a waiting message would be dispatched if it waited on it)
    h.spin_until(lambda: taken.extend(take_all(sub)) or len(taken) >= 5, what='5 messages')
    h.spin_for(0.2)
    assert not dispatched
    assert [msg.data[0] for msg, _ in taken] == [0.0, 1.0, 2.0, 3.0, 4.0]
    received = [ns for _, ns in taken]
    assert received == sorted(received)
    assert before_ns <= received[0] and received[-1] <= time.time_ns()
    assert list(take_all(sub)) == []   # all taken


def test_a_destroyed_subscription_yields_nothing(h):
    sub = h.node.create_subscription(Float64MultiArray, 'gone', lambda _msg: None,
                                     EVERY_MESSAGE, callback_group=PolledGroup())
    h.node.destroy_subscription(sub)
    assert list(take_all(sub)) == []


def test_a_polled_group_lets_no_executor_run_its_entities():
    group = PolledGroup()
    assert not group.can_execute(object())
    assert not group.beginning_execution(object())


def test_monotonic_of_a_system_time_is_that_long_before_now():
    m0 = time.monotonic()
    at = monotonic_of(time.time_ns() - 500_000_000)
    m1 = time.monotonic()
    # the two clocks run at the same rate: 0.5 s before the call, give or take a clock tick
    assert m0 - 0.5 - 1e-3 <= at <= m1 - 0.5 + 1e-3
    m0 = time.monotonic()
    assert m0 <= monotonic_of(0) <= time.monotonic()                    # unknown: now
    assert m0 <= monotonic_of(time.time_ns() + 10**9) <= time.monotonic()  # ahead: now
