"""Lint as ament does (the real ament_flake8), the layering contracts, and ruff."""

import pathlib
import re
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(sys.executable).parent
#: what ament_flake8 checks in an ament_python package: the package, tests, scripts
LINTED = ('vfo_avoid_ros', 'test', 'benchmarks', 'setup.py', 'launch')


def _tool(name: str) -> str:
    path = BIN / name
    if path.exists():
        return str(path)
    found = shutil.which(name)
    if found is None:
        pytest.fail(f'{name} is not installed (requirements.txt pins it)')
    return found


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(args, capture_output=True, text=True, cwd=ROOT)


def test_ament_flake8_clean() -> None:
    """ament_flake8 with ament's own configuration, as ``colcon test`` runs it."""
    targets = [t for t in LINTED if (ROOT / t).exists()]
    result = _run(_tool('ament_flake8'), *targets)
    assert result.returncode == 0, result.stdout[-20000:] + result.stderr


def test_import_contracts_kept() -> None:
    """.importlinter: the rooms import downward only; no ROS below the conversion layer."""
    result = _run(_tool('lint-imports'), '--config', str(ROOT / '.importlinter'),
                  '--no-cache')
    assert result.returncode == 0, result.stdout + result.stderr
    counts = re.search(r'Contracts: (\d+) kept, (\d+) broken', result.stdout)
    assert counts is not None, result.stdout
    declared = len(re.findall(r'^\[importlinter:contract:', (ROOT / '.importlinter').read_text(),
                              re.M))
    assert (int(counts[1]), int(counts[2])) == (declared, 0), result.stdout


def test_ruff_clean() -> None:
    result = _run(sys.executable, '-m', 'ruff', 'check', '--no-cache', str(ROOT))
    assert result.returncode == 0, result.stdout + result.stderr
