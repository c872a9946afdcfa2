"""Subscriptions that the executor never wakes for: their owner takes the messages itself.

The 'timer' trigger steps on its own clock with the latest pose. A pose subscription with
a callback would wake the executor once per pose only to store it, a second wake per
period beside the tick's (each costs a few hundred microseconds of Python in rclpy's
executor). In a PolledGroup the subscription stays out of the executor's wait set (rclpy
waits only on entities whose callback group can execute), DDS keeps the messages in its
history (the subscription's QoS depth), and the tick takes what came since the last one
with ``take_all``. Each message carries its reception time from the message info, so
staleness is judged from when the pose came, not from when it was taken.
"""

from __future__ import annotations

import time
from typing import Any, Iterator, Tuple

from rclpy.callback_groups import CallbackGroup
from rclpy.exceptions import InvalidHandle
from rclpy.subscription import Subscription


class PolledGroup(CallbackGroup):
    """A callback group whose entities no executor waits on or runs."""

    def can_execute(self, entity: Any) -> bool:
        """Never: the executor leaves the entity out of its wait set."""
        return False

    def beginning_execution(self, entity: Any) -> bool:
        """Never: nothing of this group is run by an executor."""
        return False

    def ending_execution(self, entity: Any) -> None:
        """Nothing began."""


def take_all(subscription: Subscription) -> Iterator[Tuple[Any, int]]:
    """Take the messages waiting in ``subscription``, oldest first, with their reception time.

    Yield (message, reception time [ns, system clock]); the reception time is 0 where the
    middleware does not give one. Nothing is yielded once the subscription is destroyed.
    """
    while True:
        try:
            with subscription.handle:
                taken = subscription.handle.take_message(subscription.msg_type,
                                                         subscription.raw)
        except InvalidHandle:   # the subscription was destroyed
            return
        if taken is None:
            return
        msg, info = taken
        yield msg, int(info.get('received_timestamp', 0))


def monotonic_of(system_ns: int) -> float:
    """Return time.monotonic() at the system time ``system_ns`` (0: now) [s]."""
    now = time.monotonic()
    if system_ns <= 0:
        return now
    return now - max(0, time.time_ns() - system_ns) * 1e-9
