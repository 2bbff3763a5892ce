"""The launch files (checked statically: `launch` is not on PyPI) and the parameter files (each
loaded by its node, and naming exactly the parameters the node declares, with their defaults)."""

from __future__ import annotations

import ast
import math
import os
import time
import uuid
from pathlib import Path
from typing import Any

import pytest
import yaml

from tests.rosfixtures import wait_for

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "ros_ws" / "src"
INSTALL = REPO / "ros_ws" / "install"
LAUNCH = SRC / "gpfrl_bringup" / "launch"
LAUNCH_FILES = ["khepera_sim", "khepera_real", "cartpole", "dc_motor"]

# node executable -> (package, node name, parameter file)
NODES = {
    "khepera_sim": ("gpfrl_sim", "khepera_sim", "khepera_sim"),
    "cartpole_sim": ("gpfrl_sim", "cartpole_sim", "cartpole_sim"),
    "dc_motor_sim": ("gpfrl_sim", "dc_motor_sim", "dc_motor_sim"),
    "khepera_driver": ("khepera_driver", "khepera_driver", "khepera_driver"),
    "gpfrl_node": ("gpfrl_core", "gpfrl_node", "gpfrl_node"),
    "mcap_record": ("gpfrl_bringup", "mcap_recorder", "mcap_record"),
}
PARAM_FILES = {**{exe: (pkg, f) for exe, (pkg, _, f) in NODES.items()},
               "mcap_play": ("gpfrl_bringup", "mcap_play")}  # fmt: skip


# What rclpy declares on every node; the files leave them out.
BUILTIN = {"use_sim_time", "start_type_description_service"}


def _param_file(package: str, name: str) -> Path:
    return SRC / package / "config" / f"{name}.yaml"


def _file_values(package: str, name: str) -> dict[str, Any]:
    return yaml.safe_load(_param_file(package, name).read_text())["/**"]["ros__parameters"]


# --- the launch files, statically ----------------------------------------------------------


class LaunchFile:
    """What a launch file says: its arguments, its nodes and their parameters."""

    def __init__(self, path: Path) -> None:
        source = path.read_text()
        compile(source, str(path), "exec")  # it compiles
        self.tree = ast.parse(source)
        self.constants = {
            t.id: n.value.value
            for n in self.tree.body
            if isinstance(n, ast.Assign) and isinstance(n.value, ast.Constant)
            for t in n.targets
            if isinstance(t, ast.Name)
        }
        calls = [n for n in ast.walk(self.tree) if isinstance(n, ast.Call)]
        self.arguments = {
            self.text(c.args[0]): self.text(self.keyword(c, "default_value"))
            for c in calls
            if self.name(c) == "DeclareLaunchArgument"
        }
        # LaunchConfiguration("x"), and arg("x", type) (the files' helper that wraps one)
        self.used = {
            self.text(c.args[0])
            for c in calls
            if self.name(c) in ("LaunchConfiguration", "arg")
            and isinstance(c.args[0], ast.Constant)
        }
        self.nodes = [c for c in calls if self.name(c) == "Node"]

    @staticmethod
    def name(call: ast.Call) -> str:
        return call.func.id if isinstance(call.func, ast.Name) else ""

    @staticmethod
    def keyword(call: ast.Call, name: str) -> ast.expr:
        (value,) = [k.value for k in call.keywords if k.arg == name]
        return value

    def text(self, node: ast.expr) -> Any:
        """A constant, a module constant, or an f-string of those."""
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.Name):
            return self.constants[node.id]
        if isinstance(node, ast.JoinedStr):
            return "".join(
                str(self.text(v.value if isinstance(v, ast.FormattedValue) else v))
                for v in node.values
            )
        raise AssertionError(f"not a constant: {ast.dump(node)}")

    def node(self, executable: str) -> ast.Call:
        (call,) = [n for n in self.nodes if self.text(self.keyword(n, "executable")) == executable]
        return call

    def parameters(self, node: ast.Call) -> tuple[tuple[str, str], dict[str, Any]]:
        """The node's parameter file (package, name) and its overrides (constants as values,
        launch arguments as ("arg", name, type))."""
        entries = self.keyword(node, "parameters").elts
        call = entries[0]
        assert isinstance(call, ast.Call) and self.name(call) == "config", "a file comes first"
        file = (self.text(call.args[0]), self.text(call.args[1]))
        overrides: dict[str, Any] = {}
        for entry in entries[1:]:
            assert isinstance(entry, ast.Dict)
            for key, value in zip(entry.keys, entry.values, strict=True):
                if isinstance(value, ast.Call) and self.name(value) == "arg":
                    overrides[self.text(key)] = ("arg", self.text(value.args[0]), value.args[1].id)
                else:
                    overrides[self.text(key)] = self.text(value)
        return file, overrides


