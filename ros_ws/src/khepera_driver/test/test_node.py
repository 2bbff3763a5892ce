"""The driver node against a scripted robot on a real pseudo-terminal: what it publishes, what
reaches the robot, the watchdog, junk and silence, a port that vanishes and returns, shutdown.

Most tests run the node in-process (on the fixtures' executor); those about the executable,
its signals and exit code run ``lib/khepera_driver/khepera_driver`` as a process.
"""

from __future__ import annotations

import math
import os
import signal
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from gpfrl_ros import ParameterError, specs, validate
from khepera3 import protocol, robot
from khepera3.framing import RobotSide
from khepera_driver.node import DriverSettings
from tests.khepera_peer import SAMPLE_IR as IR
from tests.khepera_peer import KheperaPeer
from tests.rosfixtures import wait_for, wait_for_publisher, wait_for_subscriber

FAST = {"rate_hz": 50.0, "request_timeout": 0.05}


@pytest.fixture
def start_driver(node_factory: Any, peer: KheperaPeer) -> Iterator[Callable[..., Any]]:
    """``start_driver(**parameters)``: the driver node in-process, on ``peer``'s port."""
    from rclpy.parameter import Parameter

    from khepera_driver.node import KheperaDriver

    started: list[Any] = []

    def start(**params: Any) -> Any:
        values = {"port": peer.port, **FAST, **params}
        node = KheperaDriver(
            context=node_factory.context,
            parameter_overrides=[Parameter(k, value=v) for k, v in values.items()],
        )
        started.append(node)
        node_factory.nodes.append(node)  # destroyed by the fixture
        node_factory.executor.add_node(node)
        return node

    yield start
    for node in started:
        node.close()


class Listener:
    """Everything the driver publishes, received by a node of the test's own."""

    def __init__(self, node: Any) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import JointState, Range

        from khepera_msgs.msg import IrReadings

        self.node = node
        self.proximity: list[Any] = []
        self.proximity_at: list[float] = []  # time.monotonic() when each one was received
        self.speeds: list[Any] = []
        self.ranges: dict[str, list[Any]] = {name: [] for name in robot.IR_NAMES}
        self.diagnostics: list[dict[str, str]] = []
        sensor = qos_profile_sensor_data
        node.create_subscription(IrReadings, "ir/proximity", self._on_proximity, sensor)
        node.create_subscription(JointState, "joint_states", self.speeds.append, sensor)
        for name in robot.IR_NAMES:
            node.create_subscription(Range, f"ir/{name}", self.ranges[name].append, sensor)
        node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)

    def _on_proximity(self, msg: Any) -> None:
        self.proximity_at.append(time.monotonic())
        self.proximity.append(msg)

    def _on_diagnostics(self, msg: Any) -> None:
        for status in msg.status:
            if status.name == "khepera_driver: serial link":
                level = status.level[0] if isinstance(status.level, bytes) else status.level
                values = {kv.key: kv.value for kv in status.values}
                self.diagnostics.append({"level": str(level), **values})

    def wait_proximity(self, values: list[int], timeout: float = 10.0) -> Any:
        """The first proximity message (after the ones seen so far) with ``values`` / 4000."""
        start = len(self.proximity)
        want = [min(1.0, v / 4000.0) for v in values]

        def seen() -> Any:
            for msg in self.proximity[start:]:
                if list(msg.proximity) == pytest.approx(want, rel=1e-6):
                    return msg
            return None

        return wait_for(seen, timeout, what=f"ir/proximity {values}")


@pytest.fixture
def listener(node_factory: Any) -> Listener:
    return Listener(node_factory("listener"))


@pytest.fixture
def commander(node_factory: Any) -> Any:
    from geometry_msgs.msg import Twist
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from khepera_msgs.msg import WheelCommand

    node = node_factory("commander")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    node.wheel_cmd = node.create_publisher(WheelCommand, "wheel_cmd", qos)
    node.cmd_vel = node.create_publisher(Twist, "cmd_vel", qos)
    return node


def wheel_cmd(left: float, right: float, answers: Any = None) -> Any:
    """A wheel_cmd (m/s); ``answers``: the stamp of the reading it answers (None: unstamped)."""
    from khepera_msgs.msg import WheelCommand

    msg = WheelCommand(left=left, right=right)
    if answers is not None:
        msg.header.stamp = answers
    return msg


def command_until(commander: Any, msg: Any, predicate: Callable[[], Any], what: str) -> Any:
    """Publish ``msg`` on wheel_cmd (or cmd_vel for a Twist) until ``predicate`` holds."""
    publisher = commander.wheel_cmd if hasattr(msg, "left") else commander.cmd_vel
    wait_for_subscriber(commander, publisher.topic_name)
    return wait_for(lambda: publisher.publish(msg) or predicate(), 10.0, 0.02, what)


