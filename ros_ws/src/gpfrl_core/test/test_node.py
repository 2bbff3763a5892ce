"""The learning node over topics: it answers readings with commands, publishes its learning
state, keeps its policy across restarts, refuses bad parameters."""

from __future__ import annotations

import math
import subprocess
import time
import uuid
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from khepera3.robot import WHEEL_RADIUS
from tests.rosfixtures import INSTALL, wait_for, wait_for_publisher, wait_for_subscriber

NODE = INSTALL / "gpfrl_core" / "lib" / "gpfrl_core" / "gpfrl_node"


def _start(ros_process: Any, ns: str, policy: Path, *params: str) -> Any:
    args = ["--ros-args", "-r", f"__ns:={ns}", "-p", f"policy_file:={policy}"]
    for p in params:
        args += ["-p", p]
    return ros_process(str(NODE), *args, name="gpfrl_node")


def _khepera_io(node_factory: Any, ns: str) -> tuple[Any, Any, list, list]:
    from rclpy.qos import qos_profile_sensor_data
    from std_msgs.msg import Float64MultiArray

    from khepera_msgs.msg import IrReadings, WheelCommand

    io = node_factory("khepera_io", namespace=ns)
    commands: list = []
    probabilities: list = []
    io.create_subscription(WheelCommand, "wheel_cmd", commands.append, 10)
    io.create_subscription(Float64MultiArray, "gpfrl/probabilities", probabilities.append, 10)
    pub = io.create_publisher(IrReadings, "ir/proximity", qos_profile_sensor_data)
    wait_for_subscriber(io, f"{ns}/ir/proximity")
    wait_for_publisher(io, f"{ns}/wheel_cmd")
    return io, pub, commands, probabilities


def _feed(pub: Any, commands: list, readings: list[list[float]]) -> None:
    from khepera_msgs.msg import IrReadings

    for reading in readings:
        before = len(commands)
        wait_for(
            lambda r=reading, n=before: pub.publish(IrReadings(proximity=r)) or len(commands) > n,
            timeout=10,
            what="a wheel command for the reading",
        )


def _first_answer(pub: Any, reading: Any, *answers: list) -> None:
    """Publish the first reading (it resets the learner) until every list of ``answers`` has
    heard of it, then let the answers in flight land: a topic's first messages can go out
    before discovery has matched both ends. Every later reading is answered on every topic."""
    wait_for(lambda: pub.publish(reading) or all(answers), timeout=10, interval=0.5,
             what="the first answer on every topic")  # fmt: skip
    time.sleep(0.5)


def _readings(n: int, seed: int = 0) -> list[list[float]]:
    rng = np.random.default_rng(seed)
    return [(rng.uniform(0, 0.6, 11) * (rng.random(11) < 0.3)).astype(float).tolist()
            for _ in range(n)]  # fmt: skip


def test_khepera_task_answers_each_reading_and_saves_its_policy(
    node_factory: Any, ros_process: Any, tmp_path: Path
) -> None:
    from gpfrl_core import GPFRL

    ns = f"/t{uuid.uuid4().hex[:8]}"
    policy = tmp_path / "policy.npz"
    node = _start(ros_process, ns, policy, "save_period:=0.0")
    node.wait_for_output("task khepera_avoidance")
    _, pub, commands, probabilities = _khepera_io(node_factory, ns)
    _feed(pub, commands, _readings(20))
    wheels = np.array([(c.left, c.right) for c in commands])
    assert wheels.shape[1] == 2 and np.all(np.isfinite(wheels))
    assert np.all(np.abs(wheels) <= 0.0833 + 1e-9)  # m/s, limited to max_wheel_speed
    wait_for(lambda: probabilities, what="gpfrl/probabilities")
    assert len(probabilities[-1].data) == 4

    assert node.stop() == 0
    learner = GPFRL.load(policy)  # written on SIGINT, complete
    assert learner.steps >= 15  # every reading after the first is a learning step
    assert not np.all(learner.w == 0.0)


