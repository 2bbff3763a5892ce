"""Every node graph of the project, once, as data (no ROS import): the launch files, ``make demo``
and the tests are built from these.

A :class:`Graph` has arguments (a launch file's ``name:=value``, the demo's options) and nodes
(:class:`NodeSpec`: package, executable, node name, parameter file, parameters, remappings). A
string may name arguments in braces: ``"{seed}"`` alone is the argument's value with its type,
``"runs/{plant}"`` is text. :meth:`Graph.resolve` gives the nodes with every value filled in (the
pip path starts those); :mod:`gpfrl_bringup.launch_util` turns the same braces into launch
substitutions. Each node also loads its parameter file ``share/<package>/config/<param_file>.yaml``
first, so only what a graph changes is written here.

    python -m gpfrl_bringup.graphs     # the README's table of the launch files
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

from gpfrl_ros.parameters import ParamSpec, check_value

Value = bool | int | float | str
_FIELD = re.compile(r"\{(\w+)\}")


def _frozen(mapping: Mapping[str, Value]) -> Mapping[str, Value]:
    return MappingProxyType(dict(mapping))


@dataclass(frozen=True)
class Arg:
    """A graph argument: its default fixes its type (a bool, int, float or str)."""

    name: str
    default: Value
    description: str
    choices: tuple[str, ...] = ()

    @property
    def type(self) -> type:
        return type(self.default)

    def check(self, value: object) -> Value:
        """``value`` as this argument's type, by the nodes' parameter rules (``gpfrl_ros``): an
        int is fine for a float, nothing else mixes, floats are finite; a ParameterError (a
        ValueError) naming the argument otherwise."""
        spec = ParamSpec(kind=self.type, description=self.description,
                         choices=self.choices or None)  # fmt: skip
        return check_value(self.name, spec, value, what="argument")


@dataclass(frozen=True)
class NodeSpec:
    """One node: ``package``'s ``executable`` as node ``name``, loading the parameter file
    ``param_file`` (the executable's name when empty), then ``parameters``; started only when the
    bool argument ``when`` is true (none: always)."""

    package: str
    executable: str
    name: str
    parameters: Mapping[str, Value] = field(default_factory=dict)
    remappings: tuple[tuple[str, str], ...] = ()
    param_file: str = ""
    when: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "parameters", _frozen(self.parameters))
        if not self.param_file:
            object.__setattr__(self, "param_file", self.executable)


@dataclass(frozen=True)
class Graph:
    """The nodes a launch file starts (in this order) and the arguments they read."""

    name: str
    summary: str
    arguments: tuple[Arg, ...]
    nodes: tuple[NodeSpec, ...]

    def __post_init__(self) -> None:
        names = [a.name for a in self.arguments]
        if len(set(names)) != len(names):
            raise ValueError(f"graph {self.name}: an argument twice")
        for text in self.texts():
            if set(fields(text)) - set(names):
                raise ValueError(f"graph {self.name}: {text!r} names no argument of it")
        for i, a in enumerate(self.arguments):
            if set(fields(a.default)) - set(names[:i]):
                raise ValueError(f"graph {self.name}: {a.name}'s default names a later argument")
        for n in self.nodes:
            if n.when and type(self.argument(n.when).default) is not bool:
                raise ValueError(f"graph {self.name}: {n.name} must start on a bool argument")

    def texts(self) -> list[str]:
        """Every string of the graph that may name arguments."""
        out = [a.default for a in self.arguments if isinstance(a.default, str)]
        for n in self.nodes:
            out += [n.executable, n.name, n.param_file, *(v for pair in n.remappings for v in pair)]
            out += [v for v in n.parameters.values() if isinstance(v, str)]
        return out

    def argument(self, name: str) -> Arg:
        (arg,) = [a for a in self.arguments if a.name == name]
        return arg

    def values(self, **overrides: Value) -> dict[str, Value]:
        """Every argument's value: ``overrides`` (checked against its type and choices) or the
        default (whose braces name earlier arguments)."""
        unknown = set(overrides) - {a.name for a in self.arguments}
        if unknown:
            raise ValueError(f"{self.name}: no argument {', '.join(sorted(unknown))}")
        values: dict[str, Value] = {}
        for a in self.arguments:
            if a.name in overrides:
                values[a.name] = a.check(overrides[a.name])
            else:
                values[a.name] = a.check(fill(a.default, values))
        return values

    def resolve(self, **overrides: Value) -> tuple[NodeSpec, ...]:
        """The nodes that start with these argument values, every brace filled in."""
        values = self.values(**overrides)
        out = []
        for n in self.nodes:
            if n.when and not values[n.when]:
                continue
            out.append(replace(
                n, executable=str(fill(n.executable, values)), name=str(fill(n.name, values)),
                param_file=str(fill(n.param_file, values)), when="",
                parameters={k: fill(v, values) for k, v in n.parameters.items()},
                remappings=tuple((str(fill(a, values)), str(fill(b, values)))
                                 for a, b in n.remappings),
            ))  # fmt: skip
        return tuple(out)


def fields(text: Value) -> list[str]:
    """The arguments a string names in braces."""
    return _FIELD.findall(text) if isinstance(text, str) else []


@dataclass(frozen=True)
class Ref:
    """The value of the argument ``name``, in :func:`parts`."""

    name: str


def parts(text: str) -> list[str | Ref]:
    """``text`` split into literal pieces and argument references, in order: what a launch file
    turns into text and ``LaunchConfiguration`` substitutions."""
    pieces = _FIELD.split(text)  # literal, name, literal, name, ..., literal
    return [Ref(p) if i % 2 else p for i, p in enumerate(pieces) if p or i % 2]


def fill(value: Value, values: Mapping[str, Value]) -> Value:
    """``value`` with its braces filled in: ``"{x}"`` alone is x's value as it is."""
    if not isinstance(value, str) or not fields(value):
        return value
    match = _FIELD.fullmatch(value)
    if match:
        return values[match.group(1)]
    return _FIELD.sub(lambda m: launch_text(values[m.group(1)]), value)


def launch_text(value: Value) -> str:
    """A value as a launch argument writes it (``true``, ``0.05``, ``arena``)."""
    return str(value).lower() if isinstance(value, bool) else str(value)


# --- the graphs ------------------------------------------------------------------------------

TASK = "khepera_avoidance"  # the learner's task on the robot and in the simulator
PLANTS = ("cartpole", "dc_motor")


def _learning(default: bool) -> Arg:
    return Arg("learning", default, "true: learn; false: only exploit the policy")


def _policy_file(task: str) -> Arg:
    return Arg("policy_file", "", f"policy (.npz) loaded if it exists and saved; empty: "
               f"$ROS_HOME/gpfrl/{task}_policy.npz")  # fmt: skip


def _record(default: bool, output: str) -> tuple[Arg, Arg]:
    return (Arg("record", default, "record every topic to MCAP (true/false)"),
            Arg("output", output, "folder of the MCAP recording"))  # fmt: skip


RECORDER = NodeSpec("gpfrl_bringup", "mcap_record", "mcap_recorder",
                    {"output": "{output}"}, when="record")  # fmt: skip


def khepera_sim() -> Graph:
    """The Khepera graph in the simulator (``make demo``'s): the simulated robot behind a
    pseudo-terminal, advancing one control period per sensor request; the real driver on it in
    lock-step with the learner (each reading waits for its command, so a run depends on its seed
    only); the learner; the robot's markers for a 3D view; the recorder; with ``live`` the live
    view (``foxglove_live``). With ``sim_time`` the driver, the learner, the markers, the live
    view and the recorder run on the simulator's clock (``/clock``): every stamp and the
    recording's log times are simulated time."""
    return Graph(
        name="khepera_sim",
        summary="the graph of `make demo`",
        arguments=(
            Arg("world", "arena", "world: arena, empty, corridor or a YAML file"),
            Arg("port_link", "/tmp/khepera3_sim", "symlink to the simulator's pseudo-terminal"),
            Arg("seed", 0, "seed of the simulator and of the learner"),
            Arg("rate_hz", 100.0, "driver cycles per wall second; each advances 0.05 simulated "
                "s (100: 5x real time at most)"),
            Arg("lockstep", True, "true: the simulator advances one control period per reading "
                "and the driver waits for each command (a run depends on its seed only); false: "
                "the simulator in real time, the driver free-running at rate_hz"),
            Arg("latency", 0.0, "the simulated link's round trip, s (Bluetooth: 0.1-0.15)"),
            Arg("jitter", 0.0, "plus a uniform random delay in [0, this] s"),
            Arg("command_timeout", 5.0, "s: in lock-step how long a reading waits for its "
                "command; free-running, the watchdog's"),
            Arg("request_timeout", 5.0, "s the driver waits for a reply (in lock-step long: a "
                "retried N would advance the simulator twice)"),
            Arg("max_in_flight", 1, "driver requests on their way at once (free-running over a "
                "slow link: 12; lock-step: 1)"),
            Arg("sim_time", True, "true: the nodes on the simulator's clock (use_sim_time; the "
                "driver stamps readings with the simulated time of the reply); false: the "
                "wall clock, as on the robot"),
            _learning(True),
            _policy_file(TASK),
            Arg("task_file", "", "task file of the learner; empty: the shipped one"),
            *_record(True, "runs/recording"),
            *_live(),
        ),
        nodes=(
            NodeSpec("gpfrl_bringup", "mcap_record", "mcap_recorder",
                     {"output": "{output}", "use_sim_time": "{sim_time}"}, when="record"),
            NodeSpec("gpfrl_core", "gpfrl_node", "gpfrl_node", {
                "task": TASK, "learning": "{learning}", "policy_file": "{policy_file}",
                "task_file": "{task_file}", "seed": "{seed}", "use_sim_time": "{sim_time}"}),
            NodeSpec("gpfrl_sim", "khepera_sim", "khepera_sim", {
                "world": "{world}", "port_link": "{port_link}", "seed": "{seed}",
                "step_on_request": "{lockstep}", "control_period": 0.05,
                "fault_latency": "{latency}", "fault_latency_jitter": "{jitter}"}),
            NodeSpec("gpfrl_bringup", "robot_markers", "robot_markers",
                     {"use_sim_time": "{sim_time}"}),
            NodeSpec("gpfrl_bringup", "foxglove_live", "foxglove_live", {
                "host": "{live_host}", "port": "{live_port}", "use_sim_time": "{sim_time}"},
                when="live"),
            # last: the run starts with it, once the others' topics are all recorded
            NodeSpec("khepera_driver", "khepera_driver", "khepera_driver", {
                "port": "{port_link}", "rate_hz": "{rate_hz}", "lockstep": "{lockstep}",
                "command_timeout": "{command_timeout}", "request_timeout": "{request_timeout}",
                "max_in_flight": "{max_in_flight}", "use_sim_time": "{sim_time}"}),
        ),
    )  # fmt: skip


def _live() -> tuple[Arg, Arg, Arg]:
    return (Arg("live", False, "start the live view (foxglove_live: a Foxglove WebSocket "
                "server)"),
            Arg("live_host", "127.0.0.1", "address the live view listens on"),
            Arg("live_port", 8765, "port of the live view"))  # fmt: skip


def khepera_real() -> Graph:
    """The real Khepera III, safe by default for a first run: wheel commands limited to
    ``max_wheel_speed`` (the turn kept; the learner told the limit), the learner only exploiting
    a policy learned in the simulator (which must exist and be trained), and the
    driver at 20 cycles per second (one per 0.05 s, the simulator's control period), its
    requests pipelined so that Bluetooth's round trips do not slow it down."""
    return Graph(
        name="khepera_real",
        summary="the real robot",
        arguments=(
            Arg("port", "/dev/rfcomm0", "the robot's serial port (rfcomm bind, USB serial)"),
            Arg("max_wheel_speed", 0.05, "m/s: a faster wheel command is scaled down, both "
                "wheels by one factor (driver and learner)"),
            Arg("speed_factor", 0.0, "firmware speed units per mm/s; 0: from the firmware "
                "version (before 3.0: 144.01, from 3.0: 218.72)"),
            Arg("rate_hz", 20.0, "driver cycles per second (20: the simulator's 0.05 s control "
                "period)"),
            Arg("max_in_flight", 12, "driver requests on their way at once: pipelined over "
                "Bluetooth's 100-150 ms round trips; 1: one at a time (a USB cable)"),
            _learning(False),
            Arg("policy_file", "", "policy learned in the simulator (.npz); empty: "
                f"$ROS_HOME/gpfrl/{TASK}_policy.npz"),
            *_record(True, "runs/real"),
            *_live(),
        ),
        nodes=(
            RECORDER,
            NodeSpec("gpfrl_core", "gpfrl_node", "gpfrl_node", {
                "task": TASK, "learning": "{learning}", "policy_file": "{policy_file}",
                "max_wheel_speed": "{max_wheel_speed}"}),
            NodeSpec("gpfrl_bringup", "robot_markers", "robot_markers"),
            NodeSpec("gpfrl_bringup", "foxglove_live", "foxglove_live", {
                "host": "{live_host}", "port": "{live_port}"}, when="live"),
            # last: the robot moves once the others' topics are all recorded
            NodeSpec("khepera_driver", "khepera_driver", "khepera_driver", {
                "port": "{port}", "max_wheel_speed": "{max_wheel_speed}",
                "speed_factor": "{speed_factor}", "rate_hz": "{rate_hz}",
                "max_in_flight": "{max_in_flight}"}),
        ),
    )  # fmt: skip


def plant() -> Graph:
    """A plant of ``gpfrl_sim`` (``plant``: cartpole or dc_motor) in lock-step with the learner
    running the task of the same name: the plant publishes its initial state (transient-local,
    so the learner gets it whenever it subscribes), then steps once per command."""
    return Graph(
        name="plant",
        summary="a plant in lock-step with the learner",
        arguments=(
            Arg("plant", PLANTS[0], "the plant and the learner's task", choices=PLANTS),
            _learning(True),
            _policy_file("<plant>"),
            Arg("seed", -1, "learner seed; -1: the configuration's"),
            *_record(False, "runs/{plant}"),
        ),
        nodes=(
            RECORDER,
            NodeSpec("gpfrl_core", "gpfrl_node", "gpfrl_node", {
                "task": "{plant}", "learning": "{learning}", "policy_file": "{policy_file}",
                "seed": "{seed}"}),
            NodeSpec("gpfrl_sim", "{plant}_sim", "{plant}_sim", {"lockstep": True}),
        ),
    )  # fmt: skip


#: launch file (``<name>.launch.py``) -> its graph
GRAPHS = {"khepera_sim": khepera_sim, "khepera_real": khepera_real, "plant": plant}


def _shown(value: Value) -> str:
    return _FIELD.sub(r"<\1>", launch_text(value))


def markdown_table() -> str:
    """The launch files, what they start (with the settings they fix) and their arguments."""
    rows = ["| File | Starts | Arguments (default) |", "| --- | --- | --- |"]
    for name, make in GRAPHS.items():
        graph = make()
        starts = []
        for n in graph.nodes:  # the settings the graph fixes, and arguments under other names
            fixed = [f"`{k}: {_shown(v)}`" for k, v in n.parameters.items() if v != f"{{{k}}}"]
            when = f" (if `{n.when}`)" if n.when else ""
            fixed_text = f" ({', '.join(fixed)})" if fixed else ""
            starts.append(f"{_shown(n.executable)}{when}{fixed_text}")
        arguments = []
        for a in graph.arguments:
            default = _shown(a.default) if a.default != "" else '""'
            choices = f": {' or '.join(a.choices)}" if a.choices else ""
            arguments.append(f"`{a.name}` ({default}{choices})")
        rows.append(f"| `{name}.launch.py` | {', '.join(starts)}: {graph.summary} "
                    f"| {', '.join(arguments)} |")  # fmt: skip
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    print(markdown_table(), end="")