# --- what the node publishes ----------------------------------------------------------------


def test_published_values_match_the_peers_lines(start_driver, peer, listener) -> None:
    peer.speeds = (21872, -10936)  # firmware 3: 0.1 and -0.05 m/s
    start_driver()
    wait_for_publisher(listener.node, "ir/proximity")
    msg = listener.wait_proximity(IR)
    assert list(msg.names) == list(robot.IR_NAMES)
    assert list(msg.raw) == IR and msg.header.frame_id == "base_link"
    assert msg.proximity[5] == 1.0  # 4095 / 4000, clamped
    assert msg.robot_stamp >= 1  # the peer's counter: one per N

    wait_for(lambda: all(listener.ranges.values()), what="a Range on every ir/<sensor>")
    for name, raw in zip(robot.IR_NAMES, IR, strict=True):
        r = listener.ranges[name][-1]
        assert r.header.frame_id == f"ir_{name}"
        assert r.radiation_type == r.INFRARED
        assert (r.min_range, r.max_range) == pytest.approx((0.0, 0.15))
        assert r.field_of_view == pytest.approx(math.radians(30))
        expected = robot.ir_distance(raw)
        if math.isinf(expected):
            assert math.isinf(r.range) and r.range > 0, name
        else:
            assert r.range == pytest.approx(expected, rel=1e-6), name
    assert math.isinf(listener.ranges["left_90"][-1].range)  # 10: nothing seen
    assert listener.ranges["right_45"][-1].range == pytest.approx(0.0)  # 4095: touching
    assert listener.ranges["front_left"][-1].range == pytest.approx(0.0495, abs=1e-6)  # 420

    wait_for(lambda: listener.speeds, what="joint_states")
    joints = listener.speeds[-1]
    assert list(joints.name) == ["left_wheel_joint", "right_wheel_joint"]
    radius = robot.WHEEL_RADIUS  # rad/s: m/s over the wheel radius
    assert list(joints.velocity) == pytest.approx([0.1 / radius, -0.05 / radius])

    # The next reading is published as it comes.
    peer.ir = [100] * 11
    listener.wait_proximity([100] * 11)


def test_odometry_and_frames(start_driver, peer, node_factory) -> None:
    """odom follows the encoder counts (R) with the reported speeds as its twist, /tf carries
    the same pose as odom -> base_link, and /tf_static the 11 sensors' documented poses, latched
    for a subscriber that comes late."""
    from nav_msgs.msg import Odometry
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from tf2_msgs.msg import TFMessage

    from gpfrl_ros.frames import quaternion_yaw
    from khepera3.odometry import METRES_PER_PULSE

    node = node_factory("odom_listener")
    odom: list[Any] = []
    tf: list[Any] = []
    node.create_subscription(Odometry, "odom", odom.append, 10)
    node.create_subscription(TFMessage, "/tf", tf.append, 100)
    peer.speeds = (21872, 21872)  # 0.1 m/s each (firmware 3)
    peer.positions = (5000, 5000)  # not zero at the start: the first counts are the baseline
    start_driver()
    wait_for(lambda: odom and tf, what="odom and /tf")
    first = odom[-1]
    assert (first.header.frame_id, first.child_frame_id) == ("odom", "base_link")
    assert first.pose.pose.position.x == 0.0
    assert first.twist.twist.linear.x == pytest.approx(0.1)
    assert first.twist.twist.angular.z == pytest.approx(0.0, abs=1e-9)

    ahead = round(0.5 / METRES_PER_PULSE)
    peer.positions = (5000 + ahead, 5000 + ahead)  # half a metre straight on
    wait_for(lambda: odom[-1].pose.pose.position.x > 0.4, what="odom 0.5 m ahead")
    assert odom[-1].pose.pose.position.x == pytest.approx(0.5, abs=1e-4)
    quarter = round(math.pi / 4 * robot.WHEEL_BASE / METRES_PER_PULSE)  # pi/2 on the spot
    peer.positions = (5000 + ahead - quarter, 5000 + ahead + quarter)
    wait_for(lambda: quaternion_yaw(odom[-1].pose.pose.orientation) > 1.5, what="odom turned")
    last = odom[-1]
    assert quaternion_yaw(last.pose.pose.orientation) == pytest.approx(math.pi / 2, abs=1e-3)
    assert last.pose.pose.position.x == pytest.approx(0.5, abs=1e-3)
    cov = list(last.pose.covariance)
    assert cov[0] > 0 and cov[7] > 0 and cov[35] > 0  # x, y, yaw: grown with the travel
    assert cov[1] == pytest.approx(cov[6]) and cov[5] == pytest.approx(cov[30])  # symmetric

    def matching() -> Any:  # the /tf message with the last odom's stamp
        for msg in reversed(tf):
            t = msg.transforms[0]
            if (t.header.stamp.sec, t.header.stamp.nanosec) == (
                    last.header.stamp.sec, last.header.stamp.nanosec):
                return t
        return None

    t = wait_for(matching, what="the /tf of the last odom")
    assert (t.header.frame_id, t.child_frame_id) == ("odom", "base_link")
    assert t.transform.translation.x == pytest.approx(last.pose.pose.position.x)
    assert t.transform.rotation.z == pytest.approx(last.pose.pose.orientation.z)

    static: list[Any] = []  # subscribed after the driver published: latched
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip
    node.create_subscription(TFMessage, "/tf_static", static.append, latched)
    wait_for(lambda: static, what="/tf_static")
    frames = {t.child_frame_id: t for t in static[0].transforms}
    assert set(frames) == {f"ir_{name}" for name in robot.IR_NAMES}
    assert {t.header.frame_id for t in frames.values()} == {"base_link"}
    fl = frames["ir_front_left"].transform
    assert (fl.translation.x, fl.translation.y) == pytest.approx((0.0656, 0.0155))
    assert math.degrees(quaternion_yaw(fl.rotation)) == pytest.approx(13.3)
    down = frames["ir_ground_left"].transform.rotation  # x turned to point at the floor
    assert 1 - 2 * (down.x**2 + down.y**2) == pytest.approx(0.0, abs=1e-9)  # R[2][2] = cos(pi/2)
    assert 2 * (down.x * down.z - down.w * down.y) == pytest.approx(-1.0)  # x axis -> -z


