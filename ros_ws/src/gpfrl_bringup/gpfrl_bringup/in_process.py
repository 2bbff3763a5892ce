"""The Khepera graph of ``make demo`` in one process, without ROS: the same run for the same seed.

The graph (``gpfrl_bringup.khepera_demo``) is ``khepera_sim`` (``step_on_request``: each ``N``
advances one ``control_period`` in steps of ``sim_step``, then senses) behind a pseudo-terminal,
``khepera_driver`` in lock-step on it, and ``gpfrl_node`` learning the ``khepera_avoidance``
task. :class:`KheperaInProcess` runs the same code in the same order, with direct calls where
the graph has a serial line and DDS:

* the robot's end: the simulator node's :class:`~gpfrl_sim.khepera.robot_sim.KheperaSim` and
  :class:`~gpfrl_sim.khepera.protocol_server.ProtocolServer`, built from the same parameters,
  answering the encoded command lines;
* the driver: its own cycle (:class:`khepera_driver.cycle.DriverCycle`: ``B`` at connect, then
  per cycle ``N``, ``E``, the wheel speeds, the readings, each with the time its request was
  sent, and ``D`` with the answer in whole firmware units) over :class:`ServerLink`, with the
  node's IR normalisation (:func:`khepera3.robot.ir_proximity`, float32 as ``ir/proximity``
  carries it) and its wheel speeds in rad/s (``joint_states``: m/s over the wheel radius);
* the learning node: its task and :class:`~gpfrl_core.runner.Runner` (the first reading resets
  the learner), each reading observed with the wheel speeds of the same cycle (back in m/s:
  rad/s times the wheel radius), as the node's adapter pairs them by stamp, and each command
  answering its reading's stamp, as the adapter's ``wheel_cmd`` does.

The seeds are the demo's: ``seed`` is the simulator's (sensor noise) and the learner's. Beyond
the demo (all optional, the demo's run without them): ``start`` puts the robot at another pose
than the world's, ``sim_params`` changes the simulator's model (``contact_friction``, say), and
``learner`` with ``learning`` False runs a learned policy frozen, as the node does with
``learning:=false`` and a ``policy_file`` (``make demo ARGS='--policy FILE --frozen'``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gpfrl_core.learner import GPFRL
from gpfrl_core.runner import Runner
from gpfrl_core.tasks import KheperaObservation, TaskFile, load_task_file, make_task, task_file_path
from gpfrl_sim.khepera.protocol_server import ProtocolServer
from gpfrl_sim.khepera.robot_sim import KheperaSim, KheperaSimParams
from gpfrl_sim.khepera.world import World, load_world
from khepera3 import protocol
from khepera3.protocol import IrReply, Reply
from khepera3.robot import IR_FULL_SCALE, WHEEL_RADIUS, ir_proximity
from khepera_driver.client import KheperaCommands, LinkDown, LinkTimeout
from khepera_driver.cycle import DriverCycle


@dataclass(frozen=True)
class GraphSettings:
    """What the demo's graph (``gpfrl_bringup.graphs.khepera_sim``) gives each node, or the
    node's parameter file where it sets nothing (``tests/test_khepera_in_process.py`` checks
    them against both)."""

    # khepera_sim
    sim_step: float = 0.02  # s per integration step
    control_period: float = 0.05  # s each N advances (the demo's control_period)
    firmware_version: int = 2
    firmware_revision: int = 0
    # khepera_driver
    port: str = "in-process"  # only named in the driver's log lines
    ir_full_scale: float = IR_FULL_SCALE
    max_wheel_speed: float = 0.2  # m/s
    speed_factor: float = 0.0  # firmware units per mm/s; 0: from the B reply
    command_timeout: float = 5.0  # s (the demo's)
    reconnect_max_interval: float = 2.0
    lockstep: bool = True
    rate_hz: float = 100.0  # (only paces the graph's driver: a loop step is one cycle)
    max_in_flight: int = 1  # lock-step: one request at a time
    speeds_every: int = 1
    #: the graph's driver also reads R (odometry); the loop does not: an R changes nothing in
    #: the simulator, so the run is the same without it
    odometry: bool = False


class ServerLink(KheperaCommands):
    """The driver cycle's link (:class:`khepera_driver.cycle.Link`) to a
    :class:`ProtocolServer` in this process: each request is the command line the serial
    client writes, answered at once; the reply is cut and parsed as the client does."""

    def __init__(self, server: ProtocolServer, clock: Callable[[], float]) -> None:
        self.server = server
        self.clock = clock  # sent_at is on it
        self._open = False

    @property
    def is_open(self) -> bool:
        return self._open

    def open(self) -> None:
        self._open = True

    def close(self) -> None:
        self._open = False

    def request(self, command: bytes, expect: str) -> Reply:
        """The parsed reply (letter ``expect``) to ``command``; raises :class:`LinkDown`
        when closed, :class:`LinkTimeout` for no reply, a ``ReplyError`` for a bad one."""
        if not self._open:
            raise LinkDown("the in-process link is not open")
        sent_at = self.clock()
        replies = self.server.feed(command)  # whole lines, each with its CR LF
        if not replies:
            raise LinkTimeout(f"no reply to {command!r}")
        reply = protocol.parse_reply(replies[0], expect)
        self.sent_at = sent_at
        return reply

    def write(self, command: bytes) -> None:
        """``command`` to the server, its reply dropped (as a port closed after it would)."""
        if not self._open:
            raise LinkDown("the in-process link is not open")
        self.server.feed(command)


@dataclass
class _Published:
    """What the driver's cycle reports (:class:`khepera_driver.cycle.CycleEvents`): the last
    joint_states and ir/proximity messages' contents and stamps (ns of the cycle's clock), and
    the log lines."""

    full_scale: float
    wheels: NDArray[np.float64] | None = None  # rad/s, as joint_states carries them
    wheels_stamp: int = -1
    proximity: NDArray[np.float32] | None = None
    stamp: int = -1
    log: list[str] = field(default_factory=list)

    def publish_speeds(self, left: float, right: float, sent_at: float) -> None:
        self.wheels = np.asarray([left / WHEEL_RADIUS, right / WHEEL_RADIUS], dtype=np.float64)
        self.wheels_stamp = round(sent_at * 1e9)

    def reading_received(self, ir: IrReply, sent_at: float) -> None:
        pass  # the loop stamps by its own clock (the cycle's sent_at)

    def publish_positions(self, left: int, right: int, sent_at: float) -> None:
        pass  # (odometry is off in the loop)

    def publish_ir(self, ir: IrReply, sent_at: float) -> int:
        self.proximity = ir_proximity(ir.values, self.full_scale)
        self.stamp = round(sent_at * 1e9)
        return self.stamp

    def controller_present(self) -> bool:
        return True  # the learner exists from the start

    def log_info(self, message: str) -> None:
        self.log.append(message)

    def log_warning(self, message: str) -> None:
        self.log.append(f"warning: {message}")


class Cycle(NamedTuple):
    """One driver cycle: the simulated time and pose after its ``N`` (what ``sim/pose``
    carries) and the collisions so far."""

    time: float
    pose: tuple[float, float, float]
    collisions: int


class KheperaInProcess:
    """The demo's graph for one world, task file and seed (see the module docstring).

    >>> loop = KheperaInProcess("arena", seed=0)
    >>> cycles = loop.run(600)   # 30 simulated s: 600 readings, learning steps and commands
    """

    def __init__(self, world: str | World = "arena", seed: int = 0,
                 task_file: TaskFile | None = None,
                 settings: GraphSettings | None = None,
                 start: tuple[float, float, float] | None = None,
                 sim_params: KheperaSimParams | None = None,
                 learner: GPFRL | None = None, learning: bool = True) -> None:  # fmt: skip
        if seed < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        s = self.settings = settings or GraphSettings()
        # khepera_sim: the robot and its end of the link
        w = load_world(world) if isinstance(world, str) else world
        model = sim_params or KheperaSimParams(firmware_version=s.firmware_version)
        if model.firmware_version != s.firmware_version:
            raise ValueError(f"sim_params.firmware_version {model.firmware_version} is not the "
                             f"settings' {s.firmware_version}")  # fmt: skip
        self.sim = KheperaSim(w, model, seed=seed)
        if start is not None:
            self.sim.reset(start)  # (raises ValueError when the body overlaps an obstacle)
        self.server = ProtocolServer(self.sim, s.firmware_version, s.firmware_revision,
                                     self._on_request)  # fmt: skip
        # khepera_driver: its cycle, on a clock of simulated time (the watchdog never fires
        # between a reading and its answer: they come at the same simulated instant)
        self.published = _Published(full_scale=s.ir_full_scale)
        clock = lambda: self.sim.time  # noqa: E731
        self.driver = DriverCycle(ServerLink(self.server, clock), s, self.published, clock)
        # gpfrl_node: the task file (the shipped one by default), the learner with the seed
        # (or the one given, as the node loads its policy_file)
        tf = task_file or load_task_file(task_file_path("khepera_avoidance"))
        if tf.task != "khepera_avoidance":
            raise ValueError(f"the task file is for task {tf.task!r}, not khepera_avoidance")
        if not learning and learner is None:
            raise ValueError("learning off needs a learner (a learned policy to exploit)")
        self.learner = learner if learner is not None else GPFRL(tf.learner.replace(seed=seed))
        self.runner = Runner(make_task(tf), self.learner, learning)
        self.start_pose = (float(self.sim.pose[0]), float(self.sim.pose[1]),
                           float(self.sim.pose[2]))  # fmt: skip
        self.driver.step()  # connect: B
        if not self.driver.link.is_open:
            raise RuntimeError(f"the driver did not connect: {self.driver.last_error}")

    def _on_request(self) -> None:
        """``N`` (the simulator node's step_on_request): advance one control period."""
        self.sim.advance(self.settings.control_period, self.settings.sim_step)

    def cycle(self) -> Cycle:
        """One driver cycle and the learning step it carries."""
        published = self.published
        published.proximity = None
        self.driver.step()  # N (advance, sense), E; joint_states, then ir/proximity
        if published.proximity is None:
            raise RuntimeError(f"the driver published no reading: {published.log[-3:]}")
        pose = self.sim.pose
        record = (self.sim.time, (float(pose[0]), float(pose[1]), float(pose[2])),
                  self.sim.collisions)  # fmt: skip
        # gpfrl_node: the adapter's observation (float32 readings as float64, the wheel
        # speeds of the same cycle by stamp, in m/s), the runner's step, the command on
        # wheel_cmd answering the reading's stamp
        same_cycle = published.wheels is not None and published.wheels_stamp >= published.stamp
        wheels = published.wheels * WHEEL_RADIUS if same_cycle else None
        observation = KheperaObservation(np.asarray(published.proximity, dtype=np.float64),
                                         wheels, published.stamp * 1e-9)  # fmt: skip
        step = self.runner.step(observation)
        if step.command is None:
            raise RuntimeError("the learner gave no command")  # the Khepera task never fails
        self.driver.accept(float(step.command[0]), float(step.command[1]), "wheel_cmd",
                           published.stamp)  # D  # fmt: skip
        return Cycle(*record)

    def run(self, cycles: int) -> list[Cycle]:
        """``cycles`` driver cycles: ``cycles`` x ``control_period`` simulated seconds."""
        return [self.cycle() for _ in range(cycles)]


__all__ = ["Cycle", "GraphSettings", "KheperaInProcess", "ServerLink"]
