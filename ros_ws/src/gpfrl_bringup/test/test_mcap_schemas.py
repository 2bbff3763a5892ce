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


@pytest.mark.parametrize("name", ["IrReadings", "WheelCommand"])
def test_the_workspace_s_own_messages_decode_from_their_schema_alone(ros_workspace, name):
    """khepera_msgs' types (installed by the workspace, unknown to other tools): the schema
    the recorder writes holds every dependency, and rosbags decodes a message from it."""
    import importlib

    from rclpy.serialization import serialize_message
    from rosbags.typesys import Stores, get_typestore
    from rosbags.typesys.msg import get_types_from_msg

    text = message_definition(f"khepera_msgs/msg/{name}")
    assert "\nMSG: std_msgs/Header\n" in text and "\nMSG: builtin_interfaces/Time\n" in text
    msg = getattr(importlib.import_module("khepera_msgs.msg"), name)()
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = 12, 345, "base_link"
    if name == "IrReadings":
        msg.names, msg.proximity, msg.raw, msg.robot_stamp = ["a", "b"], [0.5, 1.0], [7, 9], 42
    else:
        msg.left, msg.right = 0.25, -0.125
    store = get_typestore(Stores.EMPTY)
    types: dict = {}
    for section in text.split(SEPARATOR):  # what a reader does with the schema
        body = section.strip("\n")
        if body.startswith("MSG: "):
            header, _, body = body.partition("\n")
            types.update(get_types_from_msg(body, header[5:]))
        else:
            types.update(get_types_from_msg(body, f"khepera_msgs/msg/{name}"))
    store.register(types)
    theirs = store.deserialize_cdr(bytes(serialize_message(msg)), f"khepera_msgs/msg/{name}")
    assert (theirs.header.stamp.sec, theirs.header.stamp.nanosec) == (12, 345)
    assert theirs.header.frame_id == "base_link"
    if name == "IrReadings":
        assert list(theirs.names) == ["a", "b"] and list(theirs.raw) == [7, 9]
        assert list(theirs.proximity) == [0.5, 1.0] and theirs.robot_stamp == 42
    else:
        assert (theirs.left, theirs.right) == (0.25, -0.125)


def test_message_classes_resolve_only_among_the_ament_index_s_message_packages(ros_workspace):
    """A type name from data (a file's schema, the graph) is never imported as it is: `this`
    (which prints the Zen of Python when imported) and names that are not ROS names are
    refused, naming the type, without importing anything; the recorder's name is the same."""
    import subprocess
    import sys

    code = """
import sys
from gpfrl_bringup.mcap_schemas import SchemaError
from gpfrl_bringup.recorder import message_class
for name in ["this/msg/Foo", "this/Foo", "os/msg/Path", "sensor_msgs/msg/../Range",
             "sensor_msgs/msg/range", "Sensor_msgs/msg/Range", "sensor_msgs/srv/Range",
             "sensor_msgs/msg/Rangeish", "sensor__msgs/msg/Range"]:
    try:
        message_class(name)
    except SchemaError as error:
        assert name.split("/")[0] in str(error), (name, error)
        print("refused", name)
    else:
        print("RESOLVED", name)
assert "this" not in sys.modules and "os.msg" not in sys.modules
print(message_class("sensor_msgs/msg/Range").__module__)
print(message_class("khepera_msgs/msg/IrReadings").__name__)
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "Beautiful is better than ugly" not in result.stdout
    assert "RESOLVED" not in result.stdout and result.stdout.count("refused ") == 9
    assert result.stdout.endswith("sensor_msgs.msg._range\nIrReadings\n")
