"""The learning node: ``ros2 run gpfrl_core gpfrl_node``.

It runs one task (parameter ``task``) with the GPFRL learner of that task's file (parameter
``task_file``, default the shipped ``tasks/<task>.yaml``). What an observation means, the
rewards, failures and commands are the task's (``gpfrl_core.tasks``), the trials the runner's
(``gpfrl_core.runner``); the node adds one adapter per task (``ADAPTERS``: topics, QoS and the
conversion of messages to observations and of commands to messages):

* ``khepera_avoidance``: ``ir/proximity`` (khepera_msgs/IrReadings, normalised readings in
  the driver's order, sensor-data QoS) and ``joint_states`` (sensor_msgs/JointState, the
  wheels' measured speeds, for the progress reward) in, each reading paired with the wheel
  speeds of its own cycle by stamp; ``wheel_cmd`` (khepera_msgs/WheelCommand [left, right] in
  m/s, reliable, stamped with the reading it answers) out, one command per reading;
* ``cartpole``: ``cartpole/state`` (sensor_msgs/JointState, joints ``cart`` and ``pole``;
  reliable, transient-local as the plant publishes it) in,
  ``cartpole/force`` (std_msgs/Float64, N) out;
* ``dc_motor``: ``dc_motor/state`` (sensor_msgs/JointState, joint ``shaft``: angle and speed,
  stamped with the plant's time) and ``dc_motor/reference`` (std_msgs/Float64, rad) in (both
  reliable, transient-local), ``dc_motor/voltage`` (std_msgs/Float64, V) out, one voltage per
  state; for the state that fails a trial ``dc_motor/reset`` (std_msgs/Empty) instead: the
  plant restarts the reference segment from rest and the next trial starts with its state.

A message that no plant sends (a value not finite or beyond the task's plausible bounds,
``gpfrl_core.tasks``: IR readings outside [0, 1], wheel speeds over 1 m/s, ...; arrays too
short; a stamp rclpy cannot read) is refused: it never reaches the learner, a warning says so
at most every ``REFUSED_WARN_PERIOD`` seconds with the counts per topic, and the counts are
printed when the node stops. No message stops the node.

It publishes its learning state under ``gpfrl/``: ``probabilities`` (P_k), ``internal_
reinforcement`` (rbar_k), ``reward`` (r_k), ``step`` and ``trial`` (std_msgs/UInt64) and, every
``table_period`` seconds, ``rule_table`` (rho_jk with its layout). The policy is loaded from
``policy_file`` at start when it exists and saved there atomically every ``save_period``
seconds and on shutdown (any of gpfrl_ros's stop signals; exit code 1 if that save fails).
With ``learning`` off the file must hold a trained, finite policy, and it is never written;
with it on, the file must be writable: both are checked at start (exit 2 naming
``policy_file``), and the temporary files of saves that were killed half way are removed.
A policy file is checked before it is used (``GPFRL.load``: its arrays' headers before their
data, every weight finite); one that fails stops the node with exit 2 naming ``policy_file``.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import tempfile
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import Empty, Float64, Float64MultiArray, MultiArrayDimension, UInt64

from gpfrl_core.config import ConfigError
from gpfrl_core.learner import GPFRL, TEMPORARY_SUFFIXES, PolicyFileError, remove_temporary_files
from gpfrl_core.runner import Runner
from gpfrl_core.tasks import (
    PLAUSIBLE_DC_ANGLE,
    TASKS,
    DCMotorObservation,
    KheperaObservation,
    KheperaTaskConfig,
    check_wheels,
    load_task_file,
    make_task,
    task_file_path,
)
from gpfrl_ros import ParameterError, declare, param, run
from khepera3.robot import WHEEL_RADIUS
from khepera_msgs.msg import IrReadings, WheelCommand

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
# The plants' state and reference topics (gpfrl_sim's cartpole_sim, dc_motor_sim) are
# transient-local: a controller that subscribes after the plant started still receives its
# initial state, without which a lockstep plant (one step per command) never starts.
PLANT_STATE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip
#: Seconds between two warnings about refused messages (each one is counted).
REFUSED_WARN_PERIOD = 5.0
#: History depth of gpfrl/step and gpfrl/trial (reliable): what a reader that stalls can
#: still get resent (a plant demo counts its trials from every one of them).
COUNT_DEPTH = 1000


def default_policy_file(task: str) -> Path:
    """``$ROS_HOME/gpfrl/<task>_policy.npz`` (``~/.ros`` when ROS_HOME is not set)."""
    home = Path(os.environ.get("ROS_HOME") or Path.home() / ".ros")
    return home / "gpfrl" / f"{task}_policy.npz"


def float_array(values: Any, labels: tuple[str, ...] = ()) -> Float64MultiArray:
    """A Float64MultiArray of ``values`` with one labelled dimension per axis."""
    arr = np.asarray(values, dtype=np.float64)
    msg = Float64MultiArray()
    stride = arr.size
    for axis, size in enumerate(arr.shape):
        label = labels[axis] if axis < len(labels) else f"dim{axis}"
        msg.layout.dim.append(MultiArrayDimension(label=label, size=size, stride=stride))
        stride //= max(size, 1)
    msg.data = arr.ravel().tolist()
    return msg


class Adapter:
    """A task's topics: converts its messages to observations (handed to ``deliver``) and
    commands to messages. Nothing else: what an observation means is the task's.

    Its subscriptions (:meth:`subscribe`) hand a message that raises ValueError or an
    arithmetic error, in the adapter or in the learning step it makes (the task refuses it),
    to ``refuse(topic, reason)`` instead of letting it stop the node."""

    #: After a failure the plant starts the next trial itself (see gpfrl_core.runner).
    plant_resets = False

    def __init__(self, node: Node, deliver: Callable[[Any], None],
                 refuse: Callable[[str, str], None]) -> None:  # fmt: skip
        self.node = node
        self.deliver = deliver
        self.refuse = refuse

    def subscribe(self, msg_type: Any, topic: str, callback: Callable[[Any], None],
                  qos: QoSProfile) -> None:  # fmt: skip
        """A subscription to ``topic`` whose bad messages are refused, never raised."""

        def guarded(msg: Any) -> None:
            try:
                callback(msg)
            except (ValueError, ArithmeticError) as exc:
                self.refuse(topic, str(exc))

        self.node.create_subscription(msg_type, topic, guarded, qos)

    def send(self, command: np.ndarray) -> None:
        raise NotImplementedError

    def end_trial(self) -> None:
        """After a failure (``plant_resets``): what the plant needs to start the next trial
        (nothing for a plant that resets itself)."""


#: The wheels' joints on ``joint_states`` (the driver's names), [left, right].
WHEEL_JOINTS = ("left_wheel_joint", "right_wheel_joint")



def wheel_speeds(msg: JointState, radius: float = WHEEL_RADIUS) -> np.ndarray | None:
    """[left, right] m/s from the wheels' angular speeds (rad/s) times ``radius``; None when
    the message has no wheel joints (another publisher's joints); ValueError when it names them
    without their speeds or with speeds :func:`gpfrl_core.tasks.check_wheels` refuses."""
    names = list(msg.name)
    if not all(j in names for j in WHEEL_JOINTS):
        return None
    index = [names.index(j) for j in WHEEL_JOINTS]
    if max(index) >= len(msg.velocity):
        raise ValueError(f"{len(msg.velocity)} velocities for {len(names)} joints")
    return check_wheels(np.asarray([msg.velocity[i] for i in index], dtype=np.float64) * radius)


class KheperaAdapter(Adapter):
    """``ir/proximity`` (khepera_msgs/IrReadings) and ``joint_states`` (JointState: the
    wheels, rad/s) in, sensor-data QoS; ``wheel_cmd`` (khepera_msgs/WheelCommand, m/s) out.

    A reading is observed with the wheel speeds of its own cycle: the driver sends a cycle's
    speed request after its reading's, so those speeds are stamped at or after the reading;
    speeds stamped before it are an earlier cycle's, and the reading goes without (the task
    keeps the last speeds it had). Each command carries the stamp of the reading it answers."""

    def __init__(self, node: Node, deliver: Callable[[Any], None],
                 refuse: Callable[[str, str], None]) -> None:  # fmt: skip
        super().__init__(node, deliver, refuse)
        self.pub = node.create_publisher(WheelCommand, "wheel_cmd", RELIABLE)
        self.wheels: np.ndarray | None = None
        self.wheels_stamp = -1  # ns
        self.answering: Any = None  # the stamp of the reading being answered
        # joint_states first: the executor serves ready subscriptions in the order they were
        # created, and the driver publishes a cycle's speeds before its reading.
        self.subscribe(JointState, "joint_states", self.on_wheels, qos_profile_sensor_data)
        self.subscribe(IrReadings, "ir/proximity", self.on_ir, qos_profile_sensor_data)

    def on_wheels(self, msg: JointState) -> None:
        """Keep the wheel speeds for the reading of their cycle; a refused message (ValueError)
        leaves the last good ones, which an earlier cycle's stamp keeps from later readings."""
        wheels = wheel_speeds(msg)
        if wheels is not None:
            stamp = Time.from_msg(msg.header.stamp).nanoseconds
            self.wheels, self.wheels_stamp = wheels, stamp

    def on_ir(self, msg: IrReadings) -> None:
        stamp = Time.from_msg(msg.header.stamp).nanoseconds
        same_cycle = self.wheels_stamp >= stamp
        self.answering = msg.header.stamp
        self.deliver(KheperaObservation(np.asarray(msg.proximity, dtype=np.float64),
                                        self.wheels if same_cycle else None,
                                        stamp * 1e-9))  # fmt: skip

    def send(self, command: np.ndarray) -> None:
        msg = WheelCommand(left=float(command[0]), right=float(command[1]))
        if self.answering is not None:
            msg.header.stamp = self.answering
        self.pub.publish(msg)


