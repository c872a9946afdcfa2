"""The parameter schema: dataclass fields that carry a ROS parameter descriptor.

``param`` declares a field with its description (unit included), range, choices, length
and read-only flag. The same metadata serves the offline tools (``from_mapping`` reads a
YAML section, refusing unknown keys and bad values), the ROS nodes (which declare one ROS
parameter per field with a descriptor built from it) and the generated parameter tables.
A dataclass may add whole-object checks in ``__post_init__`` (raising ValueError).
"""

from __future__ import annotations

import dataclasses
from dataclasses import field
from typing import Any, Mapping, Optional, Sequence, Type, TypeVar

INF = float('inf')


def param(default: Any, description: str, low: Optional[float] = None,
          high: Optional[float] = None, choices: Optional[Sequence[str]] = None,
          length: Optional[int] = None, read_only: bool = False,
          items: type = float) -> Any:
    """Declare a dataclass field with the metadata a ROS parameter descriptor needs.

    A list or tuple default makes an array parameter whose elements are ``items``
    (float or str).
    """
    meta = {'description': description, 'low': low, 'high': high,
            'choices': tuple(choices) if choices else None, 'length': length,
            'read_only': read_only, 'items': items}
    if isinstance(default, (list, tuple)):
        frozen = tuple(default)
        return field(default_factory=lambda: frozen, metadata=meta)
    return field(default=default, metadata=meta)


T = TypeVar('T')


def field_default(f: dataclasses.Field) -> Any:
    """Return the default value of a dataclass field (default or default_factory)."""
    if f.default is not dataclasses.MISSING:
        return f.default
    return f.default_factory()  # type: ignore[misc]


def from_mapping(cls: Type[T], values: Mapping[str, Any]) -> T:
    """Build ``cls`` from a ROS parameter dict, refusing unknown keys and bad values."""
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(values) - names
    if unknown:
        raise ValueError(f'{cls.__name__}: unknown parameters {sorted(unknown)}')
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name in values:
            kwargs[f.name] = coerce(f, values[f.name])
    obj = cls(**kwargs)
    validate(obj)
    return obj


def coerce(f: dataclasses.Field, value: Any) -> Any:
    """Convert a YAML or ROS parameter value to the field's type (ValueError if it is not)."""
    try:
        return _coerce(f, value)
    except (TypeError, OverflowError):   # null, a list for a number, .inf for an integer
        kind = {'int': 'an integer', 'float': 'a number', 'tuple': 'a list'}.get(
            type(field_default(f)).__name__, 'a value of its type')
        raise ValueError(f'{f.name}: expected {kind}, got '
                         f'{value!r}') from None


def _coerce(f: dataclasses.Field, value: Any) -> Any:
    default = field_default(f)
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f'{f.name}: expected a bool, got {value!r}')
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or int(value) != value:
            raise ValueError(f'{f.name}: expected an integer, got {value!r}')
        return int(value)
    if isinstance(default, float):
        if isinstance(value, str) and value.strip().lower() in ('inf', '.inf'):
            return INF
        return float(value)
    if isinstance(default, tuple):
        return tuple(array_items(f)(v) for v in value)
    return str(value)


def array_items(f: dataclasses.Field) -> type:
    """Return the element type (float or str) of an array field."""
    return f.metadata.get('items', float)


def check_value(f: dataclasses.Field, value: Any) -> Optional[str]:
    """Return why ``value`` is not acceptable for field ``f``, or None when it is."""
    meta = f.metadata
    if meta.get('choices') and value not in meta['choices']:
        return f'{f.name} must be one of {list(meta["choices"])}, got {value!r}'
    if isinstance(value, tuple):
        items = value
        if meta.get('length') is not None and len(items) != meta['length']:
            return f'{f.name} needs {meta["length"]} values, got {len(items)}'
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        items = (value,)
    else:
        return None
    for v in items:
        if v != v or (v in (INF, -INF) and meta.get('high') != INF):
            return f'{f.name} must be finite, got {v!r}'
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        low, high = meta.get('low'), meta.get('high')
        if low is not None and value < low:
            return f'{f.name} must be >= {low}, got {value!r}'
        if high is not None and value > high:
            return f'{f.name} must be <= {high}, got {value!r}'
    return None


def validate(obj: Any) -> None:
    """Raise ValueError naming the first field of ``obj`` whose value is out of range."""
    for f in dataclasses.fields(obj):
        reason = check_value(f, getattr(obj, f.name))
        if reason:
            raise ValueError(reason)


def replace(obj: T, **changes: Any) -> T:
    """dataclasses.replace followed by validation."""
    new = dataclasses.replace(obj, **changes)
    validate(new)
    return new
