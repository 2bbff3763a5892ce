"""``khepera_driver``: a real Khepera III over its serial protocol, as ROS 2 topics.

The node is the wiring: parameters, topics, messages, diagnostics. The cycle itself
(:class:`~khepera_driver.cycle.DriverCycle`: request scheduling, watchdog, lock-step,
reconnection) has no ROS in it. Every cycle (``rate_hz``) it reads the IR proximity readings
(``N``) and the wheel speeds (``E``), publishes them in SI units, each stamped with the time
its request was sent (``ir/proximity``: khepera_msgs/IrReadings, ``ir/<name>``:
sensor_msgs/Range, ``joint_states``: sensor_msgs/JointState of the two wheels, rad/s), and
sends the latest wheel command (``D``; ``wheel_cmd``: khepera_msgs/WheelCommand, or
``cmd_vel``), or a stop when none arrived within ``command_timeout``. With ``odometry`` it
also reads the wheel positions (``R``) and publishes the dead-reckoned pose (``odom``:
nav_msgs/Odometry, with covariances; :mod:`khepera3.odometry`) and the transform
``odom -> base_link`` on ``/tf``; the sensors' poses on the body go out once on ``/tf_static``
(``base_link -> ir_<name>``, latched). A lost link is
reported on ``/diagnostics`` and reopened with backoff; the wheels are stopped on shutdown,
before the port closes.

Over Bluetooth (round trips of 100-150 ms) the three requests of a cycle, one after the other,
take longer than the control period: with ``max_in_flight`` > 1 they are pipelined (written
without waiting, up to that many on their way, replies matched in order; ``speeds_every``
reads the wheel speeds every that many cycles), each reading published as soon as its reply is
read, and each wheel command sent as soon as it arrives.

With ``lockstep`` the cycle waits for the controller: it starts once ``wheel_cmd`` (or
``cmd_vel``) has a publisher and ``ir/proximity`` a matched subscription, and after each
reading it sends ``D`` only when the command answering that reading arrives (a stop if none
does within ``command_timeout``), and only then starts the next cycle. A ``wheel_cmd`` answers
the reading whose stamp its header carries: one answering an earlier reading is refused as
stale (a zero stamp, or ``cmd_vel``, answers the reading awaiting an answer). Against the
simulator in ``step_on_request`` mode, which advances one control period per ``N``, this makes
a run independent of the timing of the processes: the same seeds give the same run.

Stamps (``stamp_source``): ``host``, the node's clock when the request was sent; ``robot``,
the time stamp of the ``N`` reply (milliseconds, unwrapped across its 32-bit wrap) as a time
on the node's clock, and the speeds and positions of its cycle with the same stamp; ``auto``
(the default), ``robot`` when ``use_sim_time`` is on, else ``host``. The simulator's stamp is
its simulated time, so with ``use_sim_time`` every message of a simulated graph is on the one
clock of ``/clock`` (the real robot's counter is not a clock to rely on: ``host`` there).
The cycle's timers run on the steady clock either way: in lock-step against
``step_on_request`` simulated time only moves when the driver asks. The
protocol and the robot's units: ``docs/khepera3.md``.

    ros2 run khepera_driver khepera_driver --ros-args -p port:=/dev/rfcomm0
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.time import Time
from sensor_msgs.msg import JointState, Range
from tf2_msgs.msg import TFMessage

from gpfrl_ros import ParameterError, declare, param, run
from gpfrl_ros.frames import planar_transform, yaw_quaternion
from khepera3 import robot
from khepera3.odometry import TRAVEL_VARIANCE, WheelOdometry, body_twist, counter_delta
from khepera3.protocol import IrReply
from khepera_driver.client import KheperaClient, LinkStats
from khepera_driver.cycle import POLL_PERIOD, DriverCycle
from khepera_msgs.msg import IrReadings, WheelCommand

DIAGNOSTICS_PERIOD = 1.0  # s
SLOW_WARNING_EVERY = 10.0  # s between warnings that the loop runs below 80 % of rate_hz
REQUESTS_PER_CYCLE = 3  # N, E, D, one after the other (and R with odometry)
#: Variance of the planar pose's other three axes (z, roll, pitch): known to be zero on the
#: floor, kept just above zero so that a filter can invert the matrix.
PLANAR_VARIANCE = 1e-9
#: Noise sd (m/s) of a wheel speed the robot reports, for the twist's covariance.
WHEEL_SPEED_SD = 0.005
#: The planar pose's x, y and yaw among odom's six axes (x, y, z, roll, pitch, yaw).
PLANAR_AXES = (0, 1, 5)
TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)  # as tf2 publishes /tf
TF_STATIC_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip
#: The wheels' joint names on joint_states (the convention of differential-drive robots).
WHEEL_JOINTS = ("left_wheel_joint", "right_wheel_joint")


@dataclass(frozen=True)
class DriverSettings:
    """The driver's parameters (all read-only: set them at start). Floats accept integers."""

    port: str = param("/dev/rfcomm0", "serial port or pyserial URL (/dev/ttyUSB0, "
                      "socket://host:port)", nonempty=True)  # fmt: skip
    baud: int = param(115200, "baud rate (8N1, no flow control)", minimum=1)
    rate_hz: float = param(20.0, "control and sensing cycles per second", above=0.0)
    command_timeout: float = param(
        0.5, "s without a wheel command before the wheels are stopped", above=0.0
    )
    request_timeout: float = param(0.25, "s to wait for each reply", above=0.0)
    retries: int = param(1, "times a timed-out or malformed request is retried", minimum=0)
    max_wheel_speed: float = param(0.2, "m/s; a command with a faster wheel is scaled down, "
                                   "both wheels by one factor", above=0.0)  # fmt: skip
    ir_full_scale: float = param(
        robot.IR_FULL_SCALE, "raw IR reading that normalises to 1 on ir/proximity", above=0.0
    )
    speed_factor: float = param(
        0.0, "firmware speed units per mm/s; 0 = from the firmware version (B)", minimum=0.0
    )
    wheel_base: float = param(
        robot.WHEEL_BASE, "m between the wheels (cmd_vel conversion)", above=0.0
    )
    wheel_radius: float = param(
        robot.WHEEL_RADIUS, "m (wheel angular speeds on joint_states and /diagnostics)",
        above=0.0,
    )
    ir_frame_prefix: str = param("ir_", "frame id of IR sensor <name> is <prefix><name>")
    base_frame: str = param("base_link", "frame of the body (ir/proximity, odom's child)",
                            nonempty=True)  # fmt: skip
    odometry: bool = param(True, "read the wheel positions (R) with the speeds and publish odom "
                           "and odom -> base_link")  # fmt: skip
    odom_frame: str = param("odom", "frame of odom (its origin: where the robot was when the "
                            "driver started)", nonempty=True)  # fmt: skip
    publish_tf: bool = param(True, "publish odom -> base_link on /tf and the sensors' poses on "
                             "/tf_static")  # fmt: skip
    encoder_pulses_per_turn: float = param(
        float(robot.ENCODER_COUNTS_PER_TURN), "encoder pulses per wheel turn (R)", above=0.0
    )
    travel_variance: float = param(
        TRAVEL_VARIANCE, "m^2 per m: variance of each wheel's travel error per metre "
        "travelled (odom's pose covariance)", minimum=0.0,
    )
    reconnect_max_interval: float = param(
        2.0, "s, the longest wait between reconnection attempts", above=0.0
    )
    lockstep: bool = param(
        False, "wait for the command answering each reading before the next cycle"
    )
    max_in_flight: int = param(
        1, "requests on their way at once (pipelining; 1 = wait for each reply)",
        minimum=1, maximum=64,
    )
    speeds_every: int = param(1, "read the wheel speeds (E) every this many cycles", minimum=1)
    stamp_source: str = param("auto", "host: stamps from the node's clock when each request was "
                              "sent; robot: from the N reply's time stamp (ms: the simulator's "
                              "simulated time); auto: robot with use_sim_time, else host",
                              choices=("auto", "host", "robot"))  # fmt: skip


