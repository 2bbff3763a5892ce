"""The driver's cycle without ROS: request scheduling, watchdog, lock-step, reconnection.

:class:`DriverCycle` owns one :class:`Link` (in the node a :class:`~khepera_driver.client.
KheperaClient`) and a clock (``time.monotonic`` in the node); both can be replaced by fakes,
so the rules below are tested without a port or ROS. The node calls :meth:`~DriverCycle.step`
at ``rate_hz``, hands it the wheel commands (:meth:`~DriverCycle.accept`), and publishes
what it reports through :class:`CycleEvents`.

One step, with the link open: read the IR readings (``N``), the wheel speeds (``E``) and, with
``odometry``, the wheel positions (``R``, encoder pulses), report the speeds (m/s), the
positions, then the readings, each with the time its request was sent (the link's
``sent_at``: a reply is only ever the answer to the request just sent, see
:class:`~khepera_driver.client.KheperaClient`), then send the wheel command (``D``). The command is
the latest accepted one (both wheels scaled by one factor so that neither exceeds
``max_wheel_speed``, :func:`khepera3.robot.limit_wheels`), or a stop when it is older
than ``command_timeout`` (the watchdog). Three steps in a row without any reply close the link;
a closed link is reopened after a back-off that starts at :data:`FIRST_BACKOFF` and doubles up
to ``reconnect_max_interval`` (back to the start after a successful connection).

Never blind: a link given up on while its port is still open gets ``D,0,0`` written first
(without waiting for a reply), a reopened link's first command is ``D,0,0``, and :meth:`close`
(every stop signal of the node) stops the wheels; so the robot never keeps a speed the cycle
no longer supervises.

Pipelined (``max_in_flight`` > 1, free-running only): the node calls :meth:`~DriverCycle.step`
far more often than ``rate_hz`` (every :data:`POLL_PERIOD`); each step collects the replies
that have come (a reading or a wheel speed is reported as soon as its reply is read, with its
request's time) and, every ``1 / rate_hz`` s, writes the cycle's requests without waiting:
``D`` (unless a command went out since the last cycle: in this mode
:meth:`~DriverCycle.accept` sends each command at once), ``N``, and ``E`` (then ``R``, with
``odometry``) every ``speeds_every`` cycles, in that order of priority while fewer than
``max_in_flight`` are on their way (a request that finds no room is skipped, counted in
``pipeline_full``). A reply missing for ``request_timeout``, or one that does not parse, gives
up every request in flight;
three such failures in a row, without a reply between them, close the link.

Lock-step (``lockstep``): no step before the controller exists; after the readings no ``D``,
the step waits for the command answering them: :meth:`~DriverCycle.accept` sends it at once
and the next step reads again. A command says which reading it answers by that reading's
stamp (what :meth:`CycleEvents.publish_ir` returned); one answering an earlier reading is
stale: it is refused (counted in ``stale_commands``), never taken as the answer to a later
reading. A command without a stamp answers whichever reading is awaiting one. An answer later
than ``command_timeout`` is given up on: the wheels get a stop (counted in
``lockstep_timeouts``) and the cycle goes on. :meth:`close` sends ``D,0,0`` and closes the link.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Protocol

from khepera3 import protocol
from khepera3.protocol import Firmware, IrReply, Reply, ReplyError, WheelPositions, WheelSpeeds
from khepera3.robot import limit_wheels, speed_to_units, units_per_m_s, units_to_speed
from khepera_driver.client import InFlight, LinkDown, LinkError, LinkTimeout

#: Cycles in a row without any reply before the link is closed and reopened.
SILENT_CYCLES_BEFORE_RECONNECT = 3
POLL_PERIOD = 0.005  # s between pipelined steps: a reply waits at most this long to be read
FIRST_BACKOFF = 0.1  # s before the first reconnection attempt; doubles up to the maximum
RATE_WINDOW = 2.0  # s over which the loop rate is measured
WARNING_EVERY = 1.0  # s: a repeated warning (same kind) is logged at most this often
WAITING_EVERY = 5.0  # s: the same for "lockstep: waiting for a controller"
CANNOT_CONNECT_EVERY = 10.0  # s: the same for a port that cannot be opened or does not answer
#: What usually keeps a Khepera III's Bluetooth serial port from opening or answering.
USUAL_CAUSES = ("the port not bound (sudo rfcomm bind /dev/rfcomm0 <robot address>), this user "
                "not in the dialout group, the robot off, asleep or out of range")  # fmt: skip


class Link(Protocol):
    """What the cycle needs of the serial link (:class:`~khepera_driver.client.KheperaClient`).

    The requests raise :class:`~khepera_driver.client.LinkTimeout`, a
    :class:`~khepera3.protocol.ReplyError` or :class:`~khepera_driver.client.LinkDown`.
    """

    #: When the request of the last reply was sent (the cycle's clock).
    sent_at: float

    @property
    def is_open(self) -> bool: ...
    def open(self) -> None: ...
    def close(self) -> None: ...
    def firmware(self) -> Firmware: ...
    def read_ir(self) -> IrReply: ...
    def read_speeds(self) -> WheelSpeeds: ...
    def read_positions(self) -> WheelPositions: ...
    def set_speeds(self, left: int, right: int) -> None: ...
    def stop(self) -> bool: ...
    def send_stop(self) -> bool: ...

    # pipelining (max_in_flight > 1)
    @property
    def in_flight(self) -> int: ...
    def submit(self, command: bytes, expect: str) -> InFlight: ...
    def collect(self, wait: float = 0.0) -> tuple[InFlight, Reply] | None: ...


class CycleSettings(Protocol):
    """The parameters the cycle uses (the node's settings have them all)."""

    @property
    def port(self) -> str: ...
    @property
    def command_timeout(self) -> float: ...
    @property
    def max_wheel_speed(self) -> float: ...
    @property
    def speed_factor(self) -> float: ...
    @property
    def reconnect_max_interval(self) -> float: ...
    @property
    def lockstep(self) -> bool: ...
    @property
    def rate_hz(self) -> float: ...
    @property
    def max_in_flight(self) -> int: ...
    @property
    def speeds_every(self) -> int: ...
    @property
    def odometry(self) -> bool: ...


class CycleEvents(Protocol):
    """What the cycle reports (the node publishes and logs it)."""

    def publish_speeds(self, left: float, right: float, sent_at: float) -> None:
        """The wheel speeds the robot reports, m/s, and when their request was sent (the
        cycle's clock)."""

    def reading_received(self, ir: IrReply, sent_at: float) -> None:
        """An IR reply has come, before anything of its cycle is reported (stop-and-wait: the
        speeds and positions, then the reading; pipelined: the reading at once); the node takes
        its time stamp from it when it stamps by the robot's clock."""

    def publish_positions(self, left: int, right: int, sent_at: float) -> None:
        """The wheel positions the robot reports (encoder pulses), and when their request was
        sent (the cycle's clock); only with ``odometry``."""

    def publish_ir(self, ir: IrReply, sent_at: float) -> int:
        """The raw IR readings and when their request was sent (the cycle's clock); returns
        the reading's stamp (ns), which a command answering it carries."""

    def controller_present(self) -> bool:
        """Lock-step: whether a controller exists (a wheel command publisher, and a
        subscription that will get the readings)."""

    def log_info(self, message: str) -> None: ...
    def log_warning(self, message: str) -> None: ...


class DriverCycle:
    """One Khepera III link's cycle. Thread-safe: one user of the link at a time."""

    def __init__(
        self,
        link: Link,
        settings: CycleSettings,
        events: CycleEvents,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.link = link
        self.settings = settings
        self.events = events
        self.clock = clock
        self.firmware: Firmware | None = None
        self.units_per_m_s = 0.0  # firmware speed units per m/s, known once connected
        self.command = (0.0, 0.0)  # m/s, the latest accepted command
        self.backoff = FIRST_BACKOFF  # s, the wait after the next link failure
        self.last_error = ""
        self.counts = {"rejected_commands": 0, "watchdog_stops": 0, "connects": 0, "cycles": 0,
                       "lockstep_timeouts": 0, "stale_commands": 0,
                       "pipeline_full": 0}  # fmt: skip
        #: requests pipelined (free-running with max_in_flight > 1), else stop-and-wait
        self.pipelined = settings.max_in_flight > 1 and not settings.lockstep
        self._command_time = -math.inf  # clock() when the command arrived
        self._stopped_by_watchdog = True
        self._next_connect = -math.inf
        self._silent_cycles = 0
        self._attempts = 0  # connection attempts since the last success
        self._cycle_times: deque[float] = deque()
        # lock-step: clock() when the reading now awaiting its command was reported, its stamp
        self._awaiting_since: float | None = None
        self._awaited_stamp: int | None = None
        self._controller_seen = False
        self._warned: dict[str, float] = {}
        self._io = threading.Lock()  # one user of the link at a time (step, accept, close)
        self._closed = False
        # pipelined: clock() when the next cycle's requests are due, cycles since connecting,
        # whether a D went out since the last cycle, failures in a row without a reply
        self._next_cycle = -math.inf
        self._cycle_index = 0
        self._command_sent = False
        self._failures = 0

    # --- logging ---------------------------------------------------------------------------------

    def _warn(
        self, kind: str, message: str, every: float = WARNING_EVERY, info: bool = False
    ) -> None:
        """Log ``message`` (a warning, or ``info``) unless one of the same ``kind`` was logged
        within ``every`` s."""
        now = self.clock()
        if now - self._warned.get(kind, -math.inf) >= every:
            self._warned[kind] = now
            (self.events.log_info if info else self.events.log_warning)(message)

    # --- commands --------------------------------------------------------------------------------

    def reject(self, source: str, why: str) -> None:
        """Count and report a wheel command that cannot be used."""
        self.counts["rejected_commands"] += 1
        self._warn(f"reject {source}", f"{source}: {why}")

    def accept(self, left: float, right: float, source: str, answers: int | None = None) -> None:
        """A wheel command (m/s) from ``source``: limited, it is the one to send from now on;
        in lock-step it answers the reading awaiting one and is sent at once. ``answers``: the
        stamp of the reading it answers (None: unstamped); in lock-step a command answering
        any other reading than the one awaiting an answer is stale, and refused."""
        if not (math.isfinite(left) and math.isfinite(right)):
            self.reject(source, f"refused non-finite wheel command [{left}, {right}]")
            return
        if self.settings.lockstep and answers is not None and answers != self._awaited_stamp:
            self.counts["stale_commands"] += 1
            self._warn(f"stale {source}", f"{source}: refused a command answering an earlier "
                       "reading (lockstep)")  # fmt: skip
            return
        self.command = limit_wheels(left, right, self.settings.max_wheel_speed)
        self._command_time = self.clock()
        if self.pipelined:
            with self._io:
                if not self._closed and self.link.is_open:
                    self._submit_command()
        elif self._awaiting_since is not None:
            with self._io:
                if not self._closed and self.link.is_open:
                    self._awaiting_since = self._awaited_stamp = None
                    self._send_command_or_close()

    def wheel_command_units(self) -> tuple[int, int]:
        """The command to send now (firmware units): the latest one, or a stop when it is
        older than ``command_timeout``."""
        timeout = self.settings.command_timeout
        if self.clock() - self._command_time > timeout:
            if not self._stopped_by_watchdog:
                self._stopped_by_watchdog = True
                self.counts["watchdog_stops"] += 1
                self.events.log_info(f"no wheel command for {timeout:g} s: stopping")
            return (0, 0)
        self._stopped_by_watchdog = False
        left, right = self.command
        f = self.units_per_m_s
        return speed_to_units(left, f), speed_to_units(right, f)

    # --- the link --------------------------------------------------------------------------------

    def _connect(self) -> None:
        """Open the link; its first command is a stop (whatever the robot did before, it
        stands still until the cycle sends a command of its own), then ``B``. A port that
        cannot be opened, or opens but does not answer, is said every
        :data:`CANNOT_CONNECT_EVERY` s with the attempts so far and the usual causes."""
        s = self.settings
        self._attempts += 1
        try:
            self.link.open()
        except LinkError as error:
            self._cannot_connect("open", f"cannot open {s.port} ({error})")
            return
        try:
            self.link.stop()
            try:
                self.firmware = self.link.firmware()
            except (LinkTimeout, ReplyError):
                if s.speed_factor <= 0:
                    raise
                self.firmware = None  # the factor is set: the version is not needed
            version = self.firmware.version if self.firmware else None
            self.units_per_m_s = units_per_m_s(version, s.speed_factor)
        except (LinkError, ReplyError) as error:
            self._cannot_connect("answer", f"{s.port} opened but the robot does not answer "
                                 f"({error})")  # fmt: skip
            return
        self.backoff = FIRST_BACKOFF
        self._silent_cycles = self._failures = self._cycle_index = 0
        self._next_cycle = self.clock()
        self._attempts = 0
        self.counts["connects"] += 1
        fw = f"{self.firmware.version}.{self.firmware.revision}" if self.firmware else "?"
        self.events.log_info(
            f"connected to {s.port}: firmware {fw}, "
            f"{self.units_per_m_s / 1000:g} speed units per mm/s"
        )

    def _cannot_connect(self, kind: str, why: str) -> None:
        self._link_failed(f"connecting: {why}", quiet=True)
        wait = self._next_connect - self.clock()
        self._warn(f"connect: {kind}", f"{why}; attempt {self._attempts}, the next in "
                   f"{wait:.1f} s. Usual causes: {USUAL_CAUSES}",
                   CANNOT_CONNECT_EVERY)  # fmt: skip

    def _link_failed(self, why: str, quiet: bool = False) -> None:
        """Give up on the link: a stop written first if the port is still open (without
        waiting for a reply it may never give), then closed; the next attempt scheduled, the
        wait doubling each time. ``quiet``: the caller says why."""
        was_open = self.link.is_open
        if was_open:
            self.link.send_stop()
        self.link.close()
        if not quiet:
            self.events.log_warning(f"link to {self.settings.port} lost ({why}); retrying")
        self.last_error = why
        self._next_connect = self.clock() + self.backoff
        self.backoff = min(self.backoff * 2, self.settings.reconnect_max_interval)

    # --- the cycle -------------------------------------------------------------------------------

    def step(self) -> None:
        """One cycle (the node's timer calls it at ``rate_hz``)."""
        with self._io:
            if not self._closed:
                self._step_locked()

    def _lockstep_waits(self) -> bool:
        """Lock-step: whether the cycle must wait, for a controller to exist (so that the first
        readings are not answered by the watchdog) or for the answer to the last reading. An
        answer later than ``command_timeout`` is given up on: the wheels get a stop."""
        timeout = self.settings.command_timeout
        if not self._controller_seen:
            self._controller_seen = self.events.controller_present()
            if not self._controller_seen:
                self._warn("waiting", "lockstep: waiting for a publisher on wheel_cmd or "
                           "cmd_vel and a subscriber on ir/proximity", WAITING_EVERY,
                           info=True)  # fmt: skip
                return True
        if self._awaiting_since is None:
            return False
        if self.clock() - self._awaiting_since <= timeout:
            return True  # the controller has not answered yet
        self._awaiting_since = self._awaited_stamp = None
        self.counts["lockstep_timeouts"] += 1
        self._warn("lockstep", f"lockstep: no command within {timeout:g} s of a reading: "
                   "sending a stop")  # fmt: skip
        self._command_time = -math.inf  # the watchdog's stop
        return not self._send_command_or_close()

    def _send_command(self) -> bool:
        """``D`` with the command to send now; whether the robot acknowledged it (raises
        :class:`LinkDown`)."""
        try:
            self.link.set_speeds(*self.wheel_command_units())
        except (LinkTimeout, ReplyError) as error:
            self.last_error = str(error)
            self._warn("D", f"D: {error}")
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

    def _step_locked(self) -> None:
        s = self.settings
        if not self.link.is_open:
            self._awaiting_since = self._awaited_stamp = None
            if self.clock() >= self._next_connect:
                self._connect()
            return
        if self.pipelined:
            self._pipelined_step()
            return
        if s.lockstep and self._lockstep_waits():
            return
        replies = 0
        try:
            try:
                # Every request before the reading is reported, the speeds (and positions) first:
                # a controller that reads those topics has the motion made by the time the
                # reading comes.
                ir = self.link.read_ir()
                ir_sent = self.link.sent_at
                replies += 1
                self.events.reading_received(ir, ir_sent)
                speeds = self.link.read_speeds()
                replies += 1
                f = self.units_per_m_s
                self.events.publish_speeds(units_to_speed(speeds.left, f),
                                           units_to_speed(speeds.right, f),
                                           self.link.sent_at)  # fmt: skip
                if s.odometry:
                    positions = self.link.read_positions()
                    replies += 1
                    self.events.publish_positions(positions.left, positions.right,
                                                  self.link.sent_at)  # fmt: skip
            except (LinkTimeout, ReplyError) as error:
                self.last_error = str(error)
                self._warn("request", f"{error}")
            stamp = self.events.publish_ir(ir, ir_sent) if replies else None
            if s.lockstep and replies:
                self._awaiting_since = self.clock()  # D goes with the answer
                self._awaited_stamp = stamp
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
        self._count_cycle()

    def _count_cycle(self) -> None:
        """A cycle done (a reading reported), for the count and the loop rate."""
        self.counts["cycles"] += 1
        now = self.clock()
        self._cycle_times.append(now)
        while self._cycle_times and now - self._cycle_times[0] > RATE_WINDOW:
            self._cycle_times.popleft()

    # --- the pipelined cycle ---------------------------------------------------------------------

    def _submit(self, command: bytes, expect: str) -> bool:
        """Write a request if fewer than ``max_in_flight`` are on their way (else it is
        skipped, counted in ``pipeline_full``): whether it was written. Raises
        :class:`LinkDown`, and :class:`LinkTimeout` when the line does not go quiet."""
        if self.link.in_flight >= self.settings.max_in_flight:
            self.counts["pipeline_full"] += 1
            return False
        self.link.submit(command, expect)
        return True

    def _submit_command(self) -> None:
        """Pipelined: ``D`` with the command to send now, not waited for; a link found down is
        closed."""
        try:
            if self._submit(protocol.encode_set_speed(*self.wheel_command_units()), "d"):
                self._command_sent = True
        except LinkTimeout as error:
            self._pipeline_failed(error)
        except LinkDown as error:
            self._link_failed(str(error))

    def _pipeline_failed(self, error: LinkTimeout | ReplyError) -> None:
        """A reply missing or malformed: the requests in flight were given up; three such
        failures in a row without a reply close the link."""
        self.last_error = str(error)
        self._warn("request", f"{error}")
        self._failures += 1
        if self._failures >= SILENT_CYCLES_BEFORE_RECONNECT:
            self._link_failed(f"{self._failures} failed requests in a row, no reply between")

    def _collect(self) -> None:
        """Report every reply that has come, in the order of the requests."""
        f = self.units_per_m_s
        while self.link.is_open:
            try:
                got = self.link.collect()
            except (LinkTimeout, ReplyError) as error:
                self._pipeline_failed(error)
                return
            if got is None:
                return
            request, reply = got
            self._failures = 0
            if isinstance(reply, IrReply):
                self.events.reading_received(reply, request.sent_at)
                self.events.publish_ir(reply, request.sent_at)
                self._count_cycle()
            elif isinstance(reply, WheelSpeeds):
                self.events.publish_speeds(units_to_speed(reply.left, f),
                                           units_to_speed(reply.right, f),
                                           request.sent_at)  # fmt: skip
            elif isinstance(reply, WheelPositions):
                self.events.publish_positions(reply.left, reply.right, request.sent_at)

    def _pipelined_step(self) -> None:
        """Collect the replies that came; when a cycle is due, write its requests."""
        s = self.settings
        try:
            self._collect()
            now = self.clock()
            if not self.link.is_open or now < self._next_cycle:
                return
            period = 1.0 / s.rate_hz
            # on schedule; a cycle late by more than a period starts the schedule afresh
            late = now - self._next_cycle > period
            self._next_cycle = (now if late else self._next_cycle) + period
            if not self._command_sent:
                self._submit_command()
                if not self.link.is_open:
                    return
            self._command_sent = False
            self._submit(protocol.encode_read_ir(), "n")
            if self._cycle_index % s.speeds_every == 0:
                self._submit(protocol.encode_read_speed(), "e")
                if s.odometry:
                    self._submit(protocol.encode_read_position(), "r")
            self._cycle_index += 1
            # a drain of the line (after a failure) held the writes up past the next cycle's
            # time: the schedule starts afresh, rather than two cycles back to back
            self._next_cycle = max(self._next_cycle, self.clock() + period / 2)
        except LinkTimeout as error:  # the line did not go quiet after a failure
            self._pipeline_failed(error)
        except LinkDown as error:
            self._link_failed(str(error))

    def loop_rate(self) -> float:
        """Completed cycles per second over the last :data:`RATE_WINDOW` seconds."""
        times = self._cycle_times
        if len(times) < 2 or self.clock() - times[-1] > RATE_WINDOW:
            return 0.0
        return (len(times) - 1) / (times[-1] - times[0])

    # --- the end ---------------------------------------------------------------------------------

    def close(self) -> None:
        """Stop the wheels (``D,0,0``), then close the link; no step runs after this."""
        with self._io:
            self._closed = True
            if self.link.is_open:
                if self.link.stop():
                    self.events.log_info("wheels stopped; closing the port")
                else:
                    self.events.log_warning("could not confirm the stop before closing the port")
            self.link.close()
