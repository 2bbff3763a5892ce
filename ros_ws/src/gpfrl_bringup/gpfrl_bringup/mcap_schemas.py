"""Full ``ros2msg`` message definitions, as MCAP's ROS 2 profile and rosbag2 write them.

A schema's data is the root type's ``.msg`` text, followed, for every type it depends on
(depth first, each once), by a line of 80 ``=``, a line ``MSG: pkg/Type`` and that type's
``.msg`` text. Foxglove, ``mcap_ros2`` and ``rosbags`` decode messages with that text alone;
rosbag2 only reads the schema name.

The ``.msg`` files are found through the ament index (``<prefix>/share/<pkg>/msg/<Type>.msg``),
which covers a ROS 2 install and the PyPI wheels alike. Nothing here needs a running node.

>>> text = message_definition("sensor_msgs/msg/Range")
>>> "MSG: std_msgs/Header" in text and "MSG: builtin_interfaces/Time" in text
True
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
PROFILE = "ros2"
SEPARATOR = "=" * 80

#: Field types that need no definition of their own (``string<=N`` and ``wstring<=N`` too).
PRIMITIVES = frozenset(
    {
        "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
        "int32", "uint32", "int64", "uint64", "string", "wstring",
        "time", "duration",  # ROS 1 spellings; ROS 2 files use builtin_interfaces
    }
)  # fmt: skip

#: ROS 2 names (as rosidl checks them): packages lower case with single inner underscores,
#: types CamelCase. Nothing else is ever looked up, opened or imported.
_PACKAGE = re.compile(r"^[a-z][a-z0-9_]*$")
_TYPE = re.compile(r"^[A-Z][A-Za-z0-9]*$")


class SchemaError(LookupError):
    """A message type whose definition (or one of its dependencies') cannot be built."""


def split_type(type_name: str) -> tuple[str, str]:
    """``("pkg", "Type")`` from ``pkg/msg/Type`` or ``pkg/Type``.

    Raises :class:`SchemaError` for anything else (services, actions, malformed names): the
    package must be a ROS package name (``[a-z][a-z0-9_]*``, no ``__``, no trailing ``_``),
    the type a ROS type name (``[A-Z][A-Za-z0-9]*``).
    """
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        parts = [parts[0], parts[2]]
    if (
        len(parts) != 2
        or not _PACKAGE.match(parts[0])
        or "__" in parts[0]
        or parts[0].endswith("_")
        or not _TYPE.match(parts[1])
    ):
        raise SchemaError(f"not a message type name (pkg/msg/Type): {type_name!r}")
    return parts[0], parts[1]


def message_class(type_name: str) -> Any:
    """The Python class of the message type ``pkg/msg/Type`` (or ``pkg/Type``).

    A type name comes from data (a recording's schema, the graph), so it is resolved only
    among the message packages of the ament index: the name must be a ROS type name
    (:func:`split_type`) and ``<prefix>/share/<pkg>/msg/<Type>.msg`` must exist under an
    ``AMENT_PREFIX_PATH`` prefix (:func:`find_msg_file`); only then is ``<pkg>.msg``
    imported. Raises :class:`SchemaError` naming the type otherwise, having imported nothing.
    """
    package, name = split_type(type_name)
    find_msg_file(package, name)
    try:
        kind = getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError) as error:
        raise SchemaError(
            f"{package}/msg/{name}: defined in the ament index, but its Python module "
            f"{package}.msg does not provide it ({error})"
        ) from None
    fields = getattr(kind, "get_fields_and_field_types", None)
    if not isinstance(kind, type) or not callable(fields):
        raise SchemaError(f"{package}/msg/{name}: {package}.msg.{name} is not a message class")
    return kind


def find_msg_file(package: str, name: str) -> Path:
    """The installed ``.msg`` file of ``package/msg/name``, found through the ament index."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        share = Path(get_package_share_directory(package))
    except (PackageNotFoundError, ValueError, LookupError) as error:
        raise SchemaError(
            f"{package}/msg/{name}: package {package!r} is not in the ament index "
            "(is AMENT_PREFIX_PATH set, i.e. the ROS environment sourced?)"
        ) from error
    path = share / "msg" / f"{name}.msg"
    if not path.is_file():
        raise SchemaError(f"{package}/msg/{name}: no definition file {path}")
    return path


def _base_type(field_type: str) -> str:
    """A field type without array (``[]``, ``[N]``, ``[<=N]``) or string bounds (``<=N``)."""
    base = field_type.split("[", 1)[0]
    return base.split("<=", 1)[0]


def dependencies(package: str, text: str) -> list[tuple[str, str]]:
    """The complex types the fields of a definition (of type in ``package``) refer to, in order.

    Constants (``TYPE NAME=VALUE``) are primitives and add nothing; an unqualified name is a
    type of the same package, but for ``Header`` (``std_msgs/Header``).
    """
    found: list[tuple[str, str]] = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        words = line.split()
        if len(words) < 2:
            raise SchemaError(f"{package}: cannot parse definition line {raw!r}")
        base = _base_type(words[0])
        if base in PRIMITIVES:
            continue
        if "/" in base:
            dep = split_type(base)
        elif base == "Header":
            dep = ("std_msgs", "Header")
        else:
            dep = (package, base)
        if dep not in found:
            found.append(dep)
    return found


def message_definition(type_name: str, read: Callable[[str, str], str] | None = None) -> str:
    """The full ``ros2msg`` definition of ``type_name`` (``pkg/msg/Type``), dependencies included.

    ``read(package, name)`` returns a type's ``.msg`` text (default: the installed file).
    Raises :class:`SchemaError` when a definition is missing or a type refers to itself.
    """
    if read is None:
        read = _read_installed
    root = split_type(type_name)
    sections: list[str] = []
    done: set[tuple[str, str]] = set()

    def visit(dep: tuple[str, str], chain: tuple[tuple[str, str], ...]) -> None:
        for child in dependencies(dep[0], texts(dep)):
            if child in chain:
                where = f"{child[0]}/{child[1]}"
                raise SchemaError(f"{type_name}: recursive definition through {where}")
            if child in done:
                continue
            done.add(child)
            sections.append(f"{SEPARATOR}\nMSG: {child[0]}/{child[1]}\n{texts(child)}")
            visit(child, (*chain, child))

    cache: dict[tuple[str, str], str] = {}

    def texts(dep: tuple[str, str]) -> str:
        if dep not in cache:
            cache[dep] = read(*dep).rstrip("\n")
        return cache[dep]

    done.add(root)
    visit(root, (root,))
    return "\n".join([texts(root), *sections]) + "\n"


def _read_installed(package: str, name: str) -> str:
    return find_msg_file(package, name).read_text(encoding="utf-8")