@pytest.fixture(scope="module", params=LAUNCH_FILES)
def launch_file(request: pytest.FixtureRequest) -> tuple[str, LaunchFile]:
    return request.param, LaunchFile(LAUNCH / f"{request.param}.launch.py")


def test_launch_files_are_installed(launch_file, ros_workspace) -> None:
    name, _ = launch_file
    installed = ros_workspace / "gpfrl_bringup" / "share" / "gpfrl_bringup" / "launch"
    assert (installed / f"{name}.launch.py").read_bytes() == (
        LAUNCH / f"{name}.launch.py"
    ).read_bytes()


def test_every_node_is_an_installed_executable_with_its_installed_parameter_file(
    launch_file, ros_workspace
) -> None:
    _, lf = launch_file
    assert lf.nodes
    for node in lf.nodes:
        package = lf.text(lf.keyword(node, "package"))
        executable = lf.text(lf.keyword(node, "executable"))
        path = ros_workspace / package / "lib" / package / executable
        assert path.is_file() and os.access(path, os.X_OK), path
        (file_package, file_name), overrides = lf.parameters(node)
        assert (file_package, file_name) == PARAM_FILES[executable]
        share = ros_workspace / package / "share" / package / "config" / f"{file_name}.yaml"
        assert share.read_bytes() == _param_file(file_package, file_name).read_bytes()
        # every override names a parameter of the node (the file lists exactly those)
        assert set(overrides) <= set(_file_values(file_package, file_name)), executable
        for value in overrides.values():
            if isinstance(value, tuple):
                assert value[1] in lf.arguments, f"{executable}: undeclared argument {value[1]}"
    assert lf.used <= set(lf.arguments), "a LaunchConfiguration without its argument"


EXPECTED = {
    "khepera_sim": {
        "arguments": {"world": "arena", "port_link": "/tmp/khepera3_sim", "rate_hz": "100.0",
                      "learning": "true", "policy_file": "", "output": "runs/recording",
                      "record": "true"},
        "nodes": {
            "khepera_sim": {"step_on_request": True, "control_period": 0.05,
                            "world": ("arg", "world", "str"),
                            "port_link": ("arg", "port_link", "str")},
            "khepera_driver": {"port": ("arg", "port_link", "str"), "command_timeout": 5.0,
                               "lockstep": True, "rate_hz": ("arg", "rate_hz", "float")},
            "gpfrl_node": {"task": "khepera_avoidance", "learning": ("arg", "learning", "bool"),
                           "policy_file": ("arg", "policy_file", "str")},
            "mcap_record": {"output": ("arg", "output", "str")},
        },
    },
    "khepera_real": {
        "arguments": {"port": "/dev/rfcomm0", "max_wheel_speed": "0.05", "learning": "false",
                      "policy_file": "", "rate_hz": "20.0"},
        "nodes": {
            "khepera_driver": {"port": ("arg", "port", "str"),
                               "max_wheel_speed": ("arg", "max_wheel_speed", "float")},
            "gpfrl_node": {"task": "khepera_avoidance", "learning": ("arg", "learning", "bool"),
                           "policy_file": ("arg", "policy_file", "str")},
            "mcap_record": {"output": ("arg", "output", "str")},
        },
    },
    "cartpole": {"arguments": {"learning": "true"},
                 "nodes": {"cartpole_sim": {"lockstep": True},
                           "gpfrl_node": {"task": "cartpole"},
                           "mcap_record": {"output": ("arg", "output", "str")}}},
    "dc_motor": {"arguments": {"learning": "true"},
                 "nodes": {"dc_motor_sim": {"lockstep": True},
                           "gpfrl_node": {"task": "dc_motor"},
                           "mcap_record": {"output": ("arg", "output", "str")}}},
}  # fmt: skip


def test_each_launch_file_starts_the_graph_it_is_for(launch_file) -> None:
    """The nodes, arguments and settings the docs promise (khepera_sim: the graph of
    `make demo`, gpfrl_bringup.khepera_demo)."""
    name, lf = launch_file
    expected = EXPECTED[name]
    assert lf.arguments.items() >= expected["arguments"].items()
    executables = {lf.text(lf.keyword(n, "executable")) for n in lf.nodes}
    assert executables == set(expected["nodes"])
    for executable, overrides in expected["nodes"].items():
        _, actual = lf.parameters(lf.node(executable))
        assert actual.items() >= overrides.items(), executable
    if "mcap_record" in executables:  # optional, on the `record` argument
        condition = lf.keyword(lf.node("mcap_record"), "condition")
        assert ast.unparse(condition) == "IfCondition(LaunchConfiguration('record'))"
        assert lf.arguments["record"] in ("true", "false")


