"""The graphs (gpfrl_bringup.graphs: every node an installed executable that takes the
parameters the graph gives it), the launch files built from them (checked statically: `launch`
is not on PyPI) and the parameter files (each loaded by its node, and naming exactly the
parameters the node declares, with their defaults)."""

from __future__ import annotations

import ast
import math
import time
import uuid
from pathlib import Path
from typing import Any

import pytest
import yaml

from gpfrl_bringup import graphs
from gpfrl_bringup.graph_run import command
from gpfrl_bringup.graphs import NodeSpec
from tests.policies import trained_khepera_policy
from tests.rosfixtures import wait_for

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "ros_ws" / "src"
INSTALL = REPO / "ros_ws" / "install"
LAUNCH = SRC / "gpfrl_bringup" / "launch"

# What rclpy declares on every node; the files leave them out.
BUILTIN = {"use_sim_time", "start_type_description_service"}


def _test_values(tmp: Path) -> dict[str, Any]:
    """Argument values that keep a graph here: no real port, nothing written outside tmp, the
    recorder and the live view on."""
    return {
        "port_link": str(tmp / "khepera3_sim"),
        "port": str(tmp / "absent"),
        "policy_file": str(tmp / "policy.npz"),
        "output": str(tmp / "rec"),
        "record": True,
        "live": True,  # the live view too, on a free port
        "live_port": 0,
    }


def _bound(tmp: Path) -> dict[str, tuple[NodeSpec, ...]]:
    """Every graph with every node started (the plant graph once per plant), for ``tmp``."""
    out = {}
    for name, make in graphs.GRAPHS.items():
        graph = make()
        known = {a.name for a in graph.arguments}
        values = {k: v for k, v in _test_values(tmp).items() if k in known}
        if name == "plant":
            for plant in graphs.PLANTS:
                out[plant] = graph.resolve(plant=plant, **values)
        else:
            out[name] = graph.resolve(**values)
    return out


#: executable -> (package, node name, parameter file), every node of every graph
NODES = {
    n.executable: (n.package, n.name, n.param_file)
    for nodes in _bound(Path("/nonexistent")).values()
    for n in nodes
}
PARAM_FILES = {**{exe: (pkg, f) for exe, (pkg, _, f) in NODES.items()},
               "mcap_play": ("gpfrl_bringup", "mcap_play")}  # fmt: skip


def _param_file(package: str, name: str) -> Path:
    return SRC / package / "config" / f"{name}.yaml"


def _file_values(package: str, name: str) -> dict[str, Any]:
    return yaml.safe_load(_param_file(package, name).read_text())["/**"]["ros__parameters"]


# --- the graphs and the launch files ---------------------------------------------------------


def test_every_graph_node_is_installed_with_its_parameter_file_and_parameters() -> None:
    """Each node an installed executable with its installed parameter file, and every
    parameter a graph sets one that the node declares (the file names exactly those), of the
    file's type."""
    for graph, nodes in _bound(Path("/tmp")).items():
        for n in nodes:
            path = INSTALL / n.package / "lib" / n.package / n.executable
            assert path.is_file(), f"{graph}: {path}"
            share = INSTALL / n.package / "share" / n.package / "config" / f"{n.param_file}.yaml"
            assert share.read_bytes() == _param_file(n.package, n.param_file).read_bytes()
            in_file = _file_values(n.package, n.param_file)
            for key, value in n.parameters.items():
                if key == "use_sim_time":  # every rclpy node has it (not in the node's file)
                    assert type(value) is bool, f"{graph}: {n.name}.use_sim_time = {value!r}"
                    continue
                assert key in in_file, f"{graph}: {n.name} has no parameter {key}"
                kind = type(in_file[key])
                ok = type(value) is kind or (kind is float and type(value) is int)
                assert ok, f"{graph}: {n.name}.{key} = {value!r}, the file's is a {kind.__name__}"


