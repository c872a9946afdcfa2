"""A colcon build of this package in a temporary workspace, and the shell of its install."""

from __future__ import annotations

import os
from pathlib import Path
import shutil
import subprocess
import sys
from typing import Dict, NamedTuple

ROOT = Path(__file__).resolve().parents[1]
#: the venv's bin: colcon, ros2 and the Python that runs the tests
BIN = Path(sys.executable).parent
PACKAGE = 'vfo_avoid_ros'
#: what the copy of the source tree leaves out
IGNORED = ('.venv', '.git', 'runs', 'build', 'install', 'log', '__pycache__', '*.egg-info')
NO_COLCON = 'colcon is not installed in this environment'


def have_colcon() -> bool:
    """Tell whether the test environment can run colcon."""
    return shutil.which('colcon', path=str(BIN)) is not None


class Install(NamedTuple):
    """A built workspace."""

    ws: Path
    prefix: Path            # install/vfo_avoid_ros
    site: Path              # its site-packages
    env: Dict[str, str]     # what ran colcon: the venv's bin first on PATH

    @property
    def share(self) -> Path:
        return self.prefix / 'share' / PACKAGE


def build(ws: Path) -> Install:
    """Copy the source tree to ``ws/src`` and colcon build it (fail with colcon's output)."""
    shutil.copytree(ROOT, ws / 'src' / PACKAGE, ignore=shutil.ignore_patterns(*IGNORED))
    env = dict(os.environ, PATH=f'{BIN}:{os.environ["PATH"]}')
    result = subprocess.run([str(BIN / 'colcon'), 'build', '--packages-select', PACKAGE],
                            cwd=ws, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    prefix = ws / 'install' / PACKAGE
    return Install(ws, prefix, next(prefix.glob('lib/python3*/site-packages')), env)


def sourced_env(install: Install, **extra: str) -> Dict[str, str]:
    """Return the environment of a shell that sourced ``install/setup.bash``, plus ``extra``."""
    setup = install.ws / 'install' / 'setup.bash'
    out = subprocess.run(['bash', '-c', f'source "{setup}" && env -0'], env=install.env,
                         capture_output=True, check=True, timeout=60).stdout.decode()
    env = dict(item.split('=', 1) for item in out.split('\0') if '=' in item)
    env.update(extra)
    return env