def test_the_simulated_graph_is_the_demos() -> None:
    """khepera_demo.py starts the same executables with the same fixed settings."""
    demo = (SRC / "gpfrl_bringup" / "gpfrl_bringup" / "khepera_demo.py").read_text()
    for text in ('executable("gpfrl_sim", "khepera_sim")', '"step_on_request:=true"',
                 '"control_period:=0.05"', 'executable("khepera_driver", "khepera_driver")',
                 '"lockstep:=true"', '"command_timeout:=5.0"', '"task:=khepera_avoidance"',
                 'executable("gpfrl_bringup", "mcap_record")', "default=100.0"):  # fmt: skip
        assert text in demo, text


# --- the parameter files --------------------------------------------------------------------


@pytest.mark.parametrize("executable", sorted(PARAM_FILES))
def test_parameter_file_form_and_comments(executable: str) -> None:
    package, name = PARAM_FILES[executable]
    path = _param_file(package, name)
    data = yaml.safe_load(path.read_text())
    assert list(data) == ["/**"] and list(data["/**"]) == ["ros__parameters"]
    values = data["/**"]["ros__parameters"]
    assert values and all(isinstance(v, bool | int | float | str | list) for v in values.values())
    lines = path.read_text().splitlines()
    for key in values:  # each parameter is documented by the comment above it
        (index,) = [i for i, line in enumerate(lines) if line.strip().startswith(f"{key}:")]
        assert lines[index - 1].strip().startswith("#"), f"{path.name}: {key} has no comment"


def _same(a: Any, b: Any) -> bool:
    """Equal as parameter values: an int equals a float of the same value, never a bool; an
    unset string array (None) is the empty list the nodes read it as."""
    a, b = ([] if a is None else a), ([] if b is None else b)
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if isinstance(a, int | float) and isinstance(b, int | float):
        return math.isclose(a, b, rel_tol=1e-12)
    return list(a) == list(b) if isinstance(a, list | tuple) else a == b


def _remote_parameters(client_node: Any, node: str) -> dict[str, Any]:
    """A running node's declared parameters and values, over its parameter services."""
    from rcl_interfaces.srv import GetParameters, ListParameters
    from rclpy.parameter import parameter_value_to_python

    def call(kind: Any, service: str, request: Any) -> Any:
        client = client_node.create_client(kind, f"{node}/{service}")
        assert client.wait_for_service(timeout_sec=15.0), f"no {node}/{service}"
        future = client.call_async(request)
        wait_for(future.done, timeout=10.0, what=f"{node}/{service}")
        client_node.destroy_client(client)
        return future.result()

    names = list(call(ListParameters, "list_parameters", ListParameters.Request()).result.names)
    out = {}
    for name in names:  # one at a time: an unset string array (topics) answers no value
        values = call(GetParameters, "get_parameters", GetParameters.Request(names=[name])).values
        out[name] = parameter_value_to_python(values[0]) if values else None
    return out


def _overrides(executable: str, tmp: Path) -> dict[str, str]:
    """What each node needs to start here: no real port, nothing written outside tmp."""
    return {
        "khepera_sim": {"port_link": str(tmp / "khepera3_sim")},
        "khepera_driver": {"port": str(tmp / "absent")},  # stays up, retrying
        "gpfrl_node": {"policy_file": str(tmp / "policy.npz")},
        "mcap_record": {"output": str(tmp / "rec")},
    }.get(executable, {})


def _start_all(ros_process: Any, tmp: Path, with_files: bool) -> tuple[str, dict[str, Any]]:
    ns = f"/p{uuid.uuid4().hex[:8]}"
    procs = {}
    for executable, (package, _, file) in NODES.items():
        args = ["--ros-args", "-r", f"__ns:={ns}"]
        if with_files:
            args += ["--params-file", str(INSTALL / package / "share" / package / "config"
                                          / f"{file}.yaml")]  # fmt: skip
        for key, value in _overrides(executable, tmp).items():
            args += ["-p", f"{key}:={value}"]
        procs[executable] = ros_process(INSTALL / package / "lib" / package / executable, *args)
    return ns, procs


def _check_every_node(node_factory, ros_process, tmp_path, with_files: bool) -> None:
    ns, procs = _start_all(ros_process, tmp_path, with_files)
    client = node_factory("param_probe")
    for executable, (package, node, file) in NODES.items():
        declared = _remote_parameters(client, f"{ns}/{node}")
        assert procs[executable].running(), procs[executable].output()
        in_file = _file_values(package, file)
        # the file names every declared parameter (use_sim_time aside), and no other
        assert set(declared) - BUILTIN == set(in_file), executable
        overridden = _overrides(executable, tmp_path)
        for key, value in in_file.items():
            if key not in overridden:  # the file's value is the node's default
                assert _same(declared[key], value), f"{executable}: {key}: {declared[key]!r}"
    for executable, proc in procs.items():
        assert proc.stop() == 0, executable  # SIGINT: exit 0


