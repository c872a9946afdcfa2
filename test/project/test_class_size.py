"""No class in the package above CLASS_LINES lines (issue 22 item 1: small collaborators).

A class that grows past it is split into collaborators, each with its own tests; the
known exceptions below are listed for the lead to decide, not to grow.
"""

from __future__ import annotations

import ast
import pathlib
from typing import Dict

PACKAGE = pathlib.Path(__file__).resolve().parents[2] / 'vfo_avoid_ros'
#: the most lines a class may span (``class`` line to its last line, inclusive)
CLASS_LINES = 250
#: classes above CLASS_LINES, not yet split: 'module path:class' -> lines when listed
KNOWN_EXCEPTIONS: Dict[str, int] = {}


def class_lengths() -> Dict[str, int]:
    """Return 'path relative to the package:class' -> lines, for every class."""
    lengths = {}
    for path in sorted(PACKAGE.rglob('*.py')):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ClassDef):
                name = f'{path.relative_to(PACKAGE).as_posix()}:{node.name}'
                lengths[name] = node.end_lineno - node.lineno + 1
    return lengths


def test_no_class_is_longer_than_the_limit_but_the_known_exceptions():
    lengths = class_lengths()
    assert lengths, 'no class found: wrong package path'
    long = {name: n for name, n in lengths.items() if n > CLASS_LINES}
    assert set(long) <= set(KNOWN_EXCEPTIONS), (
        f'classes over {CLASS_LINES} lines (split them): '
        f'{ {k: v for k, v in long.items() if k not in KNOWN_EXCEPTIONS} }')


def test_a_known_exception_does_not_grow_and_is_dropped_once_split():
    lengths = class_lengths()
    for name, listed in KNOWN_EXCEPTIONS.items():
        assert name in lengths, f'{name} is gone: drop it from KNOWN_EXCEPTIONS'
        assert lengths[name] <= listed, f'{name} grew from {listed} to {lengths[name]} lines'
        assert lengths[name] > CLASS_LINES, f'{name} is short enough now: drop the exception'