def test_khepera_readings_are_paired_with_their_cycle_s_speeds_and_answered_by_stamp(
    node_factory: Any, ros_process: Any, tmp_path: Path
) -> None:
    """A reading is observed with the wheel speeds stamped at or after it (its own cycle's:
    the driver asks for them after the reading), never with an earlier cycle's, whatever
    came last; each wheel_cmd carries the stamp of the reading it answers. Seen through the
    progress reward (0.2 x measured forward speed / max on an empty reading)."""
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from khepera3.robot import WHEEL_RADIUS
    from khepera_msgs.msg import IrReadings

    ns = f"/t{uuid.uuid4().hex[:8]}"
    node = _start(ros_process, ns, tmp_path / "policy.npz", "save_period:=0.0")
    node.wait_for_output("task khepera_avoidance")
    io, pub, commands, _ = _khepera_io(node_factory, ns)
    rewards: list = []
    io.create_subscription(Float64MultiArray, "gpfrl/reward", rewards.append, 10)
    wheels = io.create_publisher(JointState, "joint_states", qos_profile_sensor_data)
    wait_for_subscriber(io, f"{ns}/joint_states")
    vmax = 0.0833

    def stamped(msg: Any, seconds: float) -> Any:
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(seconds), round(seconds % 1 * 1e9)
        return msg

    def cycle(reading_at: float, speeds_at: float | None, speed: float) -> float:
        """Speeds (m/s, both wheels) stamped ``speeds_at``, then an empty reading stamped
        ``reading_at``: the reward of the step it makes."""
        if speeds_at is not None:
            omega = speed / WHEEL_RADIUS
            wheels.publish(stamped(JointState(name=["left_wheel_joint", "right_wheel_joint"],
                                              velocity=[omega, omega]), speeds_at))  # fmt: skip
            time.sleep(0.2)
        n, m = len(commands), len(rewards)
        reading = stamped(IrReadings(proximity=[0.0] * 11), reading_at)
        pub.publish(reading)
        wait_for(lambda: len(commands) > n and len(rewards) > m, timeout=10, what="the answer")
        assert len(commands) == n + 1
        assert commands[-1].header.stamp == reading.header.stamp  # answers this reading
        return float(np.mean(rewards[-1].data))

    _first_answer(pub, stamped(IrReadings(proximity=[0.0] * 11), 1.0), commands, rewards)
    # 0.2 x the speed ahead / max, less the circling term of the first readings' turns (< 1e-3)
    assert cycle(2.0, 2.01, vmax) == pytest.approx(0.2, abs=1e-3)  # its own cycle's speeds
    # Speeds stamped before the reading are an earlier cycle's: not this reading's, though
    # they came last; the task keeps the speeds it had.
    assert cycle(3.5, 3.0, -vmax) == pytest.approx(0.2, abs=1e-3)
    assert cycle(4.0, 4.01, -vmax) == pytest.approx(-0.2, abs=1e-3)  # its own: backward
    node.stop()


