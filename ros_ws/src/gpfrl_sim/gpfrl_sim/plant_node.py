"""What the plant nodes share: a command topic in, a state topic out, lockstep or real time.

* Lockstep (``lockstep: true``): every command received advances the plant exactly one step
  and publishes one state (for learning over topics as fast as the controller goes).
* Real time (default): a wall timer at ``rate`` Hz advances the plant by as many steps as
  ``real_time_factor`` x the wall time elapsed calls for, holding the last command, and
  publishes the state once per tick.

The state topics are reliable and transient-local (depth 10): a controller that subscribes after
the node started still receives the initial state and can send the first command. In lockstep
(:attr:`PlantNode.state_qos`) their history is deeper (``LOCKSTEP_STATE_DEPTH``), so that a
recorder that falls behind on a loaded machine loses no state (a reliable writer drops what
falls out of its history, and the DC motor's figures in ``make demo`` are replayed from the
recorded states); there only the initial state is published before the first command, so a
late subscriber gets no burst of old states. A command
that is NaN or infinite is refused with a warning and never integrated (in lockstep it does
not step the plant either).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64

from gpfrl_ros import declare, param

STATE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip
LOCKSTEP_STATE_DEPTH = 1000
LOCKSTEP_STATE_QOS = QoSProfile(depth=LOCKSTEP_STATE_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)  # fmt: skip
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


@dataclass(frozen=True)
class PlantSettings:
    """The parameters every plant node has; each plant's settings extend them."""

    lockstep: bool = param(False, "one plant step per command received (else real time, at "
                           "real_time_factor)")  # fmt: skip
    real_time_factor: float = param(1.0, "simulated seconds per wall second in real-time mode",
                                    above=0.0)  # fmt: skip
    rate: float = param(50.0, "state messages per wall second in real-time mode", above=0.0)
    publish_clock: bool = param(False, "publish the plant's time on /clock")


class PlantNode(Node):
    """Base of the plant nodes: subclasses pass their settings class, set ``period`` and
    ``command_max`` and implement ``plant_step`` and ``publish_state``."""

    command_topic = ""
    command_unit = ""
    period = 0.0  # simulated seconds per plant step
    command_max = math.inf  # commands are clamped to [-command_max, command_max]
    #: Lockstep: the initial state (which starts the run) is published once each of
    #: ``start_publishers`` has ``start_subscribers`` subscribers (the learner, a recorder that
    #: must not miss the first states); 0: at once. Set by a subclass (from its settings).
    start_publishers: tuple = ()
    start_subscribers = 0

    def __init__(self, name: str, settings: type[PlantSettings]) -> None:
        super().__init__(name)
        self.settings = declare(self, settings)
        self.lockstep = self.settings.lockstep
        self.rtf = self.settings.real_time_factor
        self.rate = self.settings.rate
        self.publish_clock = self.settings.publish_clock
        self.clock_pub = self.create_publisher(Clock, "/clock", 10) if self.publish_clock else None
        self.command = 0.0
        self.steps = 0
        self.refused = 0
        self._owed = 0.0  # real-time mode: fractional steps due
        self._last_tick = 0.0

    def start(self) -> None:
        """Subscribe, publish the initial state and (real time) start the timer."""
        self.create_subscription(Float64, self.command_topic, self._on_command, COMMAND_QOS)
        if self.lockstep and self.start_subscribers > 0 and self.start_publishers:
            self._waiting = self.create_timer(0.05, self._start_when_subscribed)
        else:
            self.publish_state()
        if not self.lockstep:
            self._last_tick = time.monotonic()
            self.create_timer(1.0 / self.rate, self._on_tick)
        mode = "lockstep" if self.lockstep else f"{self.rtf:g} x real time at {self.rate:g} Hz"
        self.get_logger().info(f"{mode}, step {self.period:g} s, commands on "
                               f"{self.command_topic} ({self.command_unit})")  # fmt: skip

    def _start_when_subscribed(self) -> None:
        n = self.start_subscribers
        if all(self.count_subscribers(p.topic_name) >= n for p in self.start_publishers):
            self._waiting.cancel()
            self.publish_state()

    @property
    def state_qos(self) -> QoSProfile:
        """The state topics' QoS for the node's mode (see the module)."""
        return LOCKSTEP_STATE_QOS if self.lockstep else STATE_QOS

    @property
    def sim_time(self) -> float:
        return self.steps * self.period

    def stamp(self) -> object:
        return Time(nanoseconds=round(self.sim_time * 1e9)).to_msg()

    def _on_command(self, msg: Float64) -> None:
        value = msg.data
        if not math.isfinite(value):
            self.refused += 1
            self.get_logger().warning(f"refused a non-finite command on {self.command_topic}: "
                                      f"{value} ({self.refused} refused so far)",
                                      throttle_duration_sec=1.0)  # fmt: skip
            return
        self.command = min(max(value, -self.command_max), self.command_max)
        if self.lockstep:
            self.advance(1)

    def _on_tick(self) -> None:
        now = time.monotonic()
        self._owed += (now - self._last_tick) * self.rtf / self.period
        self._last_tick = now
        n = int(self._owed)
        if n > 0:
            self._owed -= n
            self.advance(n)

    def advance(self, n: int) -> None:
        """``n`` plant steps under the held command, then one state message."""
        self.plant_step(self.command, n)
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=self.stamp()))

    # --- for the subclasses ---------------------------------------------------------------

    def plant_step(self, command: float, n: int) -> None:
        raise NotImplementedError

    def publish_state(self) -> None:
        raise NotImplementedError