class CartPoleAdapter(Adapter):
    """``cartpole/state`` (JointState: ``cart``, ``pole``; the plant's QoS) in,
    ``cartpole/force`` (Float64, N) out. The plant resets itself after a failure."""

    plant_resets = True

    def __init__(self, node: Node, deliver: Callable[[Any], None],
                 refuse: Callable[[str, str], None]) -> None:  # fmt: skip
        super().__init__(node, deliver, refuse)
        self.pub = node.create_publisher(Float64, "cartpole/force", RELIABLE)
        self.subscribe(JointState, "cartpole/state", self.on_state, PLANT_STATE)

    def on_state(self, msg: JointState) -> None:
        state = joint_values(msg, ("cart", "pole"))
        if state is None:
            raise ValueError("no finite position and velocity of the cart and pole joints")
        self.deliver(state)

    def send(self, command: np.ndarray) -> None:
        self.pub.publish(Float64(data=float(command[0])))


class DCMotorAdapter(Adapter):
    """``dc_motor/reference`` (Float64, rad) and ``dc_motor/state`` (JointState: ``shaft``;
    the stamp is the plant's time) in, the plant's QoS; ``dc_motor/voltage`` (Float64, V) out,
    and after a failure, instead of a voltage, ``dc_motor/reset`` (Empty): the plant restarts
    the reference segment from rest and publishes the next trial's start state (the protocol
    of the benchmark, docs/gpfrl.md "DC motor"). Each state is observed with the last
    reference (a state that comes before any reference waits for it)."""

    plant_resets = True

    def __init__(self, node: Node, deliver: Callable[[Any], None],
                 refuse: Callable[[str, str], None]) -> None:  # fmt: skip
        super().__init__(node, deliver, refuse)
        self.pub = node.create_publisher(Float64, "dc_motor/voltage", RELIABLE)
        self.reset_pub = node.create_publisher(Empty, "dc_motor/reset", RELIABLE)
        self.reference: float | None = None
        self.pending: JointState | None = None
        self.subscribe(Float64, "dc_motor/reference", self.on_reference, PLANT_STATE)
        self.subscribe(JointState, "dc_motor/state", self.on_state, PLANT_STATE)

    def on_reference(self, msg: Float64) -> None:
        if not abs(msg.data) <= PLAUSIBLE_DC_ANGLE:
            raise ValueError(f"a reference within +-{PLAUSIBLE_DC_ANGLE:g} rad, got {msg.data}")
        self.reference = msg.data
        if self.pending is not None:  # the (initial) state arrived first: observe it now
            state, self.pending = self.pending, None
            self.on_state(state)

    def on_state(self, msg: JointState) -> None:
        i = list(msg.name).index("shaft") if "shaft" in msg.name else len(msg.position)
        if i >= len(msg.position) or i >= len(msg.velocity):
            raise ValueError("no angle and speed of the shaft joint")
        if self.reference is None:
            self.pending = msg
            return
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        self.deliver(DCMotorObservation(stamp, msg.position[i], msg.velocity[i], self.reference))

    def send(self, command: np.ndarray) -> None:
        self.pub.publish(Float64(data=float(command[0])))

    def end_trial(self) -> None:
        self.reset_pub.publish(Empty())