def test_bad_wheel_speeds_and_readings_are_refused_counted_and_never_learned_from(
    node_factory: Any, ros_process: Any, tmp_path: Path
) -> None:
    """Absurd or broken messages (1.7e308 rad/s, NaN, too few values, a negative stamp, IR
    readings outside [0, 1]) never reach the learner: no command answers a refused reading,
    the reward keeps the last good speeds, the node keeps running, warns at most every 5 s
    and counts them when it stops."""
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, UInt64

    from khepera_msgs.msg import IrReadings

    ns = f"/t{uuid.uuid4().hex[:8]}"
    node = _start(ros_process, ns, tmp_path / "policy.npz", "save_period:=0.0")
    node.wait_for_output("task khepera_avoidance")
    io, pub, commands, _ = _khepera_io(node_factory, ns)
    rewards: list = []
    steps: list = []
    io.create_subscription(Float64MultiArray, "gpfrl/reward", rewards.append, 10)
    io.create_subscription(UInt64, "gpfrl/step", steps.append, 10)
    wheels = io.create_publisher(JointState, "joint_states", qos_profile_sensor_data)
    wait_for_subscriber(io, f"{ns}/joint_states")
    omega = 0.0833 / WHEEL_RADIUS  # rad/s of the task's full speed ahead
    joints = ["left_wheel_joint", "right_wheel_joint"]

    def at(msg: Any, seconds: float) -> Any:
        msg.header.stamp.sec, msg.header.stamp.nanosec = math.floor(seconds), 0
        return msg

    def answered(reading_at: float) -> float:
        """An empty reading stamped ``reading_at``: the mean reward of the step it makes."""
        n, m = len(commands), len(rewards)
        pub.publish(at(IrReadings(proximity=[0.0] * 11), reading_at))
        wait_for(lambda: len(commands) > n and len(rewards) > m, timeout=10, what="the answer")
        return float(np.mean(rewards[-1].data))

    started = time.monotonic()
    _first_answer(pub, at(IrReadings(proximity=[0.0] * 11), 1.0), commands, rewards, steps)
    first_commands, first_step = len(commands), steps[-1].data
    wheels.publish(at(JointState(name=joints, velocity=[omega, omega]), 2.0))
    time.sleep(0.2)
    # 0.2 x full speed ahead (less the circling term of the first readings' turns, < 1e-3)
    assert answered(2.0) == pytest.approx(0.2, abs=1e-3)
    bad_wheels = [
        at(JointState(name=joints, velocity=[1.7e308, 1.7e308]), 3.0),
        at(JointState(name=joints, velocity=[math.nan, omega]), 3.0),
        at(JointState(name=joints, velocity=[omega]), 3.0),
        at(JointState(name=joints, velocity=[omega, omega]), -5.0),  # rclpy: not a time
    ]
    bad_readings = [[2.0] * 11, [math.nan] * 11, [-0.5] * 11, [0.0] * 5]
    for msg in bad_wheels:
        wheels.publish(msg)
        time.sleep(0.1)
    for reading in bad_readings:
        pub.publish(at(IrReadings(proximity=reading), 3.0))
        time.sleep(0.1)
    # the reading of that cycle: answered, with the last good speeds (none of its own)
    assert answered(3.0) == pytest.approx(0.2, abs=1e-3)
    # no command, no step for the refused
    assert len(commands) == first_commands + 2 and steps[-1].data == first_step + 2
    elapsed = time.monotonic() - started
    assert node.stop() == 0
    out = node.output()
    assert "Traceback" not in out, out
    assert "gpfrl_node: refused 8 messages (ir/proximity 4, joint_states 4)" in out, out
    warnings = out.count("refused a message on")
    assert 1 <= warnings <= 1 + elapsed / 5.0, out  # one per 5 s at most


def test_a_saved_policy_is_loaded_and_a_frozen_one_does_not_change(
    node_factory: Any, ros_process: Any, tmp_path: Path
) -> None:
    from gpfrl_core import GPFRL

    ns = f"/t{uuid.uuid4().hex[:8]}"
    policy = tmp_path / "policy.npz"
    node = _start(ros_process, ns, policy)
    _, pub, commands, _ = _khepera_io(node_factory, ns)
    _feed(pub, commands, _readings(10, seed=1))
    node.stop()
    saved = GPFRL.load(policy)

    frozen = _start(ros_process, f"{ns}b", policy, "learning:=false")
    frozen.wait_for_output(f"loaded policy {policy}")
    _, pub, commands, _ = _khepera_io(node_factory, f"{ns}b")
    _feed(pub, commands, _readings(10, seed=2))
    before = policy.stat().st_mtime_ns
    frozen.stop()
    assert policy.stat().st_mtime_ns == before  # a frozen policy is never written
    again = GPFRL.load(policy)
    np.testing.assert_array_equal(again.w, saved.w)
    np.testing.assert_array_equal(again.v, saved.v)


