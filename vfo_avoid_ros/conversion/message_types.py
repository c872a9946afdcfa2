"""Message types by name, resolved only among installed ROS 2 interface packages.

A bag's schema name or a graph's type string is data: :func:`message_class` looks it up in
the ament index (files only) and imports nothing that is not an installed message package.
"""

from __future__ import annotations

import functools
import importlib
import os
from pathlib import Path
import re
import sys
from typing import Dict, FrozenSet, Mapping

#: the form of a message type name: ``pkg/msg/Name``
MSGTYPE = re.compile(r'^([a-z][a-z0-9_]*)/msg/([A-Z][A-Za-z0-9]*)$')
#: the ament index resource that lists each package's interfaces (msg/Name.idl lines)
INTERFACES_RESOURCE = 'share/ament_index/resource_index/rosidl_interfaces'


class UnknownMessageTypeError(ValueError):
    """A type name that is not a message of an installed ROS 2 interface package."""


@functools.lru_cache(maxsize=1)
def installed_messages() -> Mapping[str, FrozenSet[str]]:
    """Return the message names of every installed interface package, by package.

    Read from the ament index (``rosidl_interfaces`` resources) of each AMENT_PREFIX_PATH
    entry and of this Python's prefix (the PyPI wheels install there): files only, no
    import. Nothing else can be resolved by :func:`message_class`.
    """
    roots = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    found: Dict[str, FrozenSet[str]] = {}
    for root in [*roots, sys.prefix]:
        index = Path(root) / INTERFACES_RESOURCE
        if not index.is_dir():
            continue
        for entry in index.iterdir():
            if entry.name in found or not entry.is_file():
                continue
            lines = entry.read_text(encoding='utf-8', errors='replace').splitlines()
            found[entry.name] = frozenset(
                Path(line).stem for line in lines if line.startswith('msg/'))
    return found


def message_class(msgtype: str) -> type:
    """Return the Python class of ``pkg/msg/Name``, an installed ROS 2 message only.

    UnknownMessageTypeError for any other name (a bag's schema or a graph's type string is
    data: it is looked up in :func:`installed_messages`, never imported as it is).
    """
    match = MSGTYPE.match(msgtype) if isinstance(msgtype, str) else None
    if match is None:
        raise UnknownMessageTypeError(
            f'{msgtype!r} is not a ROS 2 message type name (pkg/msg/Name)')
    package, name = match.groups()
    if name not in installed_messages().get(package, frozenset()):
        raise UnknownMessageTypeError(
            f'{msgtype} is not a message of an installed ROS 2 interface package')
    cls = getattr(importlib.import_module(f'{package}.msg'), name, None)
    if not isinstance(cls, type):
        raise UnknownMessageTypeError(
            f'{msgtype}: the installed package {package} has no such message class')
    return cls
