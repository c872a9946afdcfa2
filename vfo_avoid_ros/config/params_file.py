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
import difflib
from pathlib import Path
import tempfile
from typing import Any, Dict, Mapping, Optional, Sequence, Union

from vfo_avoid_ros.config.experiment import checked_duration, Experiment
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
#: the largest parameter file read [bytes] (10,000 obstacles take about 400 kB)
MAX_FILE_BYTES = 4 * 2**20
#: the section of the run's own settings (read by the vfo_avoid tools only)
EXPERIMENT_SECTION = 'experiment'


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


#: the sections a parameter file may hold: the nodes', and the tools' own
SECTIONS = (*NODE_PARAMETERS, EXPERIMENT_SECTION, LAW_SECTION)
#: the keys of the ``experiment`` section
EXPERIMENT_KEYS = ('duration', 'description')


def _hint(name: str, known: Sequence[str]) -> str:
    close = difflib.get_close_matches(str(name), list(known), n=1, cutoff=0.6)
    return f' (did you mean {close[0]!r}?)' if close else ''


def _section_name(key: str) -> str:
    """``vfo_controller``, ``/vfo_controller``, ``/**/vfo_controller`` -> the node name."""
    return key.rsplit('/', 1)[-1] if key != '/**' else key


def check_layout(doc: Any) -> None:
    """Refuse a document that is not a mapping of known sections of ``ros__parameters``.

    ValueError for an empty document, a top level that is a list or a scalar, an unknown
    section (with a "did you mean" hint: ``vfo_controler``), a key outside any section
    (``durration``: the hint names the section it belongs to), a section whose value is
    not a mapping with ``ros__parameters``, and an unknown key of ``experiment``.
    """
    if doc is None:
        raise ValueError('the file is empty: it needs sections such as vfo_controller, '
                         'scenario and experiment')
    if not isinstance(doc, Mapping):
        raise ValueError(f'the top level must be a mapping of sections (node names), not a '
                         f'{type(doc).__name__}')
    parameters = sorted({f.name for classes in NODE_PARAMETERS.values() for cls in classes
                         for f in dataclasses.fields(cls)} | set(EXPERIMENT_KEYS))
    for key, value in doc.items():
        name = _section_name(str(key))
        if name == '/**' or name in SECTIONS:
            body = value
        elif isinstance(value, Mapping) and value and all(
                _section_name(str(k)) in SECTIONS for k in value):
            for inner in value.values():   # a namespace: {ns: {node: {ros__parameters}}}
                _check_section(str(key), inner)
            continue
        elif not isinstance(value, Mapping):
            raise ValueError(f'{key!r} is outside any section{_hint(key, parameters)}: '
                             'parameters go under <section>: ros__parameters: (duration '
                             'under experiment)')
        else:
            raise ValueError(f'unknown section {key!r}{_hint(name, SECTIONS)}; the sections '
                             f'are {", ".join(SECTIONS)}')
        _check_section(str(key), body)
    unknown = sorted(set(section(doc, EXPERIMENT_SECTION)) - set(EXPERIMENT_KEYS))
    if unknown:
        raise ValueError(f'experiment: unknown parameters {unknown}'
                         f'{_hint(unknown[0], EXPERIMENT_KEYS)}')


def _check_section(key: str, body: Any) -> None:
    if not isinstance(body, Mapping) or not isinstance(body.get('ros__parameters', {}),
                                                       Mapping):
        raise ValueError(f'{key}: a section must hold a mapping "ros__parameters:"')
    extra = sorted(str(k) for k in body if k != 'ros__parameters')
    if extra:
        raise ValueError(f'{key}: {extra[0]!r} is outside ros__parameters'
                         f'{_hint(extra[0], ["ros__parameters"])}')


def parse_experiment(doc: Mapping[str, Any]) -> Experiment:
    """Build an Experiment from a parsed parameter file (every node section validated)."""
    check_layout(doc)
    meta = section(doc, EXPERIMENT_SECTION)
    parsed = {node: node_values(doc, node) for node in NODE_PARAMETERS}
    return Experiment(
        controller=parsed[CONTROLLER_NODE][0], drive=parsed[EMULATOR_NODE][0],
        scenario=parsed[SCENARIO_NODE][0],
        duration=checked_duration(meta.get('duration', 30.0), 'experiment: duration'),
        law=from_mapping(LawParams, section(doc, LAW_SECTION)))


def read_document(path: Union[str, Path]) -> Any:
    """Return the YAML document of ``path``; ValueError (one line) on a syntax error.

    A file over MAX_FILE_BYTES is refused before it is parsed (a million obstacles
    would keep the YAML parser busy for minutes).
    """
    size = Path(path).stat().st_size
    if size > MAX_FILE_BYTES:
        raise ValueError(f'{path}: {size} bytes, more than the {MAX_FILE_BYTES} a parameter '
                         'file may have')
    with open(path, encoding='utf-8') as f:
        try:
            return yaml.safe_load(f)
        except yaml.MarkedYAMLError as err:
            mark = err.problem_mark
            where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
            raise ValueError(f'{path}: YAML syntax error{where}: {err.problem}') from None
        except (yaml.YAMLError, UnicodeDecodeError) as err:
            raise ValueError(f'{path}: not a YAML file ({err})') from None


def load_experiment(path: Union[str, Path]) -> Experiment:
    """Read config/experimentN.yaml (or any file of that layout)."""
    doc = read_document(path)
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
