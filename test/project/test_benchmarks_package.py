"""The benchmarks are a package: its own modules and the installed package, nothing else.

No module of benchmarks/ imports a test module or edits sys.path, and every one imports
as ``benchmarks.<module>`` (what ``python -m benchmarks.<module>`` runs). The one helper
for a run's processes starts, checks and stops them.
"""

import ast
import importlib
import importlib.util
import pathlib
import sys
from typing import Iterator, Tuple

from benchmarks.ros.processes import Processes
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BENCH = ROOT / 'benchmarks'
MODULES = sorted(BENCH.rglob('*.py'))
#: where installed distributions live (a venv may sit inside the tree)
INSTALLED = pathlib.Path(sys.prefix).resolve()


def _module(path: pathlib.Path) -> str:
    parts = path.relative_to(ROOT).with_suffix('').parts
    return '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)


def _imports(path: pathlib.Path) -> Iterator[Tuple[int, str]]:
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            yield from ((node.lineno, alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level:
            yield node.lineno, node.module


@pytest.mark.parametrize('path', MODULES, ids=_module)
def test_imports_only_the_package_its_own_modules_and_installed_libraries(path) -> None:
    for line, name in _imports(path):
        top = name.split('.')[0]
        if top in sys.stdlib_module_names or top in ('vfo_avoid_ros', 'benchmarks'):
            continue
        spec = importlib.util.find_spec(top)
        assert spec is not None, f'{path.name}:{line} imports {name}, which is not installed'
        origin = pathlib.Path(spec.origin or next(iter(spec.submodule_search_locations)))
        where = origin.resolve().parents
        assert ROOT not in where or INSTALLED in where, (
            f'{path.name}:{line} imports {name} from the tree ({origin}), not a package')


@pytest.mark.parametrize('path', MODULES, ids=_module)
def test_no_sys_path_edits(path) -> None:
    assert 'sys.path' not in path.read_text()


@pytest.mark.parametrize('path', MODULES, ids=_module)
def test_every_module_imports_as_part_of_the_package(path) -> None:
    importlib.import_module(_module(path))


def test_the_results_are_in_one_folder() -> None:
    assert not list(BENCH.glob('*.json'))
    assert (BENCH / 'results' / 'ros.json').exists()
    assert (BENCH / 'results' / 'before').is_dir()


PYTHON = sys.executable


def test_processes_checks_and_stops_every_process(tmp_path) -> None:
    with Processes({}, tmp_path) as procs:
        sleeper = procs.start('sleeper', [PYTHON, '-c', 'import time; time.sleep(60)'])
        quitter = procs.start('quitter', [PYTHON, '-c', 'print("bye"); raise SystemExit(3)'])
        quitter.proc.wait(timeout=30)
        with pytest.raises(RuntimeError, match='quitter exited with 3:\nbye'):
            procs.check()
        assert sleeper.proc.poll() is None
    assert sleeper.proc.poll() is not None           # stopped on leaving the block
    assert procs.exit_codes() == {'sleeper': sleeper.proc.returncode, 'quitter': 3}


def test_processes_adds_each_output_to_a_timeout(tmp_path) -> None:
    with Processes({}, tmp_path) as procs:
        talker = procs.start('talker', [PYTHON, '-c', 'print("still starting")'])
        talker.proc.wait(timeout=30)
        with pytest.raises(TimeoutError, match='--- talker:\nstill starting'):
            with procs.logs_on_timeout():
                raise TimeoutError('no answer')


def test_a_measured_run_keeps_the_collector_off_and_restores_it() -> None:
    """The probe's own process: no collection pauses the pose source or the subscriber."""
    import gc

    from benchmarks.ros.collector import collector_off

    assert gc.isenabled()
    kept = [[k] for k in range(1000)]   # the heap of earlier parts
    collections = []

    def noted(phase, info):
        if phase == 'start':
            collections.append(info['generation'])

    gc.callbacks.append(noted)
    try:
        with collector_off():
            assert not gc.isenabled() and gc.get_freeze_count() >= len(kept)
            collections.clear()   # collector_off collects once on the way in
            made = [[k] for k in range(5 * gc.get_threshold()[0])]   # past generation 0's
            assert made and collections == []   # nothing collected them
    finally:
        gc.callbacks.remove(noted)
    assert gc.isenabled() and gc.get_freeze_count() == 0


def test_a_run_on_udp_leaves_local_discovery_and_this_process_restored(monkeypatch) -> None:
    """The UDP rows run as the launch files start nodes; the others as the suite does."""
    import os

    from benchmarks.ros.processes import child_env, own_middleware

    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    monkeypatch.setenv('FASTDDS_BUILTIN_TRANSPORTS', 'SHM')
    shm, udp = child_env(7), child_env(8, 'UDPv4')
    assert shm['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert 'FASTDDS_BUILTIN_TRANSPORTS' not in shm and shm['ROS_DOMAIN_ID'] == '7'
    assert udp['FASTDDS_BUILTIN_TRANSPORTS'] == 'UDPv4' and udp['ROS_DOMAIN_ID'] == '8'
    assert 'ROS_AUTOMATIC_DISCOVERY_RANGE' not in udp
    before = dict(os.environ)
    with own_middleware('UDPv4'):
        assert os.environ['FASTDDS_BUILTIN_TRANSPORTS'] == 'UDPv4'
        assert 'ROS_AUTOMATIC_DISCOVERY_RANGE' not in os.environ
        assert os.environ['PATH'] == before['PATH']   # the rest of it kept
    assert dict(os.environ) == before
