"""The test suite's DDS domains: never shared with another process of this machine."""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys

import conftest


def test_a_domain_another_process_claimed_is_skipped(tmp_path, monkeypatch):
    monkeypatch.setattr(conftest, '_DOMAIN_LOCKS', tmp_path)
    monkeypatch.setattr(conftest, '_HELD', type(conftest._HELD)())
    # another process holds every domain but one
    free = 17
    holder = subprocess.Popen(
        [sys.executable, '-c',
         'import fcntl, os, sys, time\n'
         f'for d in range(1, {conftest._DOMAIN_COUNT} + 1):\n'
         f'    if d == {free}: continue\n'
         f'    fd = os.open(os.path.join({str(tmp_path)!r}, f"{{d}}.lock"), '
         'os.O_CREAT | os.O_RDWR)\n'
         '    fcntl.flock(fd, fcntl.LOCK_EX)\n'
         'print("held", flush=True)\n'
         'sys.stdin.read()\n'],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == 'held'
        assert conftest.next_domain_id() == free
        # and this process keeps it: a third process cannot take it
        fd = os.open(tmp_path / f'{free}.lock', os.O_RDWR)
        try:
            probe = subprocess.run(
                [sys.executable, '-c',
                 'import fcntl, os\n'
                 f'fd = os.open({str(tmp_path / f"{free}.lock")!r}, os.O_RDWR)\n'
                 'fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)\n'],
                capture_output=True, text=True)
            assert probe.returncode != 0 and 'BlockingIOError' in probe.stderr
        finally:
            os.close(fd)
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    for _, fd in conftest._HELD:
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)
