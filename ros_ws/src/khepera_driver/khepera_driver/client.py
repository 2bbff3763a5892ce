"""A client of the Khepera III serial protocol over pyserial (no ROS).

It opens any pyserial port or URL (``/dev/rfcomm0``, ``/dev/ttyUSB0``, ``socket://host:port``,
a pseudo-terminal) at 115200 8N1. :meth:`KheperaClient.request` sends one command and waits
for its reply at most ``timeout`` seconds. Before each attempt it discards whatever the robot
sent unasked (junk); a malformed reply or a timeout is retried ``retries`` times, then raised.
A reply is only ever taken as the answer to its own request: after an attempt that failed (no
reply in time, or one that does not parse), the next request first drains the line until it
is quiet for ``timeout`` seconds (so a late reply is read and dropped, never paired with a
later request); a line that never goes quiet is a :class:`LinkTimeout`.
:attr:`KheperaClient.sent_at` is when the request of the last reply was written
(``time.monotonic()``), for stamping.

Pipelining (a Bluetooth link is a delay line: several requests can be on their way at once):
:meth:`KheperaClient.submit` writes a command without waiting, :meth:`KheperaClient.collect`
returns the replies in the order of their requests (the robot answers one line after the
other and a serial link does not reorder). When the oldest request in flight has no reply
within ``timeout``, or a line is not its reply, every request in flight is given up (their
replies are drained before the next command). :meth:`~KheperaClient.request` queues behind
requests in flight: their replies are read and dropped.

Every method raises :class:`LinkTimeout`, :class:`LinkDown` or a
:class:`~khepera3.protocol.ReplyError` and nothing else. Lines are cut by the project's one
framer (:class:`khepera3.framing.LineFramer`). :class:`LinkStats` counts round-trip times and
errors. The protocol and the pipelining: ``docs/khepera3.md``.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any, TypeVar

import serial

from khepera3 import protocol
from khepera3.framing import LINE_ENDINGS, LineFramer
from khepera3.protocol import (
    Ack,
    Firmware,
    IrReply,
    Reply,
    ReplyError,
    WheelPositions,
    WheelSpeeds,
)

R = TypeVar("R", bound=Reply)

#: The longest drain after a failed attempt, in request timeouts: a line busy for longer
#: (a robot streaming junk) fails the request instead.
DRAIN_LIMIT = 8


class LinkError(Exception):
    """The serial link failed: no reply in time, or the port is gone."""


class LinkTimeout(LinkError):
    """No complete reply line within the request's timeout (silence or a partial line)."""


class LinkDown(LinkError):
    """The port cannot be opened, or it failed (vanished, closed) while in use."""


@dataclass
class LinkStats:
    """Round-trip times (s) of the last ``window`` successful requests, and error counts."""

    window: int = 200
    requests: int = 0
    replies: int = 0
    timeouts: int = 0
    protocol_errors: int = 0
    retries: int = 0
    link_downs: int = 0
    junk_bytes: int = 0
    late_lines: int = 0  # lines drained after a failed attempt (late replies, mostly)
    given_up: int = 0  # pipelined requests given up on with the oldest one's failure
    dropped_replies: int = 0  # replies to pipelined requests read by request() and dropped
    rtts: deque[float] = field(default_factory=deque, repr=False)

    def add_rtt(self, rtt: float) -> None:
        self.rtts.append(rtt)
        while len(self.rtts) > self.window:
            self.rtts.popleft()

    @property
    def last_rtt(self) -> float:
        return self.rtts[-1] if self.rtts else float("nan")

    @property
    def mean_rtt(self) -> float:
        return sum(self.rtts) / len(self.rtts) if self.rtts else float("nan")

    @property
    def max_rtt(self) -> float:
        return max(self.rtts) if self.rtts else float("nan")


@dataclass(frozen=True)
class InFlight:
    """A request on its way: its command line, the letter of its reply, when it was written
    (``time.monotonic()``)."""

    command: bytes
    expect: str
    sent_at: float


