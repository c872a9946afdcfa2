"""Shared fixtures: every ROS test gets its own Context and its own DDS domain."""

from __future__ import annotations

import collections
import fcntl
import itertools
import os
import pathlib
import tempfile
from typing import Deque, Iterator, Tuple

import pytest

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('MPLBACKEND', 'Agg')

# Domain ids 1..200, starting from an offset of the process id, each claimed with a lock
# file so that pytest processes running at the same time on this machine (another
# checkout's suite, a CI run beside a developer's) never share a DDS domain: with
# ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST every process of the machine on a domain meets.
_DOMAINS = itertools.count()
_DOMAIN_COUNT = 200
_DOMAIN_LOCKS = pathlib.Path(tempfile.gettempdir()) / 'vfo_avoid_ros_test_domains'
#: domains this process keeps claimed: the newest few (a test uses one to three at once)
_HELD: Deque[Tuple[int, int]] = collections.deque()
_HOLD = 8


def _claim(domain: int) -> bool:
    """Take the lock of ``domain`` for this process; False if another process holds it."""
    fd = os.open(_DOMAIN_LOCKS / f'{domain}.lock', os.O_CREAT | os.O_RDWR, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return False
    _HELD.append((domain, fd))
    while len(_HELD) > _HOLD:
        _, old = _HELD.popleft()
        fcntl.flock(old, fcntl.LOCK_UN)
        os.close(old)
    return True


def next_domain_id() -> int:
    """Return a DDS domain id (1..200) no other process of this machine is testing on."""
    _DOMAIN_LOCKS.mkdir(exist_ok=True)
    start = os.getpid() * 7 + next(_DOMAINS)
    for k in range(_DOMAIN_COUNT):
        domain = 1 + (start + k) % _DOMAIN_COUNT
        if domain not in {d for d, _ in _HELD} and _claim(domain):
            return domain
    raise RuntimeError(f'every test domain in {_DOMAIN_LOCKS} is claimed by other processes')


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
