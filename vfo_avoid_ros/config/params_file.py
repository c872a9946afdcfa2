"""Read a per-experiment ROS 2 parameter file into the law's and the plant's parameters.

The files in config/ are ordinary ``--params-file`` YAML with one section per node
(``vfo_controller``, ``mtv3_emulator``, ``scenario``, ``recorder``) plus an
``experiment`` section read only by the ``vfo_avoid`` tools (its duration), and an optional
``law`` section, also read only by them, that selects the law of the offline simulator
(``control.baselines.LawParams``; default the paper's). Every key of a node section must
be a parameter of that node (``config.nodes.NODE_PARAMETERS``, or one rclpy
declares itself) with a valid value, and every key of ``law`` a LawParams field;
anything else is an error, so a typo never passes silently.

``experiment_document`` is the inverse of ``parse_experiment``: the values of an
Experiment that differ from the defaults, in the same layout, so that a file written by
``write_experiment`` loads back to an equal Experiment (floats round-trip exactly).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
import tempfile
from typing import Any, Dict, Mapping, Optional, Sequence, Union

from vfo_avoid_ros.config.experiment import Experiment
from vfo_avoid_ros.config.nodes import (
    CONTROLLER_NODE,
    EMULATOR_NODE,
    NODE_PARAMETERS,
    ROS_BUILTIN_PARAMETERS,
    SCENARIO_NODE,
)
from vfo_avoid_ros.config.params import LawParams
from vfo_avoid_ros.config.schema import field_default, from_mapping
import yaml

#: the section of the law choice (read by the vfo_avoid tools only, like ``experiment``)
LAW_SECTION = 'law'


def section(doc: Mapping[str, Any], node: str) -> Dict[str, Any]:
    """Return the ``ros__parameters`` of one node (also found under a namespace or ``/**``)."""
    for key in (node, '/' + node, '/**/' + node, '/**'):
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
        scenario=parsed[SCENARIO_NODE][0], duration=float(meta.get('duration', 30.0)),
        law=from_mapping(LawParams, section(doc, LAW_SECTION)))


def load_experiment(path: Union[str, Path]) -> Experiment:
    """Read config/experimentN.yaml (or any file of that layout)."""
    with open(path, encoding='utf-8') as f:
        doc = yaml.safe_load(f) or {}
    try:
        return parse_experiment(doc)
    except ValueError as err:
        raise ValueError(f'{path}: {err}') from err


def _changed(values: Any) -> Dict[str, Any]:
    """Return the fields of a parameter dataclass that differ from their defaults (YAML-safe)."""
    out = {}
    for f in dataclasses.fields(values):
        value = getattr(values, f.name)
        if value != field_default(f):
            out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


def experiment_document(experiment: Experiment,
                        description: Optional[str] = None) -> Dict[str, Any]:
    """Return the parameter-file document of an Experiment (its non-default values).

    Sections whose values are all defaults are left out, except ``experiment``.
    """
    meta: Dict[str, Any] = {'duration': float(experiment.duration)}
    if description:
        meta['description'] = description
    doc: Dict[str, Any] = {'experiment': {'ros__parameters': meta}}
    for name, values in ((CONTROLLER_NODE, experiment.controller),
                         (EMULATOR_NODE, experiment.drive),
                         (SCENARIO_NODE, experiment.scenario), (LAW_SECTION, experiment.law)):
        changed = _changed(values)
        if changed:
            doc[name] = {'ros__parameters': changed}
    return doc


class _Dumper(yaml.SafeDumper):
    """Block style for the sections, flow style for the arrays (as in config/*.yaml)."""


_Dumper.add_representer(list, lambda dumper, data: dumper.represent_sequence(
    'tag:yaml.org,2002:seq', data, flow_style=True))


def write_experiment(path: Union[str, Path], experiment: Experiment,
                     description: Optional[str] = None, comment: str = '') -> Path:
    """Write an Experiment as a parameter file that ``load_experiment`` reads back equal.

    ``comment`` becomes the file's leading comment lines.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    head = ''.join(f'# {line}'.rstrip() + '\n' for line in comment.splitlines())
    body = yaml.dump(experiment_document(experiment, description), Dumper=_Dumper,
                     sort_keys=False, width=88)
    path.write_text(head + body, encoding='utf-8')
    return path


def namespaced_params_file(path: Union[str, Path], nodes: Sequence[str],
                           namespace: str) -> str:
    """Return ``path``, or under a namespace a copy whose sections name the full node names.

    A section ``vfo_controller`` applies to the node ``/vfo_controller`` only; under
    ``/robot1`` the copy holds ``/robot1/vfo_controller`` instead, values unchanged. The
    copy is a temporary file that is left in place, as launch_ros does with its own.
    """
    if not namespace or namespace == '/':
        return str(path)
    with open(path, encoding='utf-8') as f:
        doc = yaml.safe_load(f) or {}
    rewritten = {f'{namespace}/{node}': {'ros__parameters': section(doc, node)}
                 for node in nodes}
    with tempfile.NamedTemporaryFile('w', prefix='vfo_avoid_', suffix='.yaml',
                                     delete=False, encoding='utf-8') as f:
        yaml.safe_dump(rewritten, f)
    return f.name