def test_graph_arguments_are_checked() -> None:
    graph = graphs.plant()
    assert [n.executable for n in graph.resolve(plant="dc_motor", record=True)] == [
        "mcap_record", "gpfrl_node", "dc_motor_sim"]  # fmt: skip
    assert graph.values(plant="dc_motor")["output"] == "runs/dc_motor"  # a default from another
    assert dict(graph.resolve(seed=3)[0].parameters)["seed"] == 3  # "{seed}" keeps the int
    assert graphs.khepera_sim().values(rate_hz=50)["rate_hz"] == 50.0  # an int for a float
    for bad in ({"plant": "pendulum"}, {"seed": 1.5}, {"learning": "true"}, {"record": 1},
                {"speed": 1.0}):  # fmt: skip
        with pytest.raises(ValueError, match="argument"):
            graph.resolve(**bad)
    with pytest.raises(ValueError, match="argument 'rate_hz': must be finite"):  # the nodes' rules
        graphs.khepera_sim().values(rate_hz=math.inf)
    Arg = graphs.Arg
    with pytest.raises(ValueError, match="names no argument"):
        graphs.Graph("g", "", (), (NodeSpec("p", "e", "n", {"x": "{missing}"}),))
    with pytest.raises(ValueError, match="later argument"):
        graphs.Graph("g", "", (Arg("out", "runs/{plant}", ""), Arg("plant", "a", "")), ())
    recorder = NodeSpec("p", "e", "n", when="record")
    with pytest.raises(ValueError, match="bool argument"):
        graphs.Graph("g", "", (Arg("record", "yes", ""),), (recorder,))


def test_a_graph_string_splits_into_text_and_arguments() -> None:
    """What the launch files turn into text and LaunchConfiguration substitutions."""
    Ref = graphs.Ref
    assert graphs.parts("{plant}_sim") == [Ref("plant"), "_sim"]
    assert graphs.parts("runs/{plant}") == ["runs/", Ref("plant")]
    assert graphs.parts("{a}{b}") == [Ref("a"), Ref("b")]
    assert graphs.parts("arena") == ["arena"]
    assert graphs.fill("{learning}", {"learning": False}) is False
    assert graphs.fill("x_{learning}", {"learning": False}) == "x_false"


def test_the_launch_files_are_the_graphs_and_installed(ros_workspace) -> None:
    """One launch file per graph, each only turning its graph into a launch description: it
    imports the graph and launch_util.launch_description and holds no node, argument or
    parameter of its own."""
    assert {p.name for p in LAUNCH.glob("*.py")} == {f"{g}.launch.py" for g in graphs.GRAPHS}
    installed = ros_workspace / "gpfrl_bringup" / "share" / "gpfrl_bringup" / "launch"
    for name in graphs.GRAPHS:
        path = LAUNCH / f"{name}.launch.py"
        assert (installed / path.name).read_bytes() == path.read_bytes()
        tree = ast.parse(path.read_text())
        imports = {(n.module, a.name) for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
                   for a in n.names}  # fmt: skip
        assert ("gpfrl_bringup.graphs", name) in imports, name
        assert ("gpfrl_bringup.launch_util", "launch_description") in imports, name
        (function,) = [n for n in tree.body if isinstance(n, ast.FunctionDef)]
        assert function.name == "generate_launch_description"
        (body,) = function.body
        assert ast.unparse(body) == f"return launch_description({name}())"
        constants = [n for n in ast.walk(tree) if isinstance(n, ast.Constant)]
        assert all(isinstance(c.value, str) for c in constants)  # the docstring, nothing else
        assert not [n for n in ast.walk(tree) if isinstance(n, ast.Dict | ast.Assign)]


def test_the_readme_table_of_the_launch_files_is_the_graphs() -> None:
    """The README's table is `python -m gpfrl_bringup.graphs`'s output."""
    assert graphs.markdown_table() in (REPO / "README.md").read_text()


def _start_graph(ros_process: Any, nodes: tuple[NodeSpec, ...], tmp: Path) -> tuple[str, dict]:
    """The graph's nodes as `make demo` starts them (graph_run.command), in a namespace."""
    ns = f"/g{uuid.uuid4().hex[:8]}"
    params_dir = tmp / f"params{ns.replace('/', '-')}"
    params_dir.mkdir()
    procs = {}
    for n in nodes:
        procs[n.name] = ros_process(*command(n, params_dir), "-r", f"__ns:={ns}", name=n.name)
    return ns, procs


