"""Shared fixtures: every ROS test gets its own Context and its own DDS domain."""

from __future__ import annotations

import itertools
import os
from typing import Iterator

import pytest

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('MPLBACKEND', 'Agg')

# Domain ids 1..101 plus an offset from the process id, so that parallel pytest processes
# and consecutive tests do not share a DDS domain.
_DOMAINS = itertools.count()


def next_domain_id() -> int:
    """Return a DDS domain id unlikely to be used by another test or process (0..232)."""
    return 1 + (os.getpid() * 7 + next(_DOMAINS)) % 200


@pytest.fixture
def ros_context() -> Iterator[object]:
    """Yield an initialised rclpy Context on a private domain; shut down after the test."""
    rclpy = pytest.importorskip('rclpy')
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx, domain_id=next_domain_id())
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)


@pytest.fixture
def h(ros_context):
    """Yield a nodes_harness.Harness (helper node, executor) on the test's own Context."""
    from nodes_harness import Harness

    harness = Harness(ros_context)
    yield harness
    harness.close()