def test_on_sim_time_the_cycle_runs_and_stamps_are_the_robots_time(
    start_driver, peer, listener
) -> None:
    """With use_sim_time and no /clock at all (simulated time standing still, as it does in
    lock-step until the driver asks for a reading) the cycle still runs: its timers are on the
    steady clock. stamp_source auto then stamps each reading with the time stamp of its N reply
    (ms), and the speeds of its cycle with the same."""
    start_driver(use_sim_time=True)
    wait_for(lambda: len(listener.proximity) >= 5 and len(listener.speeds) >= 5,
             what="readings and speeds on a clock that stands still")  # fmt: skip
    for msg in listener.proximity:  # the peer's time stamp counts its N replies: 1 ms each
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, msg.robot_stamp * 10**6)
    readings = {m.header.stamp.nanosec for m in listener.proximity}
    assert {m.header.stamp.nanosec for m in listener.speeds[1:-1]} <= readings


def test_without_odometry_no_r_is_sent(start_driver, peer, listener) -> None:
    start_driver(odometry=False)
    wait_for(lambda: len(listener.proximity) >= 3, what="three readings")
    assert peer.commands("R") == [] and peer.commands("E")


def seconds_monotonic(stamp: Any) -> float:
    """A header stamp of the node's (system) clock as ``time.monotonic()`` seconds."""
    return stamp.sec + stamp.nanosec * 1e-9 - (time.time() - time.monotonic())


def arrivals(peer: KheperaPeer, letter: bytes) -> list[float]:
    """When the peer received each command line starting with ``letter``, in order."""
    return [t for t, line in zip(peer.received_at, peer.received, strict=True)
            if line[:1] == letter]  # fmt: skip


def test_stamps_are_the_times_the_requests_were_sent(start_driver, peer, listener) -> None:
    """With 0.1 s of latency, each reading is stamped with the time its N was sent (the
    peer's arrival time of the N whose counter it carries), not the time it was published,
    and so are its ir/<sensor> ranges; each joint_states with the time of an E."""
    peer.latency = 0.1
    start_driver(rate_hz=5.0, request_timeout=0.25)
    wait_for(lambda: len(listener.proximity) >= 5 and len(listener.speeds) >= 5, 10.0,
             what="five readings and wheel speeds")  # fmt: skip
    n_at, e_at = arrivals(peer, b"N"), arrivals(peer, b"E")
    worst = 0.0
    for msg in listener.proximity:
        off = seconds_monotonic(msg.header.stamp) - n_at[msg.robot_stamp - 1]
        worst = max(worst, abs(off))
    for msg in listener.speeds:
        worst = max(worst, min(abs(seconds_monotonic(msg.header.stamp) - t) for t in e_at))
    print(f"largest stamp - arrival at the peer: {worst * 1000:.2f} ms")
    assert worst < 0.02  # the latency is 0.1 s: a publication-time stamp would be off by it
    stamps = {(m.header.stamp.sec, m.header.stamp.nanosec) for m in listener.proximity}
    for name in robot.IR_NAMES:  # each sensor's range has its reading's stamp
        assert {(m.header.stamp.sec, m.header.stamp.nanosec) for m in listener.ranges[name]} \
            <= stamps | {(0, 0)}