class KheperaCommands:
    """The robot's commands as typed calls over :meth:`request`: the serial client's, or any
    other link's to something that answers the protocol (the simulator in the same process)."""

    #: When the request of the last reply :meth:`request` returned was sent (the link's clock).
    sent_at: float = math.nan

    @property
    def is_open(self) -> bool:
        raise NotImplementedError

    def request(self, command: bytes, expect: str) -> Reply:
        """Send ``command``, return its parsed reply (letter ``expect``)."""
        raise NotImplementedError

    def write(self, command: bytes) -> None:
        """Send ``command`` without waiting for a reply (raises :class:`LinkError`)."""
        raise NotImplementedError

    def _typed(self, command: bytes, expect: str, kind: type[R]) -> R:
        reply = self.request(command, expect)
        assert isinstance(reply, kind)  # parse_reply maps the letter to its type
        return reply

    # --- the commands ----------------------------------------------------------------------

    def read_ir(self) -> IrReply:
        """``N``: the 11 proximity readings (raw) and the time stamp."""
        return self._typed(protocol.encode_read_ir(), "n", IrReply)

    def read_ambient(self) -> IrReply:
        """``O``: the 11 ambient light readings and the time stamp."""
        return self._typed(protocol.encode_read_ambient(), "o", IrReply)

    def read_speeds(self) -> WheelSpeeds:
        """``E``: the wheel speeds (firmware units)."""
        return self._typed(protocol.encode_read_speed(), "e", WheelSpeeds)

    def read_positions(self) -> WheelPositions:
        """``R``: the wheel positions (encoder pulses)."""
        return self._typed(protocol.encode_read_position(), "r", WheelPositions)

    def set_speeds(self, left: int, right: int) -> None:
        """``D,left,right`` (firmware units)."""
        self._typed(protocol.encode_set_speed(left, right), "d", Ack)

    def firmware(self) -> Firmware:
        """``B``: the firmware version and revision."""
        return self._typed(protocol.encode_firmware(), "b", Firmware)

    def braitenberg(self, mode: int) -> None:
        """``A,mode``: 0 Braitenberg on IR, 1 on ultrasound, 2 stop."""
        self._typed(protocol.encode_braitenberg(mode), "a", Ack)

    def stop(self) -> bool:
        """Best effort ``D,0,0``: True when the robot acknowledged it (never raises)."""
        if not self.is_open:
            return False
        try:
            self.set_speeds(0, 0)
        except (LinkError, ReplyError):
            return False
        return True

    def send_stop(self) -> bool:
        """``D,0,0`` written without waiting for its reply, for a link about to be given up on
        (whose replies cannot be trusted): True when it was written (never raises)."""
        if not self.is_open:
            return False
        try:
            self.write(protocol.encode_set_speed(0, 0))
        except LinkError:
            return False
        return True