@pytest.mark.parametrize("graph", ["khepera_sim", "khepera_real", *graphs.PLANTS])
def test_every_node_of_a_graph_starts_with_its_parameters_and_exits_0_on_sigint(
    graph, node_factory, ros_process, tmp_path, ros_workspace
) -> None:
    """Started with its parameter file and the graph's parameters, each node reports the
    graph's values for those and the file's for the others."""
    nodes = _bound(tmp_path)[graph]
    if graph == "khepera_real":  # frozen: it drives a trained policy, and only that
        trained_khepera_policy(Path(_test_values(tmp_path)["policy_file"]))
    ns, procs = _start_graph(ros_process, nodes, tmp_path)
    client = node_factory("param_probe")
    for n in nodes:
        declared = _remote_parameters(client, f"{ns}/{n.name}")
        assert procs[n.name].running(), procs[n.name].output()
        in_file = _file_values(n.package, n.param_file)
        assert set(declared) - BUILTIN == set(in_file), n.name
        for key, value in {**in_file, **n.parameters}.items():
            assert _same(declared[key], value), f"{graph}: {n.name}.{key}: {declared[key]!r}"
    for name, proc in procs.items():
        assert proc.stop() == 0, name  # SIGINT: exit 0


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
        # The service can see the request before its reply writer has matched this client's
        # reader (Fast DDS then drops the reply: "failed to send response (timeout)" in the
        # node's log), so an unanswered request is sent again, up to four times.
        client = client_node.create_client(kind, f"{node}/{service}")
        assert client.wait_for_service(timeout_sec=15.0), f"no {node}/{service}"
        for attempt in range(4):
            future = client.call_async(request)
            try:
                wait_for(future.done, timeout=5.0, what=f"{node}/{service}")
                break
            except AssertionError:
                client.remove_pending_request(future)
                if attempt == 3:
                    raise
        client_node.destroy_client(client)
        return future.result()

    names = list(call(ListParameters, "list_parameters", ListParameters.Request()).result.names)
    out = {}
    for name in names:  # one at a time: an unset string array (topics) answers no value
        values = call(GetParameters, "get_parameters", GetParameters.Request(names=[name])).values
        out[name] = parameter_value_to_python(values[0]) if values else None
    return out


def mine_of(executable: str, overrides: dict[str, Any]) -> dict[str, Any]:
    """The overrides a node started alone gets: the live view's `port` is a TCP port, not the
    driver's serial one (a free one, 0)."""
    return {**overrides, "port": 0} if executable == "foxglove_live" else overrides


def _check_every_node_without_files(node_factory, ros_process, tmp_path) -> None:
    ns = f"/p{uuid.uuid4().hex[:8]}"
    overrides = _test_values(tmp_path)
    procs = {}
    for executable, (package, _, file) in NODES.items():
        args = ["--ros-args", "-r", f"__ns:={ns}"]
        mine = mine_of(executable, overrides)
        for key in set(mine) & set(_file_values(package, file)):
            args += ["-p", f"{key}:={mine[key]}"]
        procs[executable] = ros_process(INSTALL / package / "lib" / package / executable, *args)
    client = node_factory("param_probe")
    for executable, (package, node, file) in NODES.items():
        declared = _remote_parameters(client, f"{ns}/{node}")
        assert procs[executable].running(), procs[executable].output()
        in_file = _file_values(package, file)
        # the file names every declared parameter (use_sim_time aside), and no other
        assert set(declared) - BUILTIN == set(in_file), executable
        for key, value in in_file.items():
            if key not in mine_of(executable, overrides):  # the file's value: the default
                assert _same(declared[key], value), f"{executable}: {key}: {declared[key]!r}"
    for executable, proc in procs.items():
        assert proc.stop() == 0, executable  # SIGINT: exit 0


def test_parameter_files_hold_every_declared_parameter_with_its_default(
    node_factory, ros_process, tmp_path, ros_workspace
) -> None:
    _check_every_node_without_files(node_factory, ros_process, tmp_path)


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


@pytest.mark.parametrize("plant", graphs.PLANTS)
def test_the_lockstep_plant_graph_learns_and_stops_cleanly(
    plant, node_factory, ros_process, tmp_path, ros_workspace
) -> None:
    """The plant graph with its defaults (no recorder): the plant's initial state reaches the
    learner whenever it subscribes, the pair steps, and SIGINT in the middle of it leaves both
    with exit code 0 (as `ros2 launch` does on Ctrl-C) and the policy saved."""
    from std_msgs.msg import UInt64

    nodes = graphs.plant().resolve(plant=plant, policy_file=str(tmp_path / "policy.npz"))
    assert [n.executable for n in nodes] == ["gpfrl_node", f"{plant}_sim"]
    ns, procs = _start_graph(ros_process, nodes, tmp_path)
    steps: list[int] = []
    probe = node_factory("step_probe", namespace=ns)
    probe.create_subscription(UInt64, "gpfrl/step", lambda m: steps.append(m.data), 100)
    wait_for(lambda: steps and steps[-1] >= 200, timeout=30.0, what="200 learning steps")
    for proc in procs.values():  # while they are busy
        assert proc.stop() == 0
    from gpfrl_core import GPFRL

    assert GPFRL.load(tmp_path / "policy.npz").steps >= 200  # saved on SIGINT
