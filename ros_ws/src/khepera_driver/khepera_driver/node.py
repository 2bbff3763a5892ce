"""``khepera_driver``: a real Khepera III over its serial protocol, as ROS 2 topics.

Every cycle (``rate_hz``) it reads the IR proximity readings (``N``) and the wheel speeds
(``E``), publishes them in SI units, and sends the latest wheel command (``D``), or a stop when
none arrived within ``command_timeout``. A lost link is reported on ``/diagnostics`` and
reopened with backoff; the wheels are stopped on shutdown, before the port closes.

With ``lockstep`` the cycle waits for the controller: it starts once ``wheel_cmd`` (or
``cmd_vel``) has a publisher, and after each reading it sends ``D`` only when the command
answering that reading arrives (a stop if none does within ``command_timeout``), and only then
starts the next cycle. Against the simulator in ``step_on_request`` mode, which advances one
control period per ``N``, this makes a run independent of the timing of the processes: the
same seeds give the same run.

    ros2 run khepera_driver khepera_driver --ros-args -p port:=/dev/rfcomm0
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import Range
from std_msgs.msg import Float32MultiArray, Float64MultiArray, MultiArrayDimension

from khepera_driver import protocol, robot
from khepera_driver.client import KheperaClient, LinkDown, LinkError, LinkStats, LinkTimeout
from khepera_driver.protocol import Firmware, IrReply, ProtocolError

#: Cycles in a row without any reply before the port is closed and reopened.
SILENT_CYCLES_BEFORE_RECONNECT = 3
FIRST_BACKOFF = 0.1  # s before the first reconnection attempt; doubles up to the maximum
DIAGNOSTICS_PERIOD = 1.0  # s
RATE_WINDOW = 2.0  # s over which the loop rate is measured


class ParameterError(ValueError):
    """A parameter with a value the driver cannot use; the message names it."""


# name -> (default, description). Floats accept integers too (``-p rate_hz:=20``).
PARAMETERS: dict[str, tuple[Any, str]] = {
    "port": ("/dev/rfcomm0", "serial port or pyserial URL (/dev/ttyUSB0, socket://host:port)"),
    "baud": (115200, "baud rate (8N1, no flow control); > 0"),
    "rate_hz": (20.0, "control and sensing cycles per second; > 0"),
    "command_timeout": (0.5, "s without a wheel command before the wheels are stopped; > 0"),
    "request_timeout": (0.25, "s to wait for each reply; > 0"),
    "retries": (1, "times a timed-out or malformed request is retried; >= 0"),
    "max_wheel_speed": (0.2, "m/s; wheel commands are clamped to +-this; > 0"),
    "ir_full_scale": (4000.0, "raw IR reading that normalises to 1 on ir/proximity; > 0"),
    "speed_factor": (0.0, "firmware speed units per mm/s; 0 = from the firmware version (B)"),
    "wheel_base": (robot.WHEEL_BASE, "m between the wheels (cmd_vel conversion); > 0"),
    "wheel_radius": (robot.WHEEL_RADIUS, "m (wheel angular speeds on /diagnostics); > 0"),
    "ir_frame_prefix": ("ir_", "frame id of IR sensor <name> is <prefix><name>"),
    "reconnect_max_interval": (2.0, "s, the longest wait between reconnection attempts; > 0"),
    "lockstep": (False, "wait for the command answering each reading before the next cycle"),
}


@dataclass(frozen=True)
class Settings:
    """The validated parameters."""

    port: str
    baud: int
    rate_hz: float
    command_timeout: float
    request_timeout: float
    retries: int
    max_wheel_speed: float
    ir_full_scale: float
    speed_factor: float
    wheel_base: float
    wheel_radius: float
    ir_frame_prefix: str
    reconnect_max_interval: float
    lockstep: bool


def validate(values: dict[str, Any]) -> Settings:
    """Check the parameter values; raises :class:`ParameterError` naming the first bad one."""

    def number(name: str, minimum: float = 0.0, inclusive: bool = False) -> float:
        value = values[name]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(f"parameter '{name}' must be a number, got {value!r}")
        value = float(value)
        ok = value >= minimum if inclusive else value > minimum
        if not math.isfinite(value) or not ok:
            bound = f">= {minimum:g}" if inclusive else f"> {minimum:g}"
            raise ParameterError(f"parameter '{name}' must be finite and {bound}, got {value!r}")
        return value

    def integer(name: str, minimum: int) -> int:
        value = values[name]
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise ParameterError(
                f"parameter '{name}' must be an integer >= {minimum}, got {value!r}"
            )
        return value

    def flag(name: str) -> bool:
        value = values[name]
        if not isinstance(value, bool):
            raise ParameterError(f"parameter '{name}' must be true or false, got {value!r}")
        return value

    def string(name: str, empty: bool = False) -> str:
        value = values[name]
        if not isinstance(value, str) or (not empty and not value):
            raise ParameterError(f"parameter '{name}' must be a non-empty string, got {value!r}")
        return value

    return Settings(
        port=string("port"),
        baud=integer("baud", 1),
        rate_hz=number("rate_hz"),
        command_timeout=number("command_timeout"),
        request_timeout=number("request_timeout"),
        retries=integer("retries", 0),
        max_wheel_speed=number("max_wheel_speed"),
        ir_full_scale=number("ir_full_scale"),
        speed_factor=number("speed_factor", 0.0, inclusive=True),
        wheel_base=number("wheel_base"),
        wheel_radius=number("wheel_radius"),
        ir_frame_prefix=string("ir_frame_prefix", empty=True),
        reconnect_max_interval=number("reconnect_max_interval"),
        lockstep=flag("lockstep"),
    )


class KheperaDriver(Node):
    """The driver node: one serial link, the IR and wheel topics, /diagnostics."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("khepera_driver", **kwargs)
        for name, (default, description) in PARAMETERS.items():
            descriptor = ParameterDescriptor(
                description=description,
                read_only=True,
                dynamic_typing=isinstance(default, float),
            )
            self.declare_parameter(name, default, descriptor)
        self.settings = validate({name: self.get_parameter(name).value for name in PARAMETERS})
        s = self.settings

        self.stats = LinkStats()
        self.client = KheperaClient(s.port, s.baud, s.request_timeout, s.retries, self.stats)
        self.firmware: Firmware | None = None
        self.units_per_m_s = 0.0
        self._command = (0.0, 0.0)  # m/s, the latest accepted command
        self._command_time = -math.inf  # time.monotonic() when it arrived
        self._stopped_by_watchdog = True
        self._next_connect = 0.0
        self._backoff = FIRST_BACKOFF
        self._silent_cycles = 0
        self._cycle_times: deque[float] = deque()
        self.counts = {"rejected_commands": 0, "watchdog_stops": 0, "connects": 0, "cycles": 0,
                       "lockstep_timeouts": 0}  # fmt: skip
        # lockstep: time.monotonic() when the reading now awaiting its command was published
        self._awaiting_since: float | None = None
        self._controller_seen = False
        self._last_error = ""
        self._io = threading.Lock()  # one user of the port at a time (cycle, shutdown)
        self._shut_down = False

        sensor_qos = qos_profile_sensor_data
        command_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.proximity_pub = self.create_publisher(Float32MultiArray, "ir/proximity", sensor_qos)
        self.range_pubs = [
            self.create_publisher(Range, f"ir/{name}", sensor_qos) for name in robot.IR_NAMES
        ]
        self.speed_pub = self.create_publisher(Float64MultiArray, "wheel_speed", sensor_qos)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(Float64MultiArray, "wheel_cmd", self._on_wheel_cmd, command_qos)
        self.create_subscription(Twist, "cmd_vel", self._on_cmd_vel, command_qos)

        self._proximity_layout = [
            MultiArrayDimension(label=",".join(robot.IR_NAMES), size=robot.N_IR, stride=robot.N_IR)
        ]
        self._speed_layout = [MultiArrayDimension(label="left,right", size=2, stride=2)]
        self._ranges = [self._range_template(i) for i in range(robot.N_IR)]

        self.timer = self.create_timer(1.0 / s.rate_hz, self._cycle)
        self.diag_timer = self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics)
        self.get_logger().info(
            f"khepera_driver: port {s.port} at {s.baud} baud, {s.rate_hz:g} Hz"
            f"{' in lockstep with the controller' if s.lockstep else ''}, "
            f"command timeout {s.command_timeout:g} s, max wheel speed {s.max_wheel_speed:g} m/s"
        )

    # --- commands ----------------------------------------------------------------------------

    def _accept(self, left: float, right: float, source: str) -> None:
        if not (math.isfinite(left) and math.isfinite(right)):
            self.counts["rejected_commands"] += 1
            self.get_logger().warning(
                f"{source}: refused non-finite wheel command [{left}, {right}]",
                throttle_duration_sec=1.0,
            )
            return
        limit = self.settings.max_wheel_speed
        self._command = (max(-limit, min(limit, left)), max(-limit, min(limit, right)))
        self._command_time = time.monotonic()
        if self._awaiting_since is not None:  # lockstep: the answer to the last reading
            with self._io:
                if not self._shut_down and self.client.is_open:
                    self._awaiting_since = None
                    self._send_command_or_close()

    def _on_wheel_cmd(self, msg: Float64MultiArray) -> None:
        if len(msg.data) != 2:
            self.counts["rejected_commands"] += 1
            self.get_logger().warning(
                f"wheel_cmd: needs [left, right], got {len(msg.data)} values",
                throttle_duration_sec=1.0,
            )
            return
        self._accept(float(msg.data[0]), float(msg.data[1]), "wheel_cmd")

    def _on_cmd_vel(self, msg: Twist) -> None:
        v, w = float(msg.linear.x), float(msg.angular.z)
        half = w * self.settings.wheel_base / 2.0
        self._accept(v - half, v + half, "cmd_vel")

    def wheel_command_units(self) -> tuple[int, int]:
        """The command to send now (firmware units): the latest one, or a stop when it is
        older than ``command_timeout``."""
        if time.monotonic() - self._command_time > self.settings.command_timeout:
            if not self._stopped_by_watchdog:
                self._stopped_by_watchdog = True
                self.counts["watchdog_stops"] += 1
                self.get_logger().info(
                    f"no wheel command for {self.settings.command_timeout:g} s: stopping"
                )
            return (0, 0)
        self._stopped_by_watchdog = False
        left, right = self._command
        f = self.units_per_m_s
        return protocol.speed_to_units(left, f), protocol.speed_to_units(right, f)

    # --- the link ----------------------------------------------------------------------------

    def _connect(self) -> None:
        s = self.settings
        try:
            self.client.open()
            try:
                self.firmware = self.client.firmware()
            except (LinkTimeout, ProtocolError):
                if s.speed_factor <= 0:
                    raise
                self.firmware = None  # the factor is set: the version is not needed
            self.units_per_m_s = protocol.units_per_m_s(self.firmware, s.speed_factor)
        except (LinkError, ProtocolError) as error:
            self.client.close()
            self._link_failed(f"connecting: {error}")
            return
        self._backoff = FIRST_BACKOFF
        self._silent_cycles = 0
        self.counts["connects"] += 1
        version = f"{self.firmware.version}.{self.firmware.revision}" if self.firmware else "?"
        self.get_logger().info(
            f"connected to {s.port}: firmware {version}, "
            f"{self.units_per_m_s / 1000:g} speed units per mm/s"
        )

    def _link_failed(self, why: str) -> None:
        """Close the port and schedule the next attempt, the wait doubling each time."""
        was_open = self.client.is_open
        self.client.close()
        if was_open or why != self._last_error:
            self.get_logger().warning(f"link to {self.settings.port} lost ({why}); retrying")
        self._last_error = why
        self._next_connect = time.monotonic() + self._backoff
        self._backoff = min(self._backoff * 2, self.settings.reconnect_max_interval)

    def _cycle(self) -> None:
        with self._io:
            if not self._shut_down:
                self._cycle_locked()

    def _lockstep_waits(self) -> bool:
        """Lockstep: whether the cycle must wait, for a controller to exist (so that the first
        readings are not answered by the watchdog) or for the answer to the last reading. An
        answer later than ``command_timeout`` is given up on: the wheels get a stop."""
        s = self.settings
        if not self._controller_seen:
            self._controller_seen = (
                self.count_publishers("wheel_cmd") + self.count_publishers("cmd_vel") > 0
            )
            if not self._controller_seen:
                self.get_logger().info(
                    "lockstep: waiting for a publisher on wheel_cmd or cmd_vel",
                    throttle_duration_sec=5.0,
                )
                return True
        if self._awaiting_since is None:
            return False
        if time.monotonic() - self._awaiting_since <= s.command_timeout:
            return True  # the controller has not answered yet
        self._awaiting_since = None
        self.counts["lockstep_timeouts"] += 1
        self.get_logger().warning(
            f"lockstep: no command within {s.command_timeout:g} s of a reading: sending a stop",
            throttle_duration_sec=1.0,
        )
        self._command_time = -math.inf  # the watchdog's stop
        return not self._send_command_or_close()

    def _send_command(self) -> bool:
        """``D`` with the command to send now; whether the robot acknowledged it (raises
        :class:`LinkDown`)."""
        try:
            self.client.set_speeds(*self.wheel_command_units())
        except (LinkTimeout, ProtocolError) as error:
            self._last_error = str(error)
            self.get_logger().warning(f"D: {error}", throttle_duration_sec=1.0)
            return False
        return True

    def _send_command_or_close(self) -> bool:
        """:meth:`_send_command` outside a cycle; a link found down is closed (False then)."""
        try:
            self._send_command()
        except LinkDown as error:
            self._link_failed(str(error))
            return False
        return True

    def _cycle_locked(self) -> None:
        s = self.settings
        if not self.client.is_open:
            self._awaiting_since = None
            if time.monotonic() >= self._next_connect:
                self._connect()
            return
        if s.lockstep and self._lockstep_waits():
            return
        replies = 0
        try:
            try:
                # Both requests before publishing, the speeds first: a controller that reads
                # both topics has the speeds of the motion made by the time the reading comes.
                ir = self.client.read_ir()
                replies += 1
                speeds = self.client.read_speeds()
                replies += 1
                self._publish_speeds(speeds.left, speeds.right)
            except (LinkTimeout, ProtocolError) as error:
                self._last_error = str(error)
                self.get_logger().warning(f"{error}", throttle_duration_sec=1.0)
            if replies:
                self._publish_ir(ir)
            if s.lockstep and replies:
                self._awaiting_since = time.monotonic()  # D goes with the answer
            elif self._send_command():
                replies += 1
        except LinkDown as error:
            self._link_failed(str(error))
            return
        if replies == 0:
            self._silent_cycles += 1
            if self._silent_cycles >= SILENT_CYCLES_BEFORE_RECONNECT:
                self._link_failed(f"no reply in {self._silent_cycles} cycles")
            return
        self._silent_cycles = 0
        self.counts["cycles"] += 1
        now = time.monotonic()
        self._cycle_times.append(now)
        while self._cycle_times and now - self._cycle_times[0] > RATE_WINDOW:
            self._cycle_times.popleft()

    # --- publishing ----------------------------------------------------------------------------

    def _range_template(self, index: int) -> Range:
        msg = Range()
        msg.header.frame_id = f"{self.settings.ir_frame_prefix}{robot.IR_NAMES[index]}"
        msg.radiation_type = Range.INFRARED
        msg.field_of_view = robot.IR_FIELD_OF_VIEW
        msg.min_range = 0.0
        msg.max_range = robot.IR_USEFUL_RANGE
        return msg

    def _publish_ir(self, ir: IrReply) -> None:
        stamp = self.get_clock().now().to_msg()
        scale = self.settings.ir_full_scale
        proximity = Float32MultiArray()
        proximity.layout.dim = self._proximity_layout
        proximity.data = [min(1.0, max(0.0, v / scale)) for v in ir.values]
        self.proximity_pub.publish(proximity)
        for publisher, msg, raw in zip(self.range_pubs, self._ranges, ir.values, strict=True):
            msg.header.stamp = stamp
            msg.range = robot.ir_distance(raw)
            publisher.publish(msg)

    def _publish_speeds(self, left: int, right: int) -> None:
        msg = Float64MultiArray()
        msg.layout.dim = self._speed_layout
        f = self.units_per_m_s
        msg.data = [protocol.units_to_speed(left, f), protocol.units_to_speed(right, f)]
        self.speed_pub.publish(msg)

    def loop_rate(self) -> float:
        """Completed cycles per second over the last :data:`RATE_WINDOW` seconds."""
        times = self._cycle_times
        if len(times) < 2 or time.monotonic() - times[-1] > RATE_WINDOW:
            return 0.0
        return (len(times) - 1) / (times[-1] - times[0])

    def _publish_diagnostics(self) -> None:
        s, st = self.settings, self.stats
        connected = self.client.is_open
        rate = self.loop_rate()
        status = DiagnosticStatus(name="khepera_driver: serial link", hardware_id=s.port)
        if not connected:
            status.level, status.message = DiagnosticStatus.ERROR, "disconnected"
        elif rate < 0.8 * s.rate_hz:
            status.level = DiagnosticStatus.WARN
            status.message = f"connected, loop at {rate:.1f} Hz of {s.rate_hz:g}"
        else:
            status.level, status.message = DiagnosticStatus.OK, "connected"

        def ms(value: float) -> str:
            return "nan" if math.isnan(value) else f"{value * 1000:.2f}"

        values = {
            "connected": str(connected).lower(),
            "port": s.port,
            "firmware": f"{self.firmware.version}.{self.firmware.revision}"
            if self.firmware
            else "unknown",
            "speed units per mm/s": f"{self.units_per_m_s / 1000:g}",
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
            "connects": str(self.counts["connects"]),
            "cycles": str(self.counts["cycles"]),
            "rejected commands": str(self.counts["rejected_commands"]),
            "watchdog stops": str(self.counts["watchdog_stops"]),
            "lockstep": str(s.lockstep).lower(),
            "lockstep timeouts": str(self.counts["lockstep_timeouts"]),
            "last error": self._last_error,
        }
        left, right = self._command
        values["command wheel speeds (rad/s)"] = (
            f"{left / s.wheel_radius:.3f},{right / s.wheel_radius:.3f}"
        )
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(array)

    # --- shutdown ----------------------------------------------------------------------------

    def shutdown(self) -> None:
        """Stop the timers, then the wheels (``D,0,0``), then close the port."""
        self.timer.cancel()
        self.diag_timer.cancel()
        with self._io:
            self._shut_down = True
            if self.client.is_open:
                if self.client.stop():
                    self.get_logger().info("wheels stopped; closing the port")
                else:
                    self.get_logger().warning("could not confirm the stop before closing the port")
            self.client.close()


def main(args: list[str] | None = None) -> int:
    """Run the node until SIGINT or SIGTERM; stop the wheels and close the port; exit 0."""
    stop = threading.Event()

    def on_signal(signum: int, _frame: object) -> None:
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = KheperaDriver()
    except (ParameterError, ParameterException) as error:
        print(f"khepera_driver: {error}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.05)
    except ExternalShutdownException:
        pass
    finally:
        node.shutdown()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