#: The adapter of each task.
ADAPTERS: dict[str, type[Adapter]] = {
    "khepera_avoidance": KheperaAdapter,
    "cartpole": CartPoleAdapter,
    "dc_motor": DCMotorAdapter,
}


@dataclass(frozen=True)
class GpfrlSettings:
    """The node's parameters (``config/gpfrl_node.yaml``)."""

    task: str = param("khepera_avoidance", "the task", choices=TASKS)
    task_file: str = param("", "task file (YAML); empty: the shipped file of the task")
    learning: bool = param(True, "false freezes the policy and only exploits it")
    policy_file: str = param("", "learned policy (.npz); empty: "
                             "$ROS_HOME/gpfrl/<task>_policy.npz")  # fmt: skip
    save_period: float = param(30.0, "seconds between saves; 0: on shutdown only", minimum=0.0)
    seed: int = param(-1, "learner seed; -1: the configuration's", minimum=-1)
    table_period: float = param(1.0, "seconds between gpfrl/rule_table messages; 0: never",
                                minimum=0.0)  # fmt: skip
    max_wheel_speed: float = param(0.0, "khepera_avoidance: the robot's wheel limit, m/s (the "
                                   "driver's max_wheel_speed): faster commands are scaled as "
                                   "the driver scales them; 0: the task file's robot_limit",
                                   minimum=0.0)  # fmt: skip


