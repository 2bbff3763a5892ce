"""What the simulator nodes share: declared and validated parameters, a clean ``main``."""

from __future__ import annotations

import math
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

_TYPES = {
    bool: ParameterType.PARAMETER_BOOL,
    int: ParameterType.PARAMETER_INTEGER,
    float: ParameterType.PARAMETER_DOUBLE,
    str: ParameterType.PARAMETER_STRING,
}


_NAMES = {bool: "a bool", int: "an integer", float: "a number", str: "a string"}


class ParameterError(ValueError):
    """A parameter with a value the node cannot use; the message names it."""


def check_value(
    name: str, value: Any, kind: type, minimum: float | None = None,
    maximum: float | None = None, strict_min: bool = False,
    choices: Sequence[str] | None = None,
) -> Any:  # fmt: skip
    """``value`` as ``kind`` (an int is a valid float), or ParameterError naming ``name``."""
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise ParameterError(f"parameter '{name}': must be {_NAMES[kind]}, got {value!r}")
    if kind is float and not math.isfinite(value):
        raise ParameterError(f"parameter '{name}': must be finite, got {value!r}")
    if minimum is not None and (value <= minimum if strict_min else value < minimum):
        raise ParameterError(f"parameter '{name}': must be {'>' if strict_min else '>='} "
                             f"{minimum:g}, got {value!r}")  # fmt: skip
    if maximum is not None and value > maximum:
        raise ParameterError(f"parameter '{name}': must be <= {maximum:g}, got {value!r}")
    if choices is not None and value not in choices:
        raise ParameterError(f"parameter '{name}': must be one of {list(choices)}, got {value!r}")
    return value


def declare(
    node: Node, name: str, default: Any, description: str, *, read_only: bool = True,
    **checks: Any,
) -> Any:  # fmt: skip
    """Declare parameter ``name`` (typed from ``default``; a double also takes an integer
    value), validate it with :func:`check_value` and return its value."""
    kind = type(default)
    descriptor = ParameterDescriptor(
        description=description,
        read_only=read_only,
        # doubles are declared dynamically typed so that `-p x:=2` works as 2.0
        dynamic_typing=kind is float,
        type=_TYPES[kind] if kind is not float else ParameterType.PARAMETER_NOT_SET,
    )
    try:
        value = node.declare_parameter(name, default, descriptor).value
    except rclpy.exceptions.InvalidParameterTypeException as error:
        raise ParameterError(f"parameter '{name}': must be {_NAMES[kind]} ({error})") from None
    return check_value(name, value, kind, **checks)


def run(factory: Callable[[], Node], name: str, args: list[str] | None = None) -> int:
    """Initialise rclpy, build the node and spin it until SIGINT or SIGTERM; exit code 0 then,
    2 for a bad parameter (its message on stderr).

    The signals only set an event that the spin loop checks between callbacks (rclpy's own
    handler shuts the context down under a running callback: a busy node, e.g. a lockstep plant
    answering a fast controller, then died with RCLError or hung instead of exiting 0)."""
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    try:
        try:
            node = factory()
        except (ParameterError, ValueError) as error:
            print(f"{name}: {error}", file=sys.stderr, flush=True)
            return 2
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        try:
            while not stop.is_set() and rclpy.ok():
                executor.spin_once(timeout_sec=0.05)
        except ExternalShutdownException:
            pass
        finally:
            close = getattr(node, "close", None)
            if close is not None:
                close()
            executor.shutdown()
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
    print(f"{name}: stopped cleanly", flush=True)
    return 0