def _plant_qos() -> Any:
    """The plants' state QoS (gpfrl_sim.plant_node.STATE_QOS): the node's subscriptions are
    transient-local, which a volatile publisher does not match."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip


def _plant_io(
    node_factory: Any, ros_process: Any, tmp_path: Path, plant: str, command: str
) -> tuple[str, Any, Any, list, list, Any]:
    """The node on ``task:=plant`` in a fresh namespace, and a node there that plays the
    plant: its ``plant/state`` publisher, and what it heard on ``plant/command`` and
    ``gpfrl/trial``. Returns (namespace, io node, state publisher, commands, trials, the
    node's process)."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64, UInt64

    ns = f"/t{uuid.uuid4().hex[:8]}"
    node = _start(ros_process, ns, tmp_path / f"{plant}.npz", f"task:={plant}")
    io = node_factory(f"{plant}_io", namespace=ns)
    commands: list = []
    trials: list = []
    io.create_subscription(Float64, f"{plant}/{command}", commands.append, 10)
    io.create_subscription(UInt64, "gpfrl/trial", trials.append, 10)
    state_pub = io.create_publisher(JointState, f"{plant}/state", _plant_qos())
    wait_for_subscriber(io, f"{ns}/{plant}/state")
    wait_for_publisher(io, f"{ns}/{plant}/{command}")
    return ns, io, state_pub, commands, trials, node


def test_a_cartpole_state_no_plant_reports_is_refused_and_the_node_goes_on(
    node_factory: Any, ros_process: Any, tmp_path: Path
) -> None:
    from sensor_msgs.msg import JointState

    _, _, pub, forces, _, node = _plant_io(node_factory, ros_process, tmp_path, "cartpole",
                                           "force")  # fmt: skip
    upright = JointState(name=["cart", "pole"], position=[0.0, 0.05], velocity=[0.0, 0.0])
    wait_for(lambda: pub.publish(upright) or forces, timeout=10, what="a force")
    time.sleep(0.5)  # the answers to every upright state published while waiting
    n = len(forces)
    for bad in (
        JointState(name=["cart", "pole"], position=[0.0, 0.05], velocity=[1.7e308, 0.0]),
        JointState(name=["cart", "pole"], position=[math.nan, 0.05], velocity=[0.0, 0.0]),
        JointState(name=["cart", "pole"], position=[0.0, 0.05], velocity=[0.0]),
    ):
        pub.publish(bad)
    pub.publish(upright)
    wait_for(lambda: len(forces) > n, timeout=10, what="the force for the good state")
    time.sleep(0.3)
    assert len(forces) == n + 1  # the good state only
    assert node.stop() == 0  # still running: no message stops it
    assert "gpfrl_node: refused 3 messages (cartpole/state 3)" in node.output()
    assert "Traceback" not in node.output()


def test_cartpole_task_ends_a_trial_on_failure(
    node_factory: Any, ros_process: Any, tmp_path: Path
) -> None:
    from sensor_msgs.msg import JointState

    _, _, pub, forces, trials, _ = _plant_io(node_factory, ros_process, tmp_path, "cartpole",
                                             "force")  # fmt: skip
    upright = JointState(name=["cart", "pole"], position=[0.0, 0.05], velocity=[0.0, 0.0])
    wait_for(lambda: pub.publish(upright) or forces, timeout=10, what="a force")
    fallen = JointState(name=["cart", "pole"], position=[0.0, 0.3], velocity=[0.0, 1.0])
    pub.publish(fallen)  # |theta| >= 12 degrees: the trial fails
    pub.publish(upright)  # the plant's reset state: trial 1 starts
    wait_for(lambda: trials, timeout=10, what="gpfrl/trial")
    assert trials[-1].data == 1
    assert all(abs(f.data) <= 10.0 for f in forces)  # N, never NaN (the printed learner's fate)


def test_dc_motor_task_answers_each_state_and_asks_for_a_reset_after_a_failure(
    node_factory: Any, ros_process: Any, tmp_path: Path
) -> None:
    from rclpy.time import Time
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Empty, Float64, UInt64

    ns, io, state_pub, volts, trials, _ = _plant_io(
        node_factory, ros_process, tmp_path, "dc_motor", "voltage"
    )
    steps: list = []
    resets: list = []
    io.create_subscription(UInt64, "gpfrl/step", steps.append, 10)
    io.create_subscription(Empty, "dc_motor/reset", resets.append, 10)
    ref_pub = io.create_publisher(Float64, "dc_motor/reference", _plant_qos())
    wait_for_subscriber(io, f"{ns}/dc_motor/reference")
    wait_for_publisher(io, f"{ns}/gpfrl/step")
    wait_for_publisher(io, f"{ns}/dc_motor/reset")

    def plant(t: float, angle: float, answer: list) -> None:
        """What dc_motor_sim publishes per step: the reference, then the state (stamp: t)."""
        ref_pub.publish(Float64(data=math.pi / 2))
        msg = JointState(name=["shaft"], position=[angle], velocity=[0.0], effort=[0.0])
        msg.header.stamp = Time(nanoseconds=round(t * 1e9)).to_msg()
        n = len(answer)
        state_pub.publish(msg)
        wait_for(lambda: len(answer) > n, timeout=10, what="an answer to the state")

    for k in range(5):  # one control period (1e-4 s) apart, as in lock-step
        plant(k * 1e-4, 0.0, volts)
    assert len(volts) == 5 and all(abs(v.data) == 24.0 for v in volts)  # bang-bang, V
    wait_for(lambda: steps and steps[-1].data == 4, timeout=10, what="gpfrl/step 4")
    # half a second later, still hanging 90 deg away: IAE 45 deg s, far over its 5.85. The
    # trial fails: no voltage, a reset instead (the plant restarts the level from rest)
    plant(0.5004, 0.0, resets)
    wait_for(lambda: trials, timeout=10, what="gpfrl/trial")
    assert trials[-1].data == 1 and len(volts) == 5 and len(resets) == 1
    plant(0.5004, 0.0, volts)  # the plant's start state: the new trial's first, answered
    plant(0.5005, 0.0, volts)  # its second state: a learning step, no failure yet
    wait_for(lambda: steps and steps[-1].data == 6, timeout=10, what="gpfrl/step 6")
    assert len(trials) == 1 and len(volts) == 7 and len(resets) == 1


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"task": "hover"}, "parameter 'task': must be one of khepera_avoidance, cartpole, "),
        ({"save_period": -1.0}, "parameter 'save_period': must be >= 0"),
        ({"save_period": "soon"}, "parameter 'save_period': must be a number"),
        ({"table_period": math.inf}, "parameter 'table_period': must be finite"),
        ({"table_period": math.nan}, "parameter 'table_period': must be finite"),
        ({"learning": "maybe"}, "parameter 'learning': must be true or false"),
        ({"seed": 1e21}, "parameter 'seed': must be an integer"),
        ({"seed": -2}, "parameter 'seed': must be >= -1"),
    ],
)
def test_the_node_s_settings_refuse_bad_values(values: dict, message: str) -> None:
    from gpfrl_core.node import GpfrlSettings
    from gpfrl_ros import ParameterError, validate

    with pytest.raises(ParameterError) as err:
        validate(GpfrlSettings, values)
    assert str(err.value).startswith(message)
    assert validate(GpfrlSettings, {"save_period": 0, "seed": 3}).save_period == 0.0