class GpfrlNode(Node):
    """GPFRL learning online on one task over topics."""

    def __init__(self) -> None:
        super().__init__("gpfrl_node")
        s = declare(self, GpfrlSettings)
        self.settings = s
        self.learning = s.learning
        self.save_period = s.save_period
        try:
            tf = load_task_file(s.task_file or task_file_path(s.task))
        except ConfigError as exc:
            raise ParameterError(f"parameter 'task_file': {exc}") from exc
        if tf.task != s.task:
            raise ParameterError(
                f"parameter 'task_file': the file is for task {tf.task!r}, not {s.task!r}"
            )
        if s.max_wheel_speed > 0.0 and isinstance(tf.settings, KheperaTaskConfig):
            tf = dataclasses.replace(
                tf, settings=dataclasses.replace(tf.settings, robot_limit=s.max_wheel_speed))
        self.task_name = s.task
        self.policy_file = (
            Path(s.policy_file).expanduser() if s.policy_file else default_policy_file(s.task)
        )
        learner_cfg = tf.learner if s.seed < 0 else tf.learner.replace(seed=s.seed)
        self.learner = self._load_or_create(learner_cfg)
        warm_up(self.learner)

        self.pub_p = self.create_publisher(Float64MultiArray, "gpfrl/probabilities", 10)
        self.pub_rbar = self.create_publisher(Float64MultiArray, "gpfrl/internal_reinforcement", 10)
        self.pub_r = self.create_publisher(Float64MultiArray, "gpfrl/reward", 10)
        # the step and trial counts keep a deep history: a reader that stalls for a moment
        # (a recorder flushing a chunk while a plant runs in lock-step at thousands of steps a
        # second) gets the ones it missed resent, and a plant's trial figures need every one
        self.pub_step = self.create_publisher(UInt64, "gpfrl/step", COUNT_DEPTH)
        self.pub_trial = self.create_publisher(UInt64, "gpfrl/trial", COUNT_DEPTH)
        self.pub_table = self.create_publisher(Float64MultiArray, "gpfrl/rule_table", RELIABLE)
        #: Messages refused per topic (see the module's docstring).
        self.refused: Counter[str] = Counter()
        self.adapter = ADAPTERS[s.task](self, self.on_observation, self.refuse)
        self.runner = Runner(make_task(tf), self.learner, self.learning,
                             self.adapter.plant_resets)  # fmt: skip
        self._switches = 0  # the Khepera task's handedness switches, as last logged
        steady = Clock(clock_type=ClockType.STEADY_TIME)  # (simulated time may stand still)
        if self.save_period > 0.0 and self.learning:
            self.create_timer(self.save_period, self.save, clock=steady)
        if s.table_period > 0.0:
            self.create_timer(s.table_period, self.publish_table, clock=steady)
        self.get_logger().info(
            f"task {s.task}, {self.learner.n_rules} rules, {self.learner.n_agents} agents, "
            f"learning {'on' if self.learning else 'off (frozen policy)'}, "
            f"policy {self.policy_file}"
        )

    # --- set-up ----------------------------------------------------------------------------------
    def _load_or_create(self, cfg: Any) -> GPFRL:
        """The policy of ``policy_file``, or a fresh learner when learning and there is none.
        Frozen (learning off), the file must hold a trained, finite policy, and it is never
        written; learning, it must be writable (both checked now, not hours later)."""
        path = self.policy_file
        if not self.learning and not path.exists():
            raise ParameterError(
                f"parameter 'policy_file': learning is off and there is no policy at {path}: "
                "give the file of a learned policy (one that learning:=true saved)"
            )
        if self.learning:
            for tmp in remove_temporary_files(path):
                self.get_logger().info(f"removed {tmp.name}, left by a save that never finished")
            self._check_writable()
        if not path.exists():
            return GPFRL(cfg)
        try:
            learner = GPFRL.load(path)
        except PolicyFileError as exc:
            raise ParameterError(f"parameter 'policy_file': {exc}") from exc
        if learner.n_inputs != len(cfg.inputs) or learner.n_agents != len(cfg.agents):
            raise ParameterError(
                f"parameter 'policy_file': {path} has {learner.n_inputs} inputs and "
                f"{learner.n_agents} agents; the task needs {len(cfg.inputs)} and {len(cfg.agents)}"
            )
        if not self.learning and learner.steps == 0:
            raise ParameterError(
                f"parameter 'policy_file': {path} is untrained (0 learning steps) and learning "
                "is off: it would drive an untrained policy"
            )
        if learner.config != cfg:
            self.get_logger().warn(
                f"{path}: its learner configuration differs from the task file's; "
                "using the policy's"
            )
        self.get_logger().info(f"loaded policy {path} ({learner.steps} steps)")
        return learner

    def _check_writable(self) -> None:
        """That the policy can be saved where it is due: its folder exists (made if need be)
        and takes a new file (the atomic save writes one there and renames it)."""
        folder = self.policy_file.parent
        try:
            folder.mkdir(parents=True, exist_ok=True)
            with tempfile.NamedTemporaryFile(dir=folder, prefix=f".{self.policy_file.name}.",
                                             suffix=TEMPORARY_SUFFIXES[1]):  # fmt: skip
                pass
        except OSError as exc:
            raise ParameterError(
                f"parameter 'policy_file': the policy could not be saved to {self.policy_file} "
                f"({exc.strerror or exc})"
            ) from exc

    # --- learning --------------------------------------------------------------------------------
    def on_observation(self, observation: Any) -> None:
        """One learning step (gpfrl_core.runner): publish the learning state, then the command.
        An observation the task refuses raises ValueError before anything changed (the
        adapter's subscription refuses its message)."""
        step = self.runner.step(observation)
        switches = getattr(self.runner.task, "switches", 0)
        if switches != self._switches:
            self._switches = switches
            self.get_logger().info(
                "handedness switch (task loop_flip) after a loop: the learner's left is now the "
                f"robot's {'right' if switches % 2 else 'left'} (gpfrl/probabilities and "
                "gpfrl/reward name the learner's agents)"
            )
        self.pub_p.publish(float_array(self.learner.P, ("agent",)))
        self.pub_rbar.publish(float_array(self.learner.rbar, ("agent",)))
        self.pub_r.publish(float_array(np.broadcast_to(step.reward, self.learner.P.shape),
                                       ("agent",)))  # fmt: skip
        self.pub_step.publish(UInt64(data=self.learner.steps))
        if step.new_trial:
            self.pub_trial.publish(UInt64(data=self.runner.trial))
        if step.diverged:
            self.get_logger().error(
                "the learner's output is not finite (its weights diverged): sending 0 instead",
                throttle_duration_sec=5.0,
            )
        if step.command is not None:
            self.adapter.send(step.command)
        elif step.new_trial:
            self.adapter.end_trial()

    def refuse(self, topic: str, reason: str) -> None:
        """Count a refused message on ``topic``; warn at most every REFUSED_WARN_PERIOD s."""
        self.refused[topic] += 1
        self.get_logger().warn(
            f"refused a message on {topic}: {reason} (refused so far: {self.refused_counts()})",
            throttle_duration_sec=REFUSED_WARN_PERIOD,
        )

    def refused_counts(self) -> str:
        """``topic N, ...`` of the refused messages."""
        return ", ".join(f"{topic} {n}" for topic, n in sorted(self.refused.items()))

    # --- output ----------------------------------------------------------------------------------
    def publish_table(self) -> None:
        self.pub_table.publish(float_array(self.learner.rule_probabilities(), ("rule", "agent")))

    def save(self) -> bool:
        """Write the policy (atomically); False, with the error logged, when it cannot."""
        try:
            self.learner.save(self.policy_file)
        except OSError as exc:
            self.get_logger().error(f"cannot save the policy to {self.policy_file}: {exc}")
            return False
        return True

    def close(self) -> int:
        """On shutdown: say how many messages were refused, save the policy (learning only: a
        frozen one is never written); 1 (the exit code) when it cannot be saved."""
        if self.refused:
            print(f"gpfrl_node: refused {sum(self.refused.values())} messages "
                  f"({self.refused_counts()})", file=sys.stderr, flush=True)  # fmt: skip
        if not self.learning:
            return 0
        if not self.save():
            return 1
        print(f"gpfrl_node: saved the policy to {self.policy_file}", file=sys.stderr, flush=True)
        return 0