class KheperaClient(KheperaCommands):
    """One Khepera III over a pyserial port or URL. Not thread-safe: one caller at a time."""

    def __init__(
        self,
        port: str,
        baud: int = 115200,
        timeout: float = 0.25,
        retries: int = 1,
        stats: LinkStats | None = None,
    ) -> None:
        if timeout <= 0:
            raise ValueError(f"timeout must be > 0 s, got {timeout}")
        if retries < 0:
            raise ValueError(f"retries must be >= 0, got {retries}")
        self.port = port
        self.baud = baud
        self.timeout = timeout
        self.retries = retries
        self.stats = stats if stats is not None else LinkStats()
        self._serial: Any = None
        self._framer = LineFramer()
        self._unsettled = False  # an attempt failed: drain the line before the next one
        self._in_flight: deque[InFlight] = deque()  # submitted, reply not yet collected

    # --- the port ------------------------------------------------------------------------

    @property
    def is_open(self) -> bool:
        return self._serial is not None

    def open(self) -> None:
        """Open the port (8N1, no flow control); raises :class:`LinkDown` when it cannot."""
        self.close()
        try:
            self._serial = serial.serial_for_url(
                self.port,
                baudrate=self.baud,
                bytesize=serial.EIGHTBITS,
                parity=serial.PARITY_NONE,
                stopbits=serial.STOPBITS_ONE,
                timeout=self.timeout,
                write_timeout=self.timeout,
                xonxoff=False,
                rtscts=False,
            )
        except (serial.SerialException, OSError, ValueError) as error:
            self._serial = None
            raise LinkDown(f"cannot open {self.port}: {error}") from error
        self._framer.clear()
        self._unsettled = False
        self._in_flight.clear()

    def close(self) -> None:
        """Close the port (never raises); what was in flight is forgotten."""
        self._in_flight.clear()
        port, self._serial = self._serial, None
        if port is not None:
            with contextlib.suppress(Exception):  # a vanished device may fail even to close
                port.close()

    def __enter__(self) -> KheperaClient:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _down(self, error: BaseException) -> LinkDown:
        self.stats.link_downs += 1
        self.close()
        return LinkDown(f"{self.port}: {error}")

    # --- one request -----------------------------------------------------------------------

    def write(self, command: bytes) -> None:
        """Write ``command`` (at most ``timeout`` s); :class:`LinkDown` when the port fails."""
        if self._serial is None:
            raise LinkDown(f"{self.port} is not open")
        try:
            self._serial.write(command)
            self._serial.flush()
        except (serial.SerialException, OSError, TypeError, AttributeError) as failure:
            raise self._down(failure) from failure

    def _flush_input(self) -> None:
        port = self._serial
        waiting = port.in_waiting
        if waiting:
            self.stats.junk_bytes += waiting
        port.reset_input_buffer()
        held = self._framer.clear()
        if held.strip(LINE_ENDINGS):
            self.stats.junk_bytes += len(held)

    def _drain(self) -> None:
        """Read and drop everything until nothing came for ``timeout`` s: the late reply of a
        failed attempt (or its junk) is gone before the next command is written. Raises
        :class:`LinkTimeout` when the line is still busy after :data:`DRAIN_LIMIT` timeouts."""
        port = self._serial
        start = quiet_since = time.monotonic()
        while True:
            now = time.monotonic()
            if now - quiet_since >= self.timeout:
                break
            if now - start >= DRAIN_LIMIT * self.timeout:
                raise LinkTimeout(f"{self.port}: the line is not quiet after "
                                  f"{now - start:.2f} s of draining")  # fmt: skip
            port.timeout = min(self.timeout - (now - quiet_since), 0.05)
            data = port.read(max(1, port.in_waiting))
            if data:
                quiet_since = time.monotonic()
                self.stats.junk_bytes += len(data)
                self.stats.late_lines += data.count(b"\n")
        held = self._framer.clear()
        if held.strip(LINE_ENDINGS):
            self.stats.junk_bytes += len(held)
        self._unsettled = False

    def _next_line(self, until: float) -> bytes | None:
        """The next non-empty line (without its terminator), or None when none is complete
        by ``until`` (``time.monotonic()``; a line already received is returned even after
        it)."""
        port = self._serial
        while True:
            line = self._framer.next_line()
            if line is not None:
                return line
            waiting = port.in_waiting
            if not waiting:
                remaining = until - time.monotonic()
                if remaining <= 0:
                    return None
                if port.timeout is None or port.timeout > remaining:
                    port.timeout = remaining
            # An overlong partial line is dropped by the framer: junk.
            self.stats.junk_bytes += self._framer.push(port.read(max(1, waiting)))

    def _give_up(self) -> None:
        """Every request in flight is given up on; the line is drained before the next one."""
        self.stats.given_up += max(0, len(self._in_flight) - 1)
        self._in_flight.clear()
        self._unsettled = True

    # --- pipelined requests --------------------------------------------------------------

    @property
    def in_flight(self) -> int:
        """Requests submitted whose replies are not collected yet."""
        return len(self._in_flight)

    def submit(self, command: bytes, expect: str) -> InFlight:
        """Write ``command`` without waiting for its reply (letter ``expect``), behind the
        requests already in flight. After a failure the line is first drained until quiet
        (:class:`LinkTimeout` when it does not go quiet); with nothing in flight, the input
        already there is discarded first."""
        if self._serial is None:
            raise LinkDown(f"{self.port} is not open")
        try:
            if self._unsettled:
                try:
                    self._drain()
                except LinkTimeout:
                    self.stats.timeouts += 1
                    raise
            if not self._in_flight:
                self._flush_input()
            sent_at = time.monotonic()
            self._serial.write(command)
        except (serial.SerialException, OSError, TypeError, AttributeError) as failure:
            # pyserial reports a vanished device as SerialException or OSError (EIO), and
            # as TypeError/AttributeError when it closed itself underneath us.
            raise self._down(failure) from failure
        self.stats.requests += 1
        request = InFlight(command, expect, sent_at)
        self._in_flight.append(request)
        return request

    def collect(self, wait: float = 0.0) -> tuple[InFlight, Reply] | None:
        """The oldest request in flight and its parsed reply, when the reply line is complete
        within ``wait`` s; None when it is not yet (or nothing is in flight). When the oldest
        request has had no reply for ``timeout`` s (:class:`LinkTimeout`) or the line is not its
        reply (a :class:`~khepera3.protocol.ReplyError`), every request in flight is given up."""
        if self._serial is None:
            raise LinkDown(f"{self.port} is not open")
        if not self._in_flight:
            return None
        oldest = self._in_flight[0]
        deadline = oldest.sent_at + self.timeout
        try:
            line = self._next_line(min(time.monotonic() + wait, deadline))
        except (serial.SerialException, OSError, TypeError, AttributeError) as failure:
            raise self._down(failure) from failure
        if line is None:
            if time.monotonic() < deadline:
                return None
            self.stats.timeouts += 1
            self._give_up()
            partial = self._framer.pending
            raise LinkTimeout(
                f"{self.port}: no reply to {oldest.command.strip().decode('latin-1')!r} within "
                f"{self.timeout:g} s"
                + (f" (partial line {partial[:40]!r})" if partial else "")
            )
        try:
            reply = protocol.parse_reply(line, oldest.expect)
        except ReplyError:
            self.stats.protocol_errors += 1
            self._give_up()
            raise
        self._in_flight.popleft()
        self.stats.replies += 1
        self.stats.add_rtt(time.monotonic() - oldest.sent_at)
        self.sent_at = oldest.sent_at
        return oldest, reply

    # --- one request -----------------------------------------------------------------------

    def request(self, command: bytes, expect: str) -> Reply:
        """Send ``command`` and return its parsed reply (letter ``expect``), retrying a
        timeout or a malformed reply ``retries`` times; each attempt after a failed one starts
        by draining the line until it is quiet (:meth:`_drain`), every attempt with nothing in
        flight by discarding the input already there. Behind pipelined requests still in
        flight, their replies are read and dropped."""
        if self._serial is None:
            raise LinkDown(f"{self.port} is not open")
        error: LinkTimeout | ReplyError | None = None
        for attempt in range(self.retries + 1):
            if attempt:
                self.stats.retries += 1
            try:
                mine = self.submit(command, expect)
                while True:
                    got = self.collect(wait=self.timeout)
                    if got is None:
                        continue  # not yet: collect raises at the oldest one's deadline
                    request, reply = got
                    if request is mine:
                        return reply
                    self.stats.dropped_replies += 1
            except (LinkTimeout, ReplyError) as failed:
                error = failed
        assert error is not None
        raise error