class KheperaDriver(Node):
    """The driver node: one serial link, the IR and wheel topics, /diagnostics."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("khepera_driver", **kwargs)
        self.settings = s = declare(self, DriverSettings)
        if s.lockstep and s.max_in_flight > 1:
            raise ParameterError(
                "parameter 'max_in_flight': lockstep answers one reading at a time and "
                f"pipelines nothing; got {s.max_in_flight} with lockstep true (set "
                "max_in_flight:=1 or lockstep:=false)"
            )
        self.stats = LinkStats()
        self.client = KheperaClient(s.port, s.baud, s.request_timeout, s.retries, self.stats)
        self.cycle = DriverCycle(self.client, s, self)

        sensor_qos = qos_profile_sensor_data
        command_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.proximity_pub = self.create_publisher(IrReadings, "ir/proximity", sensor_qos)
        self.range_pubs = [
            self.create_publisher(Range, f"ir/{name}", sensor_qos) for name in robot.IR_NAMES
        ]
        self.joint_pub = self.create_publisher(JointState, "joint_states", sensor_qos)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.odom = WheelOdometry(
            s.wheel_base, 2.0 * math.pi * s.wheel_radius / s.encoder_pulses_per_turn,
            s.travel_variance,
        )
        self._odom_connects = 0  # the connection the positions' baseline is from
        self._speeds = (0.0, 0.0)  # m/s, the last the robot reported (odom's twist)
        # v = (l + r) / 2 and w = (r - l) / b of two wheels with WHEEL_SPEED_SD each; the
        # three axes a planar robot cannot move in, just above zero
        self._twist_covariance = np.diag([WHEEL_SPEED_SD**2 / 2.0, *[PLANAR_VARIANCE] * 4,
                                          2.0 * WHEEL_SPEED_SD**2 / s.wheel_base**2]
                                         ).ravel().tolist()  # fmt: skip
        self.odom_pub = self.create_publisher(Odometry, "odom", 10) if s.odometry else None
        self.tf_pub = (self.create_publisher(TFMessage, "/tf", TF_QOS)
                       if s.odometry and s.publish_tf else None)  # fmt: skip
        if s.publish_tf:
            self.tf_static_pub = self.create_publisher(TFMessage, "/tf_static", TF_STATIC_QOS)
            self.tf_static_pub.publish(self.sensor_transforms())
        self.create_subscription(WheelCommand, "wheel_cmd", self._on_wheel_cmd, command_qos)
        self.create_subscription(Twist, "cmd_vel", self._on_cmd_vel, command_qos)

        self._ranges = [self._range_template(i) for i in range(robot.N_IR)]

        self._clock_offset: int | None = None  # ns, the node's clock minus time.monotonic()
        # stamp_source robot: the last N reply's time stamp (ms) and its unwrapped value (ns)
        self._robot_ms: int | None = None
        self._robot_ns = 0
        sim_time = bool(self.get_parameter("use_sim_time").value)
        self.robot_stamps = s.stamp_source == "robot" or (s.stamp_source == "auto" and sim_time)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        # pipelined: replies are read as they come, the cycle keeps its own schedule
        period = 1.0 / s.rate_hz
        self.timer = self.create_timer(
            min(POLL_PERIOD, period) if self.cycle.pipelined else period, self._step,
            clock=steady,
        )
        self.diag_timer = self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics,
                                            clock=steady)  # fmt: skip
        self.get_logger().info(
            f"khepera_driver: port {s.port} at {s.baud} baud, {s.rate_hz:g} Hz"
            f"{' in lockstep with the controller' if s.lockstep else ''}"
            f"{f', up to {s.max_in_flight} requests in flight' if self.cycle.pipelined else ''}, "
            f"command timeout {s.command_timeout:g} s, max wheel speed {s.max_wheel_speed:g} m/s"
        )

    def _step(self) -> None:
        """One cycle; the stamps of its messages share one reading of the clocks' offset."""
        self._clock_offset = None
        self.cycle.step()

    # --- commands in -----------------------------------------------------------------------------

    def _on_wheel_cmd(self, msg: WheelCommand) -> None:
        answers = Time.from_msg(msg.header.stamp).nanoseconds or None  # zero: no answer
        self.cycle.accept(float(msg.left), float(msg.right), "wheel_cmd", answers)

    def _on_cmd_vel(self, msg: Twist) -> None:
        v, w = float(msg.linear.x), float(msg.angular.z)
        half = w * self.settings.wheel_base / 2.0
        self.cycle.accept(v - half, v + half, "cmd_vel")

    # --- what the cycle reports (khepera_driver.cycle.CycleEvents) -------------------------------

    def controller_present(self) -> bool:
        """A publisher of commands, and a subscription matched to the readings: a reading
        published before the controller's subscription matched would be lost, and answered
        only by the lock-step's timeout (a stop), off the seed's path."""
        commands = self.count_publishers("wheel_cmd") + self.count_publishers("cmd_vel")
        return commands > 0 and self.proximity_pub.get_subscription_count() > 0

    def log_info(self, message: str) -> None:
        self.get_logger().info(message)

    def log_warning(self, message: str) -> None:
        self.get_logger().warning(message)

    # --- publishing ----------------------------------------------------------------------------

    def _range_template(self, index: int) -> Range:
        msg = Range()
        msg.header.frame_id = f"{self.settings.ir_frame_prefix}{robot.IR_NAMES[index]}"
        msg.radiation_type = Range.INFRARED
        msg.field_of_view = robot.IR_FIELD_OF_VIEW
        msg.min_range = 0.0
        msg.max_range = robot.IR_USEFUL_RANGE
        return msg

    def reading_received(self, ir: IrReply, sent_at: float) -> None:
        """Stamping by the robot's clock: the reply's time stamp is the cycle's time."""
        if not self.robot_stamps:
            return
        if self._robot_ms is None:
            self._robot_ns = ir.timestamp * 1_000_000
        else:
            self._robot_ns += counter_delta(ir.timestamp, self._robot_ms) * 1_000_000
        self._robot_ms = ir.timestamp

    def stamp(self, sent_at: float) -> TimeMsg:
        """Stamping by the robot's clock, the time stamp of the last ``N`` reply. Else the
        node's clock at ``sent_at`` (``time.monotonic()``, the client's clock), with
        the offset between the clocks read once per cycle: the stamps of one cycle keep the
        order and spacing of its requests (the speeds' request follows the reading's), which
        two separate readings of both clocks would not if the thread is preempted between
        them."""
        if self.robot_stamps:
            return Time(nanoseconds=self._robot_ns).to_msg()
        if self._clock_offset is None:
            self._clock_offset = self.get_clock().now().nanoseconds - time.monotonic_ns()
        return Time(nanoseconds=round(sent_at * 1e9) + self._clock_offset).to_msg()

    def publish_ir(self, ir: IrReply, sent_at: float) -> int:
        stamp = self.stamp(sent_at)
        scale = self.settings.ir_full_scale
        readings = IrReadings(names=list(robot.IR_NAMES), raw=list(ir.values),
                              robot_stamp=ir.timestamp)  # fmt: skip
        readings.header.stamp = stamp
        readings.header.frame_id = self.settings.base_frame
        readings.proximity = robot.ir_proximity(ir.values, scale).tolist()
        self.proximity_pub.publish(readings)
        for publisher, msg, raw in zip(self.range_pubs, self._ranges, ir.values, strict=True):
            msg.header.stamp = stamp
            msg.range = robot.ir_distance(raw)
            publisher.publish(msg)
        return Time.from_msg(stamp).nanoseconds

    def sensor_transforms(self) -> TFMessage:
        """``base_link -> ir_<name>`` of the 11 sensors (their documented poses on the body, in
        the plane of base_link; the ground sensors look down)."""
        s, stamp = self.settings, self.get_clock().now().to_msg()
        transforms = []
        for i, (name, pose) in enumerate(zip(robot.IR_NAMES, robot.IR_POSES, strict=True)):
            down = math.pi / 2 if i in robot.GROUND else 0.0
            transforms.append(planar_transform(s.base_frame, f"{s.ir_frame_prefix}{name}",
                                               pose.x, pose.y, pose.heading, stamp,
                                               pitch=down))  # fmt: skip
        return TFMessage(transforms=transforms)

    def publish_positions(self, left: int, right: int, sent_at: float) -> None:
        """Odometry from the wheel positions: ``odom`` and ``odom -> base_link``. After a
        reconnection the first positions are a new baseline (the robot may have restarted its
        counters); the pose goes on from where it was."""
        connects = self.cycle.counts["connects"]
        if connects != self._odom_connects:
            self._odom_connects = connects
            self.odom.rebase()
        self.odom.update(left, right)
        s, stamp = self.settings, self.stamp(sent_at)
        x, y, theta = self.odom.pose
        msg = Odometry(child_frame_id=s.base_frame)
        msg.header.stamp = stamp
        msg.header.frame_id = s.odom_frame
        msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
        msg.pose.pose.orientation = yaw_quaternion(theta)
        pose_cov = np.diag([0.0, 0.0, *[PLANAR_VARIANCE] * 3, 0.0])  # z, roll, pitch: floor
        pose_cov[np.ix_(PLANAR_AXES, PLANAR_AXES)] = self.odom.covariance  # x, y, theta
        msg.pose.covariance = pose_cov.ravel().tolist()
        v, w = body_twist(*self._speeds, s.wheel_base)
        msg.twist.twist.linear.x, msg.twist.twist.angular.z = v, w
        msg.twist.covariance = self._twist_covariance
        assert self.odom_pub is not None  # the cycle reads R only with odometry
        self.odom_pub.publish(msg)
        if self.tf_pub is not None:
            self.tf_pub.publish(TFMessage(transforms=[
                planar_transform(s.odom_frame, s.base_frame, x, y, theta, stamp)]))

    def publish_speeds(self, left: float, right: float, sent_at: float) -> None:
        self._speeds = (left, right)
        radius = self.settings.wheel_radius
        msg = JointState(name=list(WHEEL_JOINTS), velocity=[left / radius, right / radius])
        msg.header.stamp = self.stamp(sent_at)
        self.joint_pub.publish(msg)

    def _publish_diagnostics(self) -> None:
        s, st, cycle = self.settings, self.stats, self.cycle
        connected = self.client.is_open
        rate = cycle.loop_rate()
        counts, firmware = cycle.counts, cycle.firmware
        status = DiagnosticStatus(name="khepera_driver: serial link", hardware_id=s.port)
        if not connected:
            status.level, status.message = DiagnosticStatus.ERROR, "disconnected"
        elif rate < 0.8 * s.rate_hz:
            status.level = DiagnosticStatus.WARN
            status.message = f"connected, loop at {rate:.1f} Hz of {s.rate_hz:g}"
            if not s.lockstep and rate > 0.0:  # (in lock-step the controller sets the pace)
                self.get_logger().warning(
                    f"the loop runs at {rate:.1f} Hz, below 80 % of rate_hz {s.rate_hz:g}: one "
                    f"decision per {1.0 / rate:.2f} s where {1.0 / s.rate_hz:.2f} s is due (round "
                    f"trips of {st.mean_rtt * 1000:.0f} ms, " + (
                        f"up to {s.max_in_flight} requests in flight, "
                        f"{counts['pipeline_full']} skipped for want of room" if cycle.pipelined
                        else f"{REQUESTS_PER_CYCLE + int(s.odometry)} requests a cycle one "
                        "after the other: max_in_flight > 1 pipelines them") + ")",
                    throttle_duration_sec=SLOW_WARNING_EVERY)  # fmt: skip
        else:
            status.level, status.message = DiagnosticStatus.OK, "connected"

        def ms(value: float) -> str:
            return "nan" if math.isnan(value) else f"{value * 1000:.2f}"

        values = {
            "connected": str(connected).lower(),
            "port": s.port,
            "firmware": f"{firmware.version}.{firmware.revision}" if firmware else "unknown",
            "speed units per mm/s": f"{cycle.units_per_m_s / 1000:g}",
            "loop rate (Hz)": f"{rate:.2f}",
            "target rate (Hz)": f"{s.rate_hz:g}",
            "round trip last (ms)": ms(st.last_rtt),
            "round trip mean (ms)": ms(st.mean_rtt),
            "round trip max (ms)": ms(st.max_rtt),
            "requests": str(st.requests),
            "timeouts": str(st.timeouts),
            "protocol errors": str(st.protocol_errors),
            "retries": str(st.retries),
            "link failures": str(st.link_downs),
            "junk bytes": str(st.junk_bytes),
            "late lines drained": str(st.late_lines),
            "connects": str(counts["connects"]),
            "cycles": str(counts["cycles"]),
            "rejected commands": str(counts["rejected_commands"]),
            "watchdog stops": str(counts["watchdog_stops"]),
            "lockstep": str(s.lockstep).lower(),
            "lockstep timeouts": str(counts["lockstep_timeouts"]),
            "max in flight": str(s.max_in_flight),
            "in flight": str(self.client.in_flight),
            "pipeline full": str(counts["pipeline_full"]),
            "requests given up": str(st.given_up),
            "stale commands": str(counts["stale_commands"]),
            "last error": cycle.last_error,
        }
        left, right = cycle.command
        values["command wheel speeds (rad/s)"] = (
            f"{left / s.wheel_radius:.3f},{right / s.wheel_radius:.3f}"
        )
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(array)

    # --- shutdown ----------------------------------------------------------------------------

    def close(self) -> None:
        """Stop the timers, then the wheels (``D,0,0``), then close the port."""
        self.timer.cancel()
        self.diag_timer.cancel()
        self.cycle.close()


def main(args: list[str] | None = None) -> int:
    """Run the node until a stop signal; stop the wheels and close the port; exit 0 (2 for a
    bad parameter)."""
    return run("khepera_driver", KheperaDriver, args)


if __name__ == "__main__":
    raise SystemExit(main())
