"""The plant nodes over topics follow the plant classes step for step."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from gpfrl_sim.plants import dc_motor
from gpfrl_sim.plants.cartpole import CartPole
from gpfrl_sim.plants.dc_motor import DCMotor
from tests.rosfixtures import INSTALL, wait_for, wait_for_subscriber

BIN = INSTALL / "gpfrl_sim" / "lib" / "gpfrl_sim"

pytestmark = pytest.mark.usefixtures("ros_workspace")


class Controller:
    """An in-process node that sends one command and waits for the state it causes."""

    def __init__(self, node_factory, state_topic: str, command_topic: str) -> None:
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64

        self.Float64 = Float64
        self.node = node_factory("controller")
        self.states: list = []
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip
        self.node.create_subscription(JointState, state_topic, self.states.append, qos)
        self.pub = self.node.create_publisher(Float64, command_topic, 10)
        wait_for_subscriber(self.node, command_topic)
        wait_for(lambda: self.states, timeout=20, what=f"the initial state on {state_topic}")

    def send(self, value: float, expect: int = 1) -> None:
        count = len(self.states)
        self.pub.publish(self.Float64(data=value))
        if expect:
            wait_for(lambda: len(self.states) >= count + expect, what=f"a state after {value}")


def test_cartpole_lockstep_follows_the_class(ros_process, node_factory):
    from std_msgs.msg import UInt32

    proc = ros_process(BIN / "cartpole_sim", "--ros-args", "-p", "lockstep:=true")
    ctl = Controller(node_factory, "/cartpole/state", "/cartpole/force")
    failures = []
    ctl.node.create_subscription(UInt32, "/cartpole/failures", failures.append, 10)
    rng = np.random.default_rng(5)
    forces = list(rng.uniform(-15.0, 15.0, 40)) + [10.0] * 60  # clamped; then a push to fail
    plant = CartPole()
    expected = [plant.reset()]
    failed_at = None
    for k, force in enumerate(forces):
        state, failed = plant.step(force)
        expected.append(state)
        if failed:
            failed_at = failed_at or k
            expected.append(plant.reset())
        ctl.send(force, expect=2 if failed else 1)
        if k == 20:  # refused, never integrated: no step, no state
            ctl.send(math.nan, expect=0)
            ctl.send(math.inf, expect=0)
    assert failed_at is not None
    time.sleep(0.2)
    got = [np.array([m.position[0], m.velocity[0], m.position[1], m.velocity[1]])
           for m in ctl.states]  # fmt: skip
    assert len(got) == len(expected)
    np.testing.assert_allclose(np.array(got), np.array(expected), rtol=0, atol=1e-12)
    assert all(m.name == ["cart", "pole"] for m in ctl.states)
    assert ctl.states[1].effort[0] == pytest.approx(max(min(forces[0], 10.0), -10.0))
    assert ctl.states[-1].header.stamp.nanosec == round(len(forces) * 0.02 * 1e9) % 10**9
    wait_for(lambda: failures, what="the failure count")
    assert failures[0].data >= 1
    assert "refused a non-finite command" in proc.output() and "failure 1 at" in proc.output()


def test_dc_motor_lockstep_follows_the_class_and_publishes_the_reference(ros_process, node_factory):
    from std_msgs.msg import Float64

    period = 0.001  # reference inverted every 10 steps
    ros_process(BIN / "dc_motor_sim", "--ros-args", "-p", "lockstep:=true",
                "-p", f"reference_period:={period}")  # fmt: skip
    refs = []
    ctl = Controller(node_factory, "/dc_motor/state", "/dc_motor/voltage")
    ctl.node.create_subscription(Float64, "/dc_motor/reference", refs.append, 10)
    time.sleep(0.3)
    rng = np.random.default_rng(2)
    volts = rng.uniform(-30.0, 30.0, 30)
    plant = DCMotor()
    expected = [plant.reset()]
    for k, v in enumerate(volts):
        expected.append(plant.step(v))
        ctl.send(v)
        if k == 5:
            ctl.send(-math.inf, expect=0)
    got = [np.array([m.position[0], m.velocity[0], m.effort[0]]) for m in ctl.states]
    np.testing.assert_allclose(np.array(got), np.array(expected), rtol=0, atol=1e-12)
    assert ctl.states[-1].name == ["shaft"]
    wait_for(lambda: len(refs) >= 30, what="the references")
    last = [dc_motor.square_reference(k // 10) for k in range(31)][-len(refs):]
    assert [r.data for r in refs] == last
    assert {r.data for r in refs} == {math.pi / 2, -math.pi / 2}


def test_dc_motor_reset_restarts_the_segment_from_rest(ros_process, node_factory):
    """After a failure the learner sends dc_motor/reset instead of a voltage: the lever back
    at rest at 0, the current level from its start (as benchmarks/dc_motor.py retries it)."""
    from std_msgs.msg import Empty, Float64

    ros_process(BIN / "dc_motor_sim", "--ros-args", "-p", "lockstep:=true",
                "-p", "reference_period:=0.001")  # fmt: skip
    refs = []
    ctl = Controller(node_factory, "/dc_motor/state", "/dc_motor/voltage")
    ctl.node.create_subscription(Float64, "/dc_motor/reference", refs.append, 10)
    reset = ctl.node.create_publisher(Empty, "/dc_motor/reset", 10)
    wait_for_subscriber(ctl.node, "/dc_motor/reset")
    time.sleep(0.3)
    for _ in range(15):  # into the second level (-90 deg), moving
        ctl.send(24.0)
    assert ctl.states[-1].position[0] != 0.0
    wait_for(lambda: len(refs) >= 15, what="the references")  # (the initial one is latched)
    n, m = len(ctl.states), len(refs)
    reset.publish(Empty())
    wait_for(lambda: len(ctl.states) > n and len(refs) > m, what="the state after the reset")
    start = ctl.states[-1]
    assert (start.position[0], start.velocity[0]) == (0.0, 0.0)
    assert refs[-1].data == -math.pi / 2  # the same level
    for _ in range(10):  # a whole level again from the reset, then the next one
        ctl.send(24.0)
    wait_for(lambda: len(refs) >= m + 11, what="the references")
    assert [r.data for r in refs[-11:]] == [-math.pi / 2] * 10 + [math.pi / 2]


def test_cartpole_real_time_runs_at_the_factor(ros_process, node_factory):
    ros_process(BIN / "cartpole_sim", "--ros-args", "-p", "real_time_factor:=5.0",
                "-p", "rate:=50.0")  # fmt: skip
    ctl = Controller(node_factory, "/cartpole/state", "/cartpole/force")
    first = ctl.states[-1].header.stamp
    t0 = time.monotonic()
    time.sleep(1.0)
    ctl.send(-3.0, expect=0)  # held between ticks
    wait_for(lambda: len(ctl.states) > 20, what="states")
    last = ctl.states[-1].header.stamp
    sim = (last.sec - first.sec) + (last.nanosec - first.nanosec) * 1e-9
    assert 2.5 < sim / (time.monotonic() - t0) < 7.0
