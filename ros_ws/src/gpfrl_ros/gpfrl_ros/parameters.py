"""A node's parameters: one frozen dataclass declares them, :func:`validate` checks them.

Every node of the project describes its parameters once, as a frozen dataclass whose fields
are made with :func:`param` (default, description, bounds, choices)::

    @dataclass(frozen=True)
    class Settings:
        port: str = param("/dev/rfcomm0", "serial port", nonempty=True)
        rate_hz: float = param(20.0, "cycles per second", above=0.0)

:func:`validate` turns a mapping of raw values into that dataclass without any ROS (so it is
tested alone); :func:`declare` declares the fields as ROS parameters of a node, reads the
values given on the command line or in a parameter file and validates them. Every refusal is
a :class:`ParameterError` whose message names the parameter, e.g.
``parameter 'rate_hz': must be > 0, got -1.0``.

The rules are the same for every node: an integer is a valid float (``-p rate_hz:=20``), a
float is never an integer (``-p seed:=1e21`` is refused), only ``true``/``false`` is a bool,
floats must be finite, and a string array is read as a tuple of strings.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:
    from rclpy.node import Node

T = TypeVar("T")

#: The parameter kinds, by the type of the default.
KINDS = (bool, int, float, str, tuple)
_KIND_NAMES = {
    bool: "true or false",
    int: "an integer",
    float: "a number",
    str: "a string",
    tuple: "a list of strings",
}
_META = "gpfrl_ros.param"


class ParameterError(ValueError):
    """A parameter value a node cannot use; the message names the parameter."""


@dataclasses.dataclass(frozen=True)
class ParamSpec:
    """What :func:`param` records about one parameter."""

    kind: type
    description: str
    minimum: float | None = None
    maximum: float | None = None
    above: float | None = None
    choices: tuple[str, ...] | None = None
    nonempty: bool = False
    read_only: bool = True
    check: Callable[[Any], str | None] | None = None

    def constraints(self) -> str:
        """The bounds and choices in words (``> 0``, ``one of a, b``), for descriptions."""
        parts = []
        if self.above is not None:
            parts.append(f"> {self.above:g}")
        if self.minimum is not None:
            parts.append(f">= {self.minimum:g}")
        if self.maximum is not None:
            parts.append(f"<= {self.maximum:g}")
        if self.choices is not None:
            parts.append("one of " + ", ".join(self.choices))
        if self.nonempty:
            parts.append("not empty")
        return ", ".join(parts)


def param(
    default: Any,
    description: str,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    above: float | None = None,
    choices: Sequence[str] | None = None,
    nonempty: bool = False,
    read_only: bool = True,
    check: Callable[[Any], str | None] | None = None,
) -> Any:
    """A dataclass field declaring a parameter.

    The default's type is the parameter's kind (bool, int, float, str, or a tuple of strings
    for a string array). ``minimum``/``maximum`` are inclusive bounds, ``above`` a strict
    lower one; ``choices`` the allowed strings; ``check(value)`` returns an error text or
    None. ``read_only=False`` only for a parameter the node applies when it changes.
    """
    kind = type(default)
    if kind not in KINDS:
        raise TypeError(f"param: unsupported default {default!r} ({kind.__name__})")
    if kind is tuple and not all(isinstance(item, str) for item in default):
        raise TypeError(f"param: a string array needs strings, got {default!r}")
    spec = ParamSpec(
        kind=kind,
        description=description,
        minimum=minimum,
        maximum=maximum,
        above=above,
        choices=tuple(choices) if choices is not None else None,
        nonempty=nonempty,
        read_only=read_only,
        check=check,
    )
    # A problem in the declaration itself shows when the class is defined, not at run time.
    problem = _problem(spec, _coerce(spec, default))
    if problem:
        raise TypeError(f"param: the default {default!r} {problem}")
    return dataclasses.field(default=default, metadata={_META: spec})


def specs(cls: type) -> dict[str, tuple[Any, ParamSpec]]:
    """name -> (default, spec) for every :func:`param` field of the dataclass ``cls``."""
    out = {}
    for f in dataclasses.fields(cls):
        spec = f.metadata.get(_META)
        if spec is None:
            raise TypeError(f"{cls.__name__}.{f.name}: not declared with param()")
        out[f.name] = (f.default, spec)
    return out


def _coerce(spec: ParamSpec, value: Any) -> Any:
    """``value`` as the spec's kind, or a ``_Bad`` marker when it is of another kind."""
    kind = spec.kind
    if kind is bool:
        return value if isinstance(value, bool) else _BAD
    if isinstance(value, bool):
        return _BAD
    if kind is float:
        return float(value) if isinstance(value, int | float) else _BAD
    if kind is int:
        return value if isinstance(value, int) else _BAD
    if kind is str:
        return value if isinstance(value, str) else _BAD
    # a string array: a list or tuple of strings (ROS gives a list)
    if isinstance(value, list | tuple) and all(isinstance(v, str) for v in value):
        return tuple(value)
    return _BAD


