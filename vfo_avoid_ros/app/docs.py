"""Markdown tables of every node parameter, generated from the parameter dataclasses.

``python -m vfo_avoid_ros.app.docs`` prints the tables that docs/parameters.md holds (written
there by ``python -m benchmarks.tables``; test/project/test_docs.py checks them).
"""

from __future__ import annotations

import dataclasses
from typing import Iterable, List, Tuple, Type

from vfo_avoid_ros.config.nodes import NODE_PARAMETERS
from vfo_avoid_ros.config.params import LawParams
from vfo_avoid_ros.config.schema import field_default


def node_parameter_sets() -> List[Tuple[str, Iterable[Type]]]:
    """Return (node name, its parameter dataclasses) for every node of the package."""
    return list(NODE_PARAMETERS.items())


def _default(f: dataclasses.Field) -> str:
    value = field_default(f)
    return repr(list(value)) if isinstance(value, tuple) else repr(value)


def _range(meta) -> str:
    if meta.get('choices'):
        return ', '.join(meta['choices'])
    low, high = meta.get('low'), meta.get('high')
    if low is None and high is None:
        return ''
    return f'[{low:g}, {high:g}]'


def parameter_table(classes: Iterable[Type]) -> str:
    lines = ['| parameter | default | range | description |', '| --- | --- | --- | --- |']
    for cls in classes:
        for f in dataclasses.fields(cls):
            if not f.init:
                continue
            meta = f.metadata
            desc = meta.get('description', '').replace('|', '\\|')
            lines.append(f'| `{f.name}` | `{_default(f)}` | {_range(meta)} | {desc} |')
    return '\n'.join(lines)


def main() -> None:
    for node, classes in node_parameter_sets():
        print(f'#### `{node}`\n\n{parameter_table(classes)}\n')
    print('#### `law` (read by the vfo_avoid tools only: the law the offline simulator runs)'
          f'\n\n{parameter_table([LawParams])}\n')


if __name__ == '__main__':
    main()
