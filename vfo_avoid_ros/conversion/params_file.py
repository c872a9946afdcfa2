"""Read a per-experiment ROS 2 parameter file into the core's parameter sets.

The files in config/ are ordinary ``--params-file`` YAML with one section per node
(``vfo_controller``, ``mtv3_emulator``, ``scenario``, ``recorder``) plus an
``experiment`` section read only by the ``vfo_avoid`` tools (its duration). Keys that
only a node uses (its clock mode, frame id, QoS overrides) are accepted here and
ignored; any other unknown key is an error, so a typo never passes silently.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Dict, Mapping, Union

import yaml

from vfo_avoid_ros.control.params import ControllerParams, ScenarioParams
from vfo_avoid_ros.control.schema import from_mapping
from vfo_avoid_ros.plant.experiment import Experiment
from vfo_avoid_ros.plant.params import DriveParams

#: Parameters that belong to a node but not to the core's parameter sets.
NODE_ONLY_KEYS: Dict[str, frozenset] = {
    'vfo_controller': frozenset({'use_sim_time', 'frame_id', 'trigger', 'qos_overrides'}),
    'mtv3_emulator': frozenset({'use_sim_time', 'frame_id', 'clock_mode', 'real_time_factor',
                                'publish_clock', 'qos_overrides', 'child_frame_id',
                                'lockstep_timeout', 'pose_freeze'}),
    'scenario': frozenset({'use_sim_time', 'frame_id', 'qos_overrides'}),
}


def section(doc: Mapping[str, Any], node: str) -> Dict[str, Any]:
    """The ``ros__parameters`` of one node (also found under a namespace or ``/**``)."""
    for key in (node, '/' + node, '/**'):
        if key in doc and isinstance(doc[key], Mapping):
            return dict(doc[key].get('ros__parameters', {}))
    for value in doc.values():  # namespaced: {ns: {node: {ros__parameters: ...}}}
        if isinstance(value, Mapping) and node in value:
            return dict(value[node].get('ros__parameters', {}))
    return {}


def core_values(doc: Mapping[str, Any], node: str) -> Dict[str, Any]:
    values = section(doc, node)
    return {k: v for k, v in values.items() if k not in NODE_ONLY_KEYS.get(node, ())}


def parse_experiment(doc: Mapping[str, Any]) -> Experiment:
    """Build an Experiment from a parsed parameter file."""
    meta = section(doc, 'experiment')
    return Experiment(
        controller=from_mapping(ControllerParams, core_values(doc, 'vfo_controller')),
        drive=from_mapping(DriveParams, core_values(doc, 'mtv3_emulator')),
        scenario=from_mapping(ScenarioParams, core_values(doc, 'scenario')),
        duration=float(meta.get('duration', 30.0)))


def load_experiment(path: Union[str, Path]) -> Experiment:
    """Read config/experimentN.yaml (or any file of that layout)."""
    with open(path, encoding='utf-8') as f:
        doc = yaml.safe_load(f) or {}
    try:
        return parse_experiment(doc)
    except ValueError as err:
        raise ValueError(f'{path}: {err}') from err
