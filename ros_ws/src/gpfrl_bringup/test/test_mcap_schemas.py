"""The ros2msg schema text: dependency sections, depth first, each once (no ROS needed)."""

import pytest

from gpfrl_bringup.mcap_schemas import (
    SEPARATOR,
    SchemaError,
    dependencies,
    message_definition,
    split_type,
)

FAKE = {
    ("pkg", "Root"): (
        "# a comment naming other/Type\n"
        "int32 FLAG=3   # a constant\n"
        "string<=8 NAME=abc\n"
        "Header header\n"
        "Inner[] inners\n"
        "other/Leaf[<=4] leaves\n"
        "Inner[3] fixed\n"
        "string<=10 bounded\n"
        "float64[] values\n"
        "uint8 x 5\n"
    ),
    ("pkg", "Inner"): "other/Leaf leaf\nbuiltin_interfaces/Time stamp\n",
    ("other", "Leaf"): "bool on\n",
    ("std_msgs", "Header"): "builtin_interfaces/Time stamp\nstring frame_id\n",
    ("builtin_interfaces", "Time"): "int32 sec\nuint32 nanosec\n",
    ("pkg", "Loop"): "pkg/Loop next\n",
}


def _read(package: str, name: str) -> str:
    try:
        return FAKE[(package, name)]
    except KeyError:
        raise SchemaError(f"no {package}/{name}") from None


def test_dependencies_skip_primitives_constants_and_bounds():
    assert dependencies("pkg", FAKE[("pkg", "Root")]) == [
        ("std_msgs", "Header"),
        ("pkg", "Inner"),
        ("other", "Leaf"),
    ]


def test_definition_is_depth_first_with_each_type_once():
    text = message_definition("pkg/msg/Root", read=_read)
    sections = text.split(SEPARATOR + "\n")
    assert sections[0] == FAKE[("pkg", "Root")]
    names = [s.splitlines()[0] for s in sections[1:]]
    assert names == [
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
        "MSG: pkg/Inner",
        "MSG: other/Leaf",
    ]
    assert sections[3] == "MSG: pkg/Inner\n" + FAKE[("pkg", "Inner")]


def test_bad_names_missing_types_and_recursion_are_errors():
    with pytest.raises(SchemaError, match="not a message type"):
        split_type("pkg/srv/Thing")
    with pytest.raises(SchemaError, match="no pkg/Missing"):
        message_definition("pkg/msg/Missing", read=_read)
    with pytest.raises(SchemaError, match="recursive"):
        message_definition("pkg/msg/Loop", read=_read)


def test_installed_definitions_hold_every_dependency(ros_workspace):
    text = message_definition("sensor_msgs/msg/Range")
    assert text.startswith("# Single range reading")
    assert "\nMSG: std_msgs/Header\n" in text
    assert "\nMSG: builtin_interfaces/Time\n" in text
    assert text.count(SEPARATOR) == 2
    multi = message_definition("std_msgs/msg/Float32MultiArray")
    assert "MSG: std_msgs/MultiArrayLayout" in multi
    assert "MSG: std_msgs/MultiArrayDimension" in multi
    with pytest.raises(SchemaError, match="not in the ament index"):
        message_definition("no_such_pkg/msg/Thing")