_BAD = object()


def _problem(spec: ParamSpec, value: Any) -> str | None:
    """What is wrong with an already coerced value, or None."""
    if value is _BAD:
        return f"must be {_KIND_NAMES[spec.kind]}"
    if spec.kind is float and not math.isfinite(value):
        return "must be finite"
    if spec.kind in (int, float):
        if spec.above is not None and not value > spec.above:
            return f"must be > {spec.above:g}"
        if spec.minimum is not None and value < spec.minimum:
            return f"must be >= {spec.minimum:g}"
        if spec.maximum is not None and value > spec.maximum:
            return f"must be <= {spec.maximum:g}"
    if spec.choices is not None and value not in spec.choices:
        return f"must be one of {', '.join(spec.choices)}"
    if spec.nonempty and len(value) == 0:
        return "must not be empty"
    if spec.check is not None:
        return spec.check(value)
    return None


def check_value(name: str, spec: ParamSpec, value: Any, what: str = "parameter") -> Any:
    """``value`` validated against ``spec`` (an int becomes a float where a float is due), or
    a :class:`ParameterError` naming the ``what`` ``name``."""
    coerced = _coerce(spec, value)
    problem = _problem(spec, coerced)
    if problem:
        raise ParameterError(f"{what} '{name}': {problem}, got {value!r}")
    return coerced


def validate(cls: type[T], values: Mapping[str, Any]) -> T:
    """The settings ``cls`` from raw ``values`` (missing ones take their defaults); raises
    :class:`ParameterError` naming the first bad or unknown parameter."""
    table = specs(cls)
    unknown = sorted(set(values) - set(table))
    if unknown:
        raise ParameterError(
            f"parameter '{unknown[0]}': unknown (known: {', '.join(table)})"
        )
    checked = {
        name: check_value(name, spec, values.get(name, default))
        for name, (default, spec) in table.items()
    }
    return cls(**checked)


def declare(node: Node, cls: type[T]) -> T:
    """Declare every field of ``cls`` as a parameter of ``node``, read and validate them.

    Parameters are declared dynamically typed, so that a value of the wrong type reaches
    :func:`validate` and is refused there with the same message as any other bad value
    (rclpy's own type check would end in an exception naming no rule). Read-only unless the
    field says otherwise. An override for a parameter the node does not have is warned about.
    """
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.exceptions import ParameterException

    values = {}
    for name, (default, spec) in specs(cls).items():
        rules = spec.constraints()
        descriptor = ParameterDescriptor(
            name=name,
            description=f"{spec.description}{f' ({rules})' if rules else ''}",
            read_only=spec.read_only,
            dynamic_typing=True,
        )
        try:
            # ROS cannot type an empty list: such a default is declared unset (None).
            initial = (list(default) or None) if spec.kind is tuple else default
            value = node.declare_parameter(name, initial, descriptor).value
        except ParameterException as error:
            raise ParameterError(f"parameter '{name}': {error}") from None
        if spec.kind is tuple and value is None:
            value = []
        values[name] = value
    unknown = sorted(set(_overrides(node)) - set(values) - {"use_sim_time"})
    if unknown:
        node.get_logger().warning(
            f"ignoring parameter(s) this node does not have: {', '.join(unknown)}"
        )
    return validate(cls, values)


def _overrides(node: Node) -> list[str]:
    """The names of the parameter overrides given to ``node`` (command line, files)."""
    overrides = getattr(node, "_parameter_overrides", None)
    return list(overrides) if isinstance(overrides, Mapping) else []
