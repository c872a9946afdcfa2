"""Reference traces that pin the behaviour of the law, the plant and the nodes.

``python test/regression_traces.py`` records, at the current commit, the offline traces of
the five experiments and of ``config/deadlock.yaml`` and the lockstep trace of experiment 1
through the ROS nodes, into ``test/data/regression_traces.npz`` (with the commit that
produced them); ``python test/regression_traces.py deadlock`` re-records only the offline
trace(s) named and keeps the others. ``test_regression.py`` reruns them and asks for
every value of every row to be bit-identical: a refactoring must not change a single bit.
"""

from __future__ import annotations

import pathlib
import subprocess
import sys
from typing import Dict, Sequence

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT / 'test' / 'data' / 'regression_traces.npz'
OFFLINE = ('experiment1', 'experiment2', 'experiment3', 'experiment4', 'experiment5',
           'deadlock')
LOCKSTEP = ('experiment1',)


def offline_trace(name: str) -> Dict[str, np.ndarray]:
    """Return the simulator's trace of config/<name>.yaml, plus the true pose as 'true_pose'."""
    from vfo_avoid_ros.config.params_file import load_experiment
    from vfo_avoid_ros.plant.simulator import simulate

    result = simulate(load_experiment(ROOT / 'config' / f'{name}.yaml'))
    return {**result.trace, 'true_pose': result.true_pose}


def lockstep_trace(name: str, domain_id: int) -> Dict[str, np.ndarray]:
    """Return the controller_state rows of a lockstep run of config/<name>.yaml."""
    from vfo_avoid_ros.nodes.graph import run_lockstep

    return run_lockstep(ROOT / 'config' / f'{name}.yaml', domain_id=domain_id).trace


def record(domain_id: int = 77, only: Sequence[str] = ()) -> None:
    """Record every trace, or only the offline traces named in ``only`` (the rest kept)."""
    arrays: Dict[str, np.ndarray] = {}
    if only:
        arrays = {k: v for k, v in load().items() if k != 'commit'
                  and not any(k.startswith(f'offline/{name}/') for name in only)}
    for name in only or OFFLINE:
        for key, value in offline_trace(name).items():
            arrays[f'offline/{name}/{key}'] = value
    for name in () if only else LOCKSTEP:
        for key, value in lockstep_trace(name, domain_id).items():
            arrays[f'lockstep/{name}/{key}'] = value
    commit = subprocess.run(['git', 'rev-parse', 'HEAD'], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout.strip()
    DATA.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(DATA, commit=np.array(commit), **arrays)
    print(f'{DATA}: {len(arrays)} arrays at commit {commit}')


def load() -> Dict[str, np.ndarray]:
    with np.load(DATA) as data:
        return {key: data[key] for key in data.files}


if __name__ == '__main__':
    record(only=[name for name in sys.argv[1:] if name in OFFLINE])