def test_parameter_files_hold_every_declared_parameter_with_its_default(
    node_factory, ros_process, tmp_path, ros_workspace
) -> None:
    _check_every_node(node_factory, ros_process, tmp_path, with_files=False)


def test_every_node_starts_with_its_parameter_file_and_exits_0_on_sigint(
    node_factory, ros_process, tmp_path, ros_workspace
) -> None:
    _check_every_node(node_factory, ros_process, tmp_path, with_files=True)


def _tiny_recording(path: Path) -> Path:
    """One std_msgs/String message in an MCAP file as the recorder writes it."""
    from mcap.writer import Writer
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from gpfrl_bringup.mcap_schemas import message_definition

    with path.open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="ros2", library="test")
        definition = message_definition("std_msgs/msg/String").encode()
        schema = writer.register_schema("std_msgs/msg/String", "ros2msg", definition)
        channel = writer.register_channel("/chatter", "cdr", schema)
        now = time.time_ns()
        writer.add_message(channel, now, serialize_message(String(data="hi")), now)
        writer.finish()
    return path


def test_the_player_declares_what_its_file_names_and_plays_with_it(
    ros_context, ros_process, tmp_path, ros_workspace
) -> None:
    from gpfrl_bringup.player import McapPlayer

    recording = _tiny_recording(tmp_path / "tiny.mcap")
    player = McapPlayer(context=ros_context, cli_args=["--ros-args", "-p", f"input:={recording}"])
    try:
        names = player.list_parameters([], 0).names
        # an unset string array (topics) reads as None here, as [] in the node
        declared = {n: player.get_parameter_or(n).value for n in names}
    finally:
        player.destroy_node()
    in_file = _file_values("gpfrl_bringup", "mcap_play")
    assert set(declared) - BUILTIN == set(in_file)
    for key, value in in_file.items():
        if key != "input":
            assert _same(declared[key], value), key
    config = INSTALL / "gpfrl_bringup" / "share" / "gpfrl_bringup" / "config" / "mcap_play.yaml"
    executable = INSTALL / "gpfrl_bringup" / "lib" / "gpfrl_bringup" / "mcap_play"
    play = ros_process(executable, "--ros-args", "--params-file", config,
                       "-p", f"input:={recording}")  # fmt: skip
    wait_for(lambda: not play.running(), timeout=20.0, what="the player to finish")
    assert play.stop() == 0 and "published 1 messages" in play.output(), play.output()


@pytest.mark.parametrize("name", ["cartpole", "dc_motor"])
def test_the_lockstep_launch_graph_learns_and_stops_cleanly(
    name, node_factory, ros_process, tmp_path, ros_workspace
) -> None:
    """The plant and the learner with the launch file's files and settings (its arguments'
    defaults): the plant's initial state reaches the learner whenever it subscribes, the pair
    steps, and SIGINT in the middle of it leaves both with exit code 0 (as `ros2 launch` does
    on Ctrl-C)."""
    from std_msgs.msg import UInt64

    lf = LaunchFile(LAUNCH / f"{name}.launch.py")
    ns = f"/g{uuid.uuid4().hex[:8]}"
    procs = []
    for node in lf.nodes:
        executable = lf.text(lf.keyword(node, "executable"))
        if executable == "mcap_record":  # record:=false by default
            continue
        package = lf.text(lf.keyword(node, "package"))
        (file_package, file), overrides = lf.parameters(node)
        config = INSTALL / file_package / "share" / file_package / "config" / f"{file}.yaml"
        args = ["--ros-args", "-r", f"__ns:={ns}", "--params-file", str(config)]
        for key, value in overrides.items():
            if isinstance(value, tuple):
                value = lf.arguments[value[1]]
            if key == "policy_file":
                value = str(tmp_path / "policy.npz")
            if value != "":
                args += ["-p", f"{key}:={str(value).lower() if isinstance(value, bool) else value}"]
        procs.append(ros_process(INSTALL / package / "lib" / package / executable, *args))
    steps: list[int] = []
    probe = node_factory("step_probe", namespace=ns)
    probe.create_subscription(UInt64, "gpfrl/step", lambda m: steps.append(m.data), 100)
    wait_for(lambda: steps and steps[-1] >= 200, timeout=30.0, what="200 learning steps")
    for proc in procs:  # while they are busy
        assert proc.stop() == 0
    from gpfrl_core import GPFRL

    assert GPFRL.load(tmp_path / "policy.npz").steps >= 200  # saved on SIGINT