@pytest.mark.parametrize("max_in_flight", [1, 12])
def test_a_late_reply_is_never_published_as_a_later_request_s(
    start_driver, peer, listener, max_in_flight
) -> None:
    """A robot whose replies take 0.3 s at times against a request_timeout of 0.25 s: each
    late reply is drained, and every reading published is the reply to the N sent at its
    stamp (the nearest N to the stamp is the one whose counter it carries), none one
    request old; pipelined too (Ns 50 ms apart, several on their way)."""
    node = start_driver(rate_hz=20.0, request_timeout=0.25, max_in_flight=max_in_flight)
    listener.wait_proximity(IR)
    end = time.monotonic() + 6.0
    while time.monotonic() < end:  # 0.3 s of latency for 1 s, none for 0.5 s
        peer.latency = 0.3 if (end - time.monotonic()) % 1.5 > 0.5 else 0.0
        time.sleep(0.01)
    peer.latency = 0.0
    time.sleep(0.5)
    n_at = arrivals(peer, b"N")
    published = [m for m in listener.proximity if m.robot_stamp <= len(n_at)]
    for msg in published:
        stamp = seconds_monotonic(msg.header.stamp)
        nearest = min(range(len(n_at)), key=lambda i: abs(n_at[i] - stamp))
        assert nearest + 1 == msg.robot_stamp, (
            f"reading {msg.robot_stamp} stamped {stamp - n_at[msg.robot_stamp - 1]:+.3f} s "
            f"from its N, as the answer to N {nearest + 1}"
        )
    late = node.stats.late_lines
    print(f"{len(published)} readings, all fresh; {late} late lines drained, "
          f"{node.stats.timeouts} timeouts")  # fmt: skip
    assert late >= 3 and len(published) >= 12


def test_diagnostics_report_the_link(start_driver, listener) -> None:
    start_driver(rate_hz=20.0)
    wait_for(
        lambda: [d for d in listener.diagnostics if float(d["loop rate (Hz)"]) > 0],
        what="diagnostics with a loop rate",
    )
    d = listener.diagnostics[-1]
    assert d["connected"] == "true" and d["firmware"] == "3.0"
    assert d["speed units per mm/s"] == "218.72"
    assert 10.0 < float(d["loop rate (Hz)"]) < 25.0
    assert 0.0 < float(d["round trip mean (ms)"]) <= float(d["round trip max (ms)"]) < 50.0
    assert d["timeouts"] == "0" and d["protocol errors"] == "0"


# --- what reaches the robot -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("firmware", "params", "expected"),
    [
        ((3, 0), {}, (21872, -13123)),  # 218.72 units per mm/s
        ((2, 7), {}, (14401, -8641)),  # 144.01
        ((3, 0), {"speed_factor": 100.0}, (10000, -6000)),  # the parameter wins
    ],
)
def test_wheel_commands_reach_the_peer_in_firmware_units(
    start_driver, peer, commander, firmware, params, expected
) -> None:
    peer.firmware = firmware
    start_driver(**params)
    wait_for(lambda: peer.commands("D"), what="a first D")
    assert peer.commands("D")[0] == b"D,0,0"  # stopped until a command arrives
    command_until(commander, wheel_cmd(0.1, -0.06), lambda: peer.wheels == expected, f"{expected}")
    assert f"D,{expected[0]},{expected[1]}".encode() in peer.received


