"""Core parameter dataclasses as declared ROS parameters, validated on every change.

``ParameterSet(node, ControllerParams)`` declares one ROS parameter per dataclass field,
with a ``ParameterDescriptor`` built from the field metadata of ``config.schema.param``
(description with units, FloatingPointRange / IntegerRange, choices, read-only), reads
the declared values back into a validated instance, refuses invalid changes in an
on-set callback (``SetParametersResult(successful=False, reason=...)``, nothing changes)
and applies accepted ones in a post-set callback. Float fields use dynamic typing so
that ``k1: 2`` in a YAML file or ``ros2 param set ... k1 3`` is taken as a float.
"""

from __future__ import annotations

from collections.abc import Iterable as IterableABC
import dataclasses
import math
from typing import (
    Any,
    Callable,
    Collection,
    Dict,
    Generic,
    List,
    Mapping,
    Optional,
    Type,
    TypeVar,
)

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter
from vfo_avoid_ros.config.schema import array_items, check_value, field_default, replace

T = TypeVar('T')

#: Called with (old, new) after an accepted change.
ChangeCallback = Callable[[Any, Any], None]
#: Extra whole-object check; returns why the candidate is refused, or None.
CheckCallback = Callable[[Any], Optional[str]]


def ros_type(f: dataclasses.Field) -> int:
    """Return the rcl_interfaces ParameterType of a field, from its default value."""
    default = field_default(f)
    if isinstance(default, bool):
        return ParameterType.PARAMETER_BOOL
    if isinstance(default, int):
        return ParameterType.PARAMETER_INTEGER
    if isinstance(default, float):
        return ParameterType.PARAMETER_DOUBLE
    if isinstance(default, tuple):
        if array_items(f) is str:
            return ParameterType.PARAMETER_STRING_ARRAY
        return ParameterType.PARAMETER_DOUBLE_ARRAY
    return ParameterType.PARAMETER_STRING


def descriptor(f: dataclasses.Field, read_only: bool = False) -> ParameterDescriptor:
    """Build the ParameterDescriptor of a field: type, description, range, constraints."""
    meta = f.metadata
    kind = ros_type(f)
    d = ParameterDescriptor(name=f.name, type=kind, description=meta.get('description', ''),
                            read_only=bool(read_only or meta.get('read_only')))
    # floats (and float arrays) accept integers too; the value is converted here
    d.dynamic_typing = kind in (ParameterType.PARAMETER_DOUBLE,
                                ParameterType.PARAMETER_DOUBLE_ARRAY)
    constraints = []
    if meta.get('choices'):
        constraints.append('one of: ' + ', '.join(meta['choices']))
    if meta.get('length') is not None:
        constraints.append(f'exactly {meta["length"]} values')
    low, high = meta.get('low'), meta.get('high')
    if kind == ParameterType.PARAMETER_INTEGER and (low is not None or high is not None):
        d.integer_range = [IntegerRange(
            from_value=int(low) if low is not None else -2**63,
            to_value=int(high) if high is not None else 2**63 - 1, step=1)]
    elif kind == ParameterType.PARAMETER_DOUBLE and (low is not None or high is not None):
        d.floating_point_range = [FloatingPointRange(
            from_value=float(low) if low is not None else -math.inf,
            to_value=float(high) if high is not None else math.inf, step=0.0)]
    if kind in (ParameterType.PARAMETER_DOUBLE, ParameterType.PARAMETER_DOUBLE_ARRAY):
        constraints.append('inf allowed' if high == math.inf else 'finite')
    d.additional_constraints = '; '.join(constraints)
    return d


def to_ros_value(value: Any) -> Any:
    """Return a field value as a ROS parameter value (tuples become lists)."""
    if isinstance(value, tuple):
        return [v if isinstance(v, str) else float(v) for v in value]
    return value


def from_ros_value(f: dataclasses.Field, value: Any) -> Any:
    """Convert a ROS parameter value to the field's type and check it (ValueError)."""
    default = field_default(f)
    name = f.name
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f'{name}: expected a bool, got {value!r}')
        out: Any = value
    elif isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f'{name}: expected an integer, got {value!r}')
        out = int(value)
    elif isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f'{name}: expected a number, got {value!r}')
        out = float(value)
    elif isinstance(default, tuple) and array_items(f) is str:
        if isinstance(value, (str, bytes)) or not isinstance(value, IterableABC):
            raise ValueError(f'{name}: expected an array of strings, got {value!r}')
        items = list(value)
        if not all(isinstance(v, str) for v in items):
            raise ValueError(f'{name}: expected an array of strings, got {value!r}')
        out = tuple(items)
    elif isinstance(default, tuple):
        if isinstance(value, (str, bytes)) or not isinstance(value, IterableABC):
            raise ValueError(f'{name}: expected an array of numbers, got {value!r}')
        items = list(value)
        if any(isinstance(v, (bool, bytes)) or not isinstance(v, (int, float)) for v in items):
            raise ValueError(f'{name}: expected an array of numbers, got {value!r}')
        out = tuple(float(v) for v in items)
    else:
        if not isinstance(value, str):
            raise ValueError(f'{name}: expected a string, got {value!r}')
        out = value
    reason = check_value(f, out)
    if reason:
        raise ValueError(reason)
    return out


