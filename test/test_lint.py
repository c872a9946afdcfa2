"""Lint as ament does for Python: 99 columns, single quotes, pyflakes and pycodestyle."""

import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_ruff_clean() -> None:
    result = subprocess.run(
        [sys.executable, '-m', 'ruff', 'check', '--no-cache', str(ROOT)],
        capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr


def test_core_imports_no_rclpy() -> None:
    core = ROOT / 'vfo_avoid_ros' / 'core'
    offenders = [p.name for p in core.glob('*.py')
                 if 'rclpy' in p.read_text() and 'import' in p.read_text()
                 and any(line.lstrip().startswith(('import rclpy', 'from rclpy'))
                         for line in p.read_text().splitlines())]
    assert offenders == []
