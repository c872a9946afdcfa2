"""Read a per-experiment ROS 2 parameter file into the law's and the plant's parameters.

The files in config/ are ordinary ``--params-file`` YAML with one section per node
(``vfo_controller``, ``mtv3_emulator``, ``scenario``, ``recorder``) plus an
``experiment`` section read only by the ``vfo_avoid`` tools (its duration). Every key of a
node section must be a parameter of that node (``conversion.node_params.NODE_PARAMETERS``,
or one rclpy declares itself) with a valid value; anything else is an error, so a typo
never passes silently.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Dict, Mapping, Union

from vfo_avoid_ros.control.schema import from_mapping
from vfo_avoid_ros.conversion.node_params import (
    CONTROLLER_NODE,
    EMULATOR_NODE,
    NODE_PARAMETERS,
    ROS_BUILTIN_PARAMETERS,
    SCENARIO_NODE,
)
from vfo_avoid_ros.plant.experiment import Experiment
import yaml


def section(doc: Mapping[str, Any], node: str) -> Dict[str, Any]:
    """Return the ``ros__parameters`` of one node (also found under a namespace or ``/**``)."""
    for key in (node, '/' + node, '/**'):
        if key in doc and isinstance(doc[key], Mapping):
            return dict(doc[key].get('ros__parameters', {}))
    for value in doc.values():  # namespaced: {ns: {node: {ros__parameters: ...}}}
        if isinstance(value, Mapping) and node in value:
            return dict(value[node].get('ros__parameters', {}))
    return {}


def node_values(doc: Mapping[str, Any], node: str) -> tuple:
    """Return one validated instance per parameter dataclass of ``node`` from its section.

    ValueError names the first unknown key or bad value.
    """
    values = {k: v for k, v in section(doc, node).items() if k not in ROS_BUILTIN_PARAMETERS}
    classes = NODE_PARAMETERS[node]
    known = {f.name for cls in classes for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ValueError(f'{node}: unknown parameters {unknown}')
    return tuple(from_mapping(cls, {f.name: values[f.name] for f in dataclasses.fields(cls)
                                    if f.name in values}) for cls in classes)


def parse_experiment(doc: Mapping[str, Any]) -> Experiment:
    """Build an Experiment from a parsed parameter file (every node section validated)."""
    meta = section(doc, 'experiment')
    parsed = {node: node_values(doc, node) for node in NODE_PARAMETERS}
    return Experiment(
        controller=parsed[CONTROLLER_NODE][0], drive=parsed[EMULATOR_NODE][0],
        scenario=parsed[SCENARIO_NODE][0], duration=float(meta.get('duration', 30.0)))


def load_experiment(path: Union[str, Path]) -> Experiment:
    """Read config/experimentN.yaml (or any file of that layout)."""
    with open(path, encoding='utf-8') as f:
        doc = yaml.safe_load(f) or {}
    try:
        return parse_experiment(doc)
    except ValueError as err:
        raise ValueError(f'{path}: {err}') from err