def test_cmd_vel_limiting_and_refused_commands(start_driver, peer, commander) -> None:
    from geometry_msgs.msg import Twist

    node = start_driver(command_timeout=5.0)
    twist = Twist()
    twist.linear.x, twist.angular.z = 0.1, 0.5  # wheels 0.1 -+ 0.5 * 0.08841 / 2
    command_until(commander, twist, lambda: peer.wheels == (17038, 26706), "cmd_vel")
    command_until(commander, wheel_cmd(1.0, -1.0), lambda: peer.wheels == (43744, -43744), "limit")
    # a turn faster than max_wheel_speed keeps its ratio (each wheel clamped alone: 1 to 1)
    command_until(commander, wheel_cmd(0.4, 0.1), lambda: peer.wheels == (43744, 10936), "ratio")
    twist.linear.x, twist.angular.z = 0.3, 2.0  # both wheels above 0.2 m/s, a left turn
    half = 2.0 * robot.WHEEL_BASE / 2.0
    want = round((0.3 - half) / (0.3 + half) * 43744)
    command_until(commander, twist, lambda: peer.wheels == (want, 43744), "cmd_vel ratio")
    for bad in ((math.nan, 0.1), (0.1, math.inf)):
        commander.wheel_cmd.publish(wheel_cmd(*bad))
    wait_for(lambda: node.cycle.counts["rejected_commands"] == 2, what="two refused commands")
    time.sleep(0.1)  # a few cycles: the refused commands must not have reached the robot
    assert peer.wheels[1] == 43744


def test_watchdog_stops_the_wheels(start_driver, peer, commander) -> None:
    node = start_driver(command_timeout=0.3)
    wait_for_subscriber(commander, "wheel_cmd")
    commander.wheel_cmd.publish(wheel_cmd(0.05, 0.05))
    sent = time.monotonic()
    wait_for(lambda: peer.wheels == (10936, 10936), what="the command at the robot")
    wait_for(lambda: peer.wheels == (0, 0), timeout=2.0, what="the watchdog's stop")
    elapsed = time.monotonic() - sent
    assert 0.25 < elapsed < 1.0, elapsed
    assert node.cycle.counts["watchdog_stops"] == 1