def changes(old: Any, new: Any) -> List[str]:
    """Return 'name old -> new' for each field of two parameter dataclasses that differs."""
    return [f'{k} {getattr(old, k)!r} -> {getattr(new, k)!r}'
            for k in vars(new) if getattr(old, k) != getattr(new, k)]


class ParameterSet(Generic[T]):
    """The ROS parameters of one core parameter dataclass on a node.

    Parameters
    ----------
    node
        The node that declares the parameters.
    cls
        A frozen dataclass whose fields were made with ``config.schema.param``.
    read_only
        Field names that cannot change after start-up (on top of the metadata's).
    check
        Extra validation of a whole candidate instance (e.g. that a reference can be
        built from it); returns a reason to refuse, or None.
    on_change
        Called with (old, new) after a change was accepted and stored.

    A parameter the node has declared already (a lifecycle node configured again after
    its cleanup) is not declared again: its value stands. ``release`` removes the
    callbacks; the parameters stay declared.
    """

    def __init__(self, node: Node, cls: Type[T], *, read_only: Collection[str] = (),
                 check: Optional[CheckCallback] = None,
                 on_change: Optional[ChangeCallback] = None) -> None:
        self._node = node
        self._fields: Dict[str, dataclasses.Field] = {
            f.name: f for f in dataclasses.fields(cls)}
        unknown = set(read_only) - set(self._fields)
        if unknown:
            raise ValueError(f'{cls.__name__}: no fields {sorted(unknown)}')
        self._check = check
        self._on_change = on_change
        base = cls()
        for name, f in self._fields.items():
            if node.has_parameter(name):
                continue
            try:
                node.declare_parameter(name, to_ros_value(getattr(base, name)),
                                       descriptor(f, name in read_only))
            except ParameterException as err:  # a bad override: type or range
                raise ValueError(f'{name}: {err}') from err
        declared = {name: node.get_parameter(name).value for name in self._fields}
        self._value: T = self._candidate(base, declared)
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

    def release(self) -> None:
        """Stop validating and applying changes (the node's cleanup)."""
        self._node.remove_on_set_parameters_callback(self._on_set)
        self._node.remove_post_set_parameters_callback(self._post_set)

    @property
    def value(self) -> T:
        """The current, validated parameter set."""
        return self._value

    @property
    def names(self) -> List[str]:
        """The parameter names: the dataclass fields."""
        return list(self._fields)

    def _candidate(self, base: T, values: Mapping[str, Any]) -> T:
        """Return ``base`` with ``values`` applied, fully validated (ValueError with a reason)."""
        changes = {name: from_ros_value(self._fields[name], value)
                   for name, value in values.items()}
        new = replace(base, **changes)
        if self._check is not None:
            reason = self._check(new)
            if reason:
                raise ValueError(reason)
        return new

    def _mine(self, parameters: List[Parameter]) -> Dict[str, Any]:
        return {p.name: p.value for p in parameters if p.name in self._fields}

    def _on_set(self, parameters: List[Parameter]) -> SetParametersResult:
        values = self._mine(parameters)
        if values:
            try:
                self._candidate(self._value, values)
            except ValueError as err:
                return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _post_set(self, parameters: List[Parameter]) -> None:
        values = self._mine(parameters)
        if not values:
            return
        old = self._value
        self._value = self._candidate(old, values)
        if self._on_change is not None and self._value != old:
            self._on_change(old, self._value)


def flatten_parameters(values: Mapping[str, Any], prefix: str = '') -> Dict[str, Any]:
    """Nested YAML mappings (``qos_overrides: {/pose: {...}}``) as dotted parameter names."""
    out: Dict[str, Any] = {}
    for key, value in values.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            out.update(flatten_parameters(value, name + '.'))
        else:
            out[name] = value
    return out


def parameter_overrides(values: Mapping[str, Any]) -> List[Parameter]:
    """Build rclpy Parameters for ``Node(parameter_overrides=...)`` from a ros__parameters dict."""
    params = []
    for name, value in flatten_parameters(values).items():
        if isinstance(value, tuple):
            value = list(value)
        params.append(Parameter(name, value=value))
    return params