@pytest.mark.parametrize(
    ("param", "message"),
    [
        ("learning:=maybe", "parameter 'learning': must be true or false"),
        ("task_file:=/nonexistent.yaml", "parameter 'task_file': /nonexistent.yaml: cannot read"),
    ],
)
def test_bad_parameters_are_refused_naming_the_parameter(
    ros_workspace: Path, param: str, message: str
) -> None:
    out = subprocess.run(
        [str(NODE), "--ros-args", "-p", param], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr, out.stderr
    lines = [line for line in out.stderr.splitlines() if line.startswith("gpfrl_node: ")]
    assert len(lines) == 1 and lines[0].startswith(f"gpfrl_node: {message}"), out.stderr


def test_a_policy_that_cannot_be_saved_is_refused_at_start_or_fails_the_exit_code(
    node_factory: Any, ros_process: Any, tmp_path: Path
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder\n")
    run = subprocess.run([str(NODE), "--ros-args", "-p", f"policy_file:={blocker / 'p.npz'}"],
                         capture_output=True, text=True, timeout=60)  # fmt: skip
    assert run.returncode == 2, run.stderr
    assert "parameter 'policy_file': the policy could not be saved" in run.stderr
    # writable at start, not any more when it stops: exit code 1, no word of a save
    folder = tmp_path / "policies"
    folder.mkdir()
    node = _start(ros_process, f"/t{uuid.uuid4().hex[:8]}", folder / "policy.npz",
                  "save_period:=0.0")  # fmt: skip
    node.wait_for_output("task khepera_avoidance")
    folder.rmdir()
    folder.write_text("the folder is gone\n")
    assert node.stop(check=False) == 1
    assert "cannot save the policy" in node.output()
    assert "saved the policy" not in node.output()


@pytest.mark.parametrize(
    ("name", "value"), [("w", math.inf), ("v", math.nan), ("p_old", math.nan)]
)
def test_a_policy_that_is_not_finite_is_refused_at_start_when_learning_too(
    tmp_path: Path, name: str, value: float
) -> None:
    """Weights or state that diverged would make every command 0 (or fail the next step):
    refused at start, exit 2 naming policy_file, with learning on as with it off."""
    from gpfrl_core import GPFRL
    from gpfrl_core.tasks import load_task_file, task_file_path

    learner = GPFRL(load_task_file(task_file_path("khepera_avoidance")).learner)
    learner.reset(np.zeros(4))
    learner.step(np.zeros(4), 0.0)
    getattr(learner.state, name).flat[0] = value
    policy = tmp_path / "diverged.npz"
    learner.save(policy)
    before = policy.read_bytes()
    run = subprocess.run([str(NODE), "--ros-args", "-p", f"policy_file:={policy}"],
                         capture_output=True, text=True, timeout=60)  # fmt: skip
    assert run.returncode == 2, run.stderr
    lines = [line for line in run.stderr.splitlines() if line.startswith("gpfrl_node: ")]
    assert len(lines) == 1 and lines[0].startswith("gpfrl_node: parameter 'policy_file': ")
    assert f"{name} holds values that are not finite" in lines[0], run.stderr
    assert policy.read_bytes() == before  # left as it was, for a look at what diverged


def test_the_temporaries_of_saves_killed_half_way_are_removed_at_start(
    ros_process: Any, tmp_path: Path
) -> None:
    """Only the files the policy's own saves and write probe make (``.NAME.`` + 8 random
    characters + ``.tmp`` or ``.probe``), nothing else in the folder; the policy is loaded."""
    from gpfrl_core import GPFRL
    from gpfrl_core.tasks import load_task_file, task_file_path

    policy = tmp_path / "policy.npz"
    learner = GPFRL(load_task_file(task_file_path("khepera_avoidance")).learner)
    learner.reset(np.zeros(4))
    learner.step(np.zeros(4), 0.0)
    learner.save(policy)
    orphans = [tmp_path / ".policy.npz.k2_9xq0a.tmp", tmp_path / ".policy.npz.abcd1234.probe"]
    others = [tmp_path / name for name in (
        ".policy.npz.tmp", ".policy.npz.abcd123.tmp", ".policy.npz.ABCD1234.tmp",
        ".policy.npz.abcd1234.tmp.keep", "policy.npz.abcd1234.tmp", ".other.npz.abcd1234.tmp",
        "notes.txt",
    )]  # fmt: skip
    for path in orphans + others:
        path.write_bytes(b"PK\x03\x04 half a policy")
    folder = tmp_path / ".policy.npz.abcdefgh.tmp"  # a folder, not a save's file
    folder.mkdir()
    node = _start(ros_process, f"/t{uuid.uuid4().hex[:8]}", policy, "save_period:=0.0")
    node.wait_for_output(f"loaded policy {policy} (1 steps)")
    assert not any(path.exists() for path in orphans)
    assert all(path.exists() for path in others) and folder.is_dir()
    for path in orphans:
        assert f"removed {path.name}" in node.output()
    assert node.stop() == 0


def _frozen_run(policy: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(NODE), "--ros-args", "-p", "learning:=false",
                           "-p", f"policy_file:={policy}"],
                          capture_output=True, text=True, timeout=60)  # fmt: skip


def test_a_frozen_run_needs_a_trained_finite_policy_and_never_writes_it(tmp_path: Path) -> None:
    from gpfrl_core import GPFRL
    from gpfrl_core.tasks import load_task_file, task_file_path

    missing = tmp_path / "mistyped.npz"
    run = _frozen_run(missing)
    assert run.returncode == 2 and "learning is off and there is no policy" in run.stderr
    assert not missing.exists()  # and nothing was written there
    cfg = load_task_file(task_file_path("khepera_avoidance")).learner
    untrained = tmp_path / "untrained.npz"
    GPFRL(cfg).save(untrained)
    run = _frozen_run(untrained)
    assert run.returncode == 2 and "untrained (0 learning steps)" in run.stderr, run.stderr
    diverged = GPFRL(cfg)
    diverged.reset(np.zeros(4))
    diverged.step(np.zeros(4), 0.0)
    diverged.state.w[0, 0] = np.nan
    path = tmp_path / "diverged.npz"
    diverged.save(path)
    run = _frozen_run(path)
    assert run.returncode == 2 and "not finite" in run.stderr, run.stderr