def test_lockstep_answers_each_reading_with_its_own_command(
    start_driver, peer, node_factory
) -> None:
    """A controller that takes 60 ms per reading and answers with the reading's stamp: in
    lock-step every D carries the answer to the N just before it, and the next N waits for
    it (the free-running driver would send the stale command at 50 Hz). The same answer
    sent again 10 ms later names a reading no longer awaiting one: it is refused as stale
    and never reaches the robot."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

    from khepera_msgs.msg import IrReadings, WheelCommand

    node = start_driver(lockstep=True, command_timeout=5.0)
    time.sleep(0.5)
    assert peer.commands("B") and not peer.commands("N")  # no cycle without a controller

    controller = node_factory("slow_controller")
    readings: list[tuple[float, Any]] = []
    answered = [0]
    again: list[tuple[float, Any]] = []
    controller.create_subscription(
        IrReadings, "ir/proximity", lambda m: readings.append((time.monotonic(), m.header.stamp)),
        qos_profile_sensor_data,
    )  # fmt: skip
    pub = controller.create_publisher(
        WheelCommand, "wheel_cmd", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    )

    def answer() -> None:  # the k-th reading is answered with k mm/s, 60 ms after it came
        k = answered[0]
        if len(readings) > k and time.monotonic() - readings[k][0] >= 0.06:
            answered[0] = k + 1
            pub.publish(wheel_cmd(0.001 * (k + 1), -0.001 * (k + 1), readings[k][1]))
            again.append((time.monotonic(), readings[k][1]))
        if again and time.monotonic() - again[0][0] >= 0.01:  # the same reading, answered late
            pub.publish(wheel_cmd(0.05, 0.05, again.pop(0)[1]))

    controller.create_timer(0.005, answer)
    wait_for(lambda: len(peer.commands("D")) >= 12, timeout=15.0, what="12 answered readings")
    wait_for(lambda: node.cycle.counts["stale_commands"] >= 11, what="the late answers refused")
    connected = peer.received.index(b"B")  # after the connection's stop and B
    lines = [c for c in peer.received[connected:] if c[:1] in (b"N", b"D")]
    lines = lines[: 2 * (len(lines) // 2)]
    assert lines[0::2] == [b"N"] * (len(lines) // 2), lines  # N and D alternate
    sent = [protocol.parse_command(c).args for c in lines[1::2]]
    units = [robot.speed_to_units(0.001 * k, 218720.0) for k in range(1, len(sent) + 1)]
    assert sent == [(u, -u) for u in units], sent
    assert node.cycle.counts["lockstep_timeouts"] == 0


def test_lockstep_stops_the_wheels_when_no_answer_comes(
    start_driver, peer, commander, listener
) -> None:
    node = start_driver(lockstep=True, command_timeout=0.3)
    wait_for_subscriber(commander, "wheel_cmd")  # a controller exists, but never answers
    wait_for(lambda: len(peer.commands("N")) >= 3, timeout=5.0, what="three readings")
    assert set(peer.commands("D")) == {b"D,0,0"}
    assert node.cycle.counts["lockstep_timeouts"] >= 2
    n, d = len(peer.commands("N")), len(peer.commands("D")) - 1  # the connection's own stop
    assert n - 1 <= d <= n  # one stop per unanswered reading, the newest may still wait


# --- link faults ----------------------------------------------------------------------------


def test_junk_partial_lines_and_silence_are_survived(start_driver, peer, listener) -> None:
    node = start_driver()
    listener.wait_proximity(IR)
    junk = [
        b"\xff\xfe\x00junk\r\n",  # garbage
        b"n,1,2\r\n",  # too few fields
        b"e,1,2\r\n",  # the wrong letter
        b"n,5000" + b",1" * 11 + b"\r\n",  # out of range
        b"n,1,2,3",  # a partial line: times out
        b"",  # silence
        b"n,x" + b",1" * 11 + b"\r\n",  # not a number
    ]
    bad = iter(junk * 3)
    peer.script = lambda line: next(bad, None) if line == b"N" else None
    wait_for(lambda: node.stats.timeouts >= 6 and node.stats.protocol_errors >= 12,
             what="the junk answered")  # fmt: skip
    peer.ir = [200] * 11
    listener.wait_proximity([200] * 11)
    # Nothing of the junk was ever published: every message is one of the two true readings.
    good = ([v / 4000 for v in [min(x, 4000) for x in IR]], [0.05] * 11)
    for msg in listener.proximity:
        assert any(list(msg.proximity) == pytest.approx(g, rel=1e-6) for g in good)
    assert node.client.is_open and node.cycle.counts["connects"] == 1

    # Silence for many cycles: the port is closed and reopened (backoff), then it resumes.
    peer.script = lambda line: b""
    wait_for(lambda: not node.client.is_open, what="the silent link given up")
    peer.script = None
    peer.ir = [300] * 11
    listener.wait_proximity([300] * 11)
    assert node.cycle.counts["connects"] == 2 and len(peer.commands("B")) >= 2


def test_reconnects_when_the_port_comes_back(start_driver, peer, listener) -> None:
    node = start_driver()
    listener.wait_proximity(IR)
    peer.vanish()  # Bluetooth drops: /dev/rfcomm0 disappears ...
    wait_for(lambda: any(d["connected"] == "false" for d in listener.diagnostics),
             what="diagnostics: disconnected")  # fmt: skip
    assert listener.diagnostics[-1]["level"] == "2"  # ERROR
    assert int(listener.diagnostics[-1]["link failures"]) >= 1
    peer.ir = [1234] * 11
    peer.reappear()  # ... and comes back under the same name, a different pty behind it
    listener.wait_proximity([1234] * 11)
    assert node.cycle.counts["connects"] == 2
    wait_for(lambda: listener.diagnostics[-1]["connected"] == "true", what="diagnostics: connected")


# --- never blind: faults of a robot over Bluetooth ---------------------------------------------

#: Replies of a faulty robot, as a function of the normal one (CR LF included).
FAULTS: dict[str, Callable[[bytes], bytes]] = {
    "wrong letter": lambda reply: b"z" + reply[1:],
    "too many fields": lambda reply: reply.rstrip(b"\r\n") + b",7\r\n",
    "too few fields": lambda reply: reply[:1] + b"\r\n",
    "random bytes": lambda reply: b"\x8f\x13\xfe#%\x00\x7f!\r\n",
    "silence": lambda reply: b"",
}
BLUETOOTH = 0.12  # s, a round trip over Bluetooth serial


class Controller:
    """A controller publishing one wheel command at 20 Hz (in a thread) while it is used."""

    def __init__(self, commander: Any, left: float, right: float) -> None:
        import threading

        self.publisher = commander.wheel_cmd
        self.msg = wheel_cmd(left, right)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        wait_for_subscriber(commander, self.publisher.topic_name)

    def _run(self) -> None:
        while not self._stop.wait(0.05):
            self.publisher.publish(self.msg)

    def __enter__(self) -> Controller:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


@pytest.mark.parametrize("max_in_flight", [1, 12])
@pytest.mark.parametrize("fault", sorted(FAULTS))
def test_a_faulty_robot_is_never_left_driving_blind(
    start_driver, peer, commander, fault, max_in_flight
) -> None:
    """4 s of bad replies (or none) while a controller commands at 20 Hz, over a link with
    Bluetooth's round trip, stop-and-wait and pipelined: the robot never keeps a non-zero
    speed unsupervised for longer than command_timeout plus one request_timeout, and each
    reopened link starts with a stop."""
    peer.latency = BLUETOOTH
    timeout, request_timeout = 2.0, 0.25
    node = start_driver(rate_hz=20.0, command_timeout=timeout, request_timeout=request_timeout,
                        max_in_flight=max_in_flight)  # fmt: skip
    moving = (21872, 21872)
    with Controller(commander, 0.1, 0.1):
        wait_for(lambda: peer.wheels == moving, 10.0, what="moving")
        start = time.monotonic()
        bad = FAULTS[fault]
        peer.script = lambda line: bad(RobotSide.handle(peer, line))
        time.sleep(4.0)
        peer.script = None
        healed = len(peer.received)
        wait_for(lambda: peer.wheels == moving and len(peer.received) > healed, 15.0,
                 what="moving again after the fault")  # fmt: skip
        end = time.monotonic()
    blind = peer.longest_blind(start, end)
    assert blind <= timeout + request_timeout, f"{fault}: blind for {blind:.2f} s"
    lines = peer.received
    # each connection attempt (a B, retried on a bad reply) starts with a stop
    firmware = [i for i, line in enumerate(lines) if line == b"B" and lines[i - 1] != b"B"]
    assert firmware and all(lines[i - 1] == b"D,0,0" for i in firmware), lines
    print(f"{fault}: longest blind {blind:.2f} s, {node.cycle.counts['connects']} connects")


# --- on time over Bluetooth: pipelining ------------------------------------------------------


def test_pipelined_over_bluetooth_the_loop_keeps_15_hz_with_fresh_readings(
    start_driver, peer, listener, commander
) -> None:
    """Round trips of 120-150 ms (a delay line: 120 ms plus up to 30 ms of jitter), rate_hz 20:
    stop-and-wait would manage under 3 cycles/s. Pipelined (12 in flight) the node publishes
    at least 15 readings a second, each stamped with its N's time and received at most one
    round trip (150 ms, plus the executor's margin) after it; the controller's commands reach
    the robot."""
    peer.latency, peer.jitter = BLUETOOTH, 0.03
    node = start_driver(rate_hz=20.0, request_timeout=0.25, max_in_flight=12)
    with Controller(commander, 0.1, 0.1):
        wait_for(lambda: peer.wheels == (21872, 21872), 10.0, what="moving")
        first = len(listener.proximity)
        t0 = time.monotonic()
        time.sleep(4.0)
        window = listener.proximity[first:], listener.proximity_at[first:]
        elapsed = time.monotonic() - t0
    rate = len(window[0]) / elapsed
    n_at = arrivals(peer, b"N")
    ages, stamp_errors = [], []
    for msg, received in zip(*window, strict=True):
        stamp = seconds_monotonic(msg.header.stamp)
        stamp_errors.append(abs(stamp - n_at[msg.robot_stamp - 1]))
        ages.append(received - stamp)
    ages.sort()
    p95 = ages[int(0.95 * (len(ages) - 1))]
    print(f"pipelined at 120-150 ms: {rate:.1f} readings/s, age median "
          f"{ages[len(ages) // 2] * 1000:.0f} ms, p95 {p95 * 1000:.0f} ms, max "
          f"{ages[-1] * 1000:.0f} ms; {node.stats.timeouts} timeouts, "
          f"{node.cycle.counts['pipeline_full']} skipped")  # fmt: skip
    assert rate >= 15.0
    assert max(stamp_errors) < 0.04  # each its own N's time (the Ns are 50 ms apart)
    assert min(ages) >= BLUETOOTH  # (a reading cannot come before its round trip)
    assert p95 <= BLUETOOTH + 0.03 + 0.05  # one round trip (with jitter), a loaded machine's margin
    assert node.stats.timeouts == 0 and node.stats.protocol_errors == 0
    d_at = arrivals(peer, b"D")
    assert len(d_at) >= 15 * elapsed  # the commands kept coming too


def test_pipelining_with_lockstep_is_refused_naming_the_parameter(start_driver) -> None:
    with pytest.raises(ParameterError, match="parameter 'max_in_flight': lockstep"):
        start_driver(lockstep=True, max_in_flight=4)


# --- the executable: shutdown and parameters ------------------------------------------------


def _executable(ros_workspace: Path) -> Path:
    return ros_workspace / "khepera_driver" / "lib" / "khepera_driver" / "khepera_driver"


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT])
def test_shutdown_stops_the_wheels(ros_workspace, ros_process, peer, commander, signum) -> None:
    config = ros_workspace / "khepera_driver" / "share" / "khepera_driver" / "config"
    driver = ros_process(
        _executable(ros_workspace), "--ros-args", "--params-file", config / "khepera_driver.yaml",
        "-p", f"port:={peer.port}", "-p", "command_timeout:=10", "-p", "rate_hz:=50",
    )  # fmt: skip
    driver.wait_for_output("connected to")
    command_until(commander, wheel_cmd(0.1, 0.1), lambda: peer.wheels == (21872, 21872), "moving")
    if signum == signal.SIGINT:
        assert driver.stop() == 0  # SIGINT, must exit 0
    else:
        os.killpg(driver.pid, signum)  # a closed terminal, a dropped ssh connection: SIGHUP
        driver.stopped = True
        assert driver.popen.wait(5.0) == 0, driver.output()
    assert peer.wheels == (0, 0)
    assert peer.commands("D")[-1] == b"D,0,0"
    assert "wheels stopped; closing the port" in driver.output()


def test_a_loop_below_80_percent_of_its_rate_is_said(ros_workspace, ros_process, peer) -> None:
    """Over a Bluetooth round trip the stop-and-wait loop cannot keep 20 Hz: the console says
    so (the diagnostics alone are easy to miss)."""
    peer.latency = BLUETOOTH
    driver = ros_process(
        _executable(ros_workspace), "--ros-args", "-p", f"port:={peer.port}",
        "-p", "rate_hz:=20.0",
    )  # fmt: skip
    driver.wait_for_output("below 80 % of rate_hz 20", timeout=20.0)
    assert "round trips of" in driver.output()
    assert driver.stop() == 0


def test_the_executable_survives_a_missing_port(ros_workspace, ros_process, tmp_path) -> None:
    driver = ros_process(
        _executable(ros_workspace), "--ros-args", "-p", f"port:={tmp_path / 'absent'}"
    )
    driver.wait_for_output("Usual causes")  # what a new user needs to hear
    assert f"cannot open {tmp_path / 'absent'}" in driver.output()
    assert "attempt 1," in driver.output() and "rfcomm bind" in driver.output()
    time.sleep(0.5)
    assert driver.running()
    assert driver.stop() == 0


@pytest.mark.parametrize(
    ("arg", "message"),
    [
        ("rate_hz:=-1.0", "khepera_driver: parameter 'rate_hz': must be > 0, got -1.0"),
        ("baud:=fast", "parameter 'baud': must be an integer, got 'fast'"),
        ("speed_factor:=-2", "parameter 'speed_factor': must be >= 0, got -2"),
    ],
)
def test_bad_parameters_exit_naming_the_parameter(ros_workspace, ros_process, arg, message) -> None:
    driver = ros_process(_executable(ros_workspace), "--ros-args", "-p", arg)
    wait_for(lambda: not driver.running(), timeout=10.0, what="the driver to exit")
    assert driver.stop(check=False) == 2
    assert message in driver.output()


def test_validate_names_each_bad_parameter() -> None:
    settings = validate(DriverSettings, {"rate_hz": 20})  # an integer for a float is fine
    assert settings == DriverSettings(rate_hz=20.0) and settings.port == "/dev/rfcomm0"
    assert validate(DriverSettings, {"ir_frame_prefix": ""}).ir_frame_prefix == ""  # no prefix
    for name, value, rule in [
        ("port", "", "must not be empty"), ("baud", 0, "must be >= 1"),
        ("baud", 9600.0, "must be an integer"), ("retries", -1, "must be >= 0"),
        ("command_timeout", 0.0, "must be > 0"), ("max_wheel_speed", math.nan, "must be finite"),
        ("ir_full_scale", True, "must be a number"), ("wheel_base", -0.1, "must be > 0"),
        ("reconnect_max_interval", "2", "must be a number"), ("speed_factor", -1.0, "must be >= 0"),
        ("lockstep", 1, "must be true or false"), ("rate_hz", 0, "must be > 0"),
        ("max_in_flight", 0, "must be >= 1"), ("max_in_flight", 65, "must be <= 64"),
        ("speeds_every", 0, "must be >= 1"),
    ]:  # fmt: skip
        with pytest.raises(ParameterError, match=f"parameter '{name}': {rule}"):
            validate(DriverSettings, {name: value})


def test_the_yaml_file_documents_every_parameter_with_its_default() -> None:
    import yaml

    path = Path(__file__).resolve().parents[1] / "config" / "khepera_driver.yaml"
    text = path.read_text()
    values = yaml.safe_load(text)["/**"]["ros__parameters"]
    table = specs(DriverSettings)
    assert values == {name: default for name, (default, _) in table.items()}
    lines = text.splitlines()
    for name in table:  # each is preceded by a comment
        (index,) = [i for i, line in enumerate(lines) if line.strip().startswith(f"{name}:")]
        assert lines[index - 1].strip().startswith("#"), name
