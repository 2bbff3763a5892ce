"""Declaring a node's parameters up front, with descriptors, and checking their values."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter


class ParameterError(ValueError):
    """A parameter with a value the node cannot use; the message names the parameter."""


_TYPES = {
    bool: Parameter.Type.BOOL,
    int: Parameter.Type.INTEGER,
    float: Parameter.Type.DOUBLE,
    str: Parameter.Type.STRING,
    list: Parameter.Type.STRING_ARRAY,
}


def declare(
    node: Node,
    name: str,
    default: Any,
    description: str,
    check: Callable[[Any], str | None] | None = None,
    minimum: float | None = None,
) -> Any:
    """Declare ``name`` (typed by ``default``; a list is a string array) and return its value.

    ``minimum`` adds a range to the descriptor (and is checked); ``check(value)`` returns an
    error text or None. An empty string array (``-p name:="[]"``, which ROS cannot type) and a
    missing value read as ``[]``. Raises :class:`ParameterError` naming the parameter.
    """
    kind = _TYPES[type(default)]
    descriptor = ParameterDescriptor(name=name, type=kind.value, description=description)
    if minimum is not None and kind is Parameter.Type.INTEGER:
        descriptor.integer_range = [IntegerRange(from_value=int(minimum), to_value=2**62, step=0)]
    elif minimum is not None and kind is Parameter.Type.DOUBLE:
        descriptor.floating_point_range = [
            FloatingPointRange(from_value=float(minimum), to_value=1e300, step=0.0)
        ]
    try:
        if kind is Parameter.Type.STRING_ARRAY:
            value = node.declare_parameter(name, kind, descriptor).value
            value = list(value) if value is not None else list(default)
        else:
            value = node.declare_parameter(name, default, descriptor).value
    except ParameterException as error:  # wrong type, out of range: rclpy names it
        raise ParameterError(f"parameter '{name}': {error}") from None
    if minimum is not None and value < minimum:
        raise ParameterError(f"parameter '{name}': must be >= {minimum:g}, got {value!r}")
    problem = check(value) if check else None
    if problem:
        raise ParameterError(f"parameter '{name}': {problem}, got {value!r}")
    return value
