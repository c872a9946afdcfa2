"""realtime_priority as a non-root user: granted within an rtprio limit, refused without one.

What docs/parameters.md says of ``realtime_priority`` ("needs CAP_SYS_NICE or an rtprio
limit (limits.conf)"), tried in a child process that sets RLIMIT_RTPRIO as limits.conf
would (where this process may raise it) and then drops to the unprivileged user nobody
before asking, through
nodes.runtime.realtime_priority as the controller does. Needs root to drop from (skips
otherwise).
"""

from __future__ import annotations

import os
import pwd
import resource
import subprocess
import sys

import pytest
from vfo_avoid_ros.config.nodes import REALTIME_PRIORITY

CHILD = """
import os, resource, sys
from vfo_avoid_ros.nodes.runtime import realtime_priority
limit, uid, gid = (int(a) for a in sys.argv[1:4])
resource.setrlimit(resource.RLIMIT_RTPRIO, (limit, limit))
os.setgroups([])
os.setresgid(gid, gid, gid)
os.setresuid(uid, uid, uid)
refused = realtime_priority(int(sys.argv[4]))
fifo = os.sched_getscheduler(0) & ~getattr(os, 'SCHED_RESET_ON_FORK', 0) == os.SCHED_FIFO
print(os.geteuid(), fifo, refused)
"""


def _nobody() -> pwd.struct_passwd:
    if os.geteuid() != 0:
        pytest.skip('needs root to drop to an unprivileged user')
    if not hasattr(os, 'SCHED_FIFO'):
        pytest.skip('no SCHED_FIFO on this platform')
    try:
        return pwd.getpwnam('nobody')
    except KeyError:
        pytest.skip('no user nobody')


def _ask_as_nobody(limit: int) -> tuple:
    user = _nobody()
    done = subprocess.run([sys.executable, '-c', CHILD, str(limit), str(user.pw_uid),
                           str(user.pw_gid), str(REALTIME_PRIORITY)],
                          capture_output=True, text=True, timeout=120, check=True)
    uid, fifo, refused = done.stdout.split(maxsplit=2)
    return int(uid), fifo == 'True', refused.strip()


def test_an_unprivileged_user_with_an_rtprio_limit_gets_sched_fifo():
    hard = resource.getrlimit(resource.RLIMIT_RTPRIO)[1]
    if hard != resource.RLIM_INFINITY and hard < REALTIME_PRIORITY + 10:
        pytest.skip(f'the rtprio hard limit here is {hard} and cannot be raised '
                    '(no CAP_SYS_RESOURCE, as in a container)')
    uid, fifo, refused = _ask_as_nobody(REALTIME_PRIORITY + 10)
    assert uid != 0
    assert fifo and refused == 'None'


def test_an_unprivileged_user_without_an_rtprio_limit_is_refused_with_the_reason():
    uid, fifo, refused = _ask_as_nobody(0)
    assert uid != 0
    assert not fifo and 'Operation not permitted' in refused