def warm_up(learner: GPFRL) -> None:
    """Run each kernel once on a throwaway copy of ``learner``, so that the first message is
    answered in milliseconds, not after seconds of compiling or loading the kernels (a driver
    in lock-step would give up on it)."""
    copy = GPFRL(learner.config)
    x = np.zeros(copy.n_inputs)
    copy.reset(x)
    copy.step(x, np.zeros(copy.n_agents))
    copy.step(x, -1.0, terminal=True)
    copy.observe(x, -1.0, True)  # the runner's terminal step on a failure
    copy.exploit(x)


def joint_values(msg: JointState, joints: tuple[str, str]) -> np.ndarray | None:
    """[position, velocity] of each named joint, in order; None if one is missing or not
    finite."""
    out = []
    names = list(msg.name)
    for name in joints:
        try:
            i = names.index(name)
        except ValueError:
            return None
        if i >= len(msg.position) or i >= len(msg.velocity):
            return None
        out += [msg.position[i], msg.velocity[i]]
    arr = np.asarray(out, dtype=np.float64)
    return arr if np.all(np.isfinite(arr)) else None


def main(args: list[str] | None = None) -> int:
    """Run until a stop signal, save the policy; exit 0, 2 for a bad parameter, 1 when the
    policy cannot be saved (gpfrl_ros.run)."""
    return run("gpfrl_node", GpfrlNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
