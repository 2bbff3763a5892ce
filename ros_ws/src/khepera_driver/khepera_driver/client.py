"""A client of the Khepera III serial protocol over pyserial (no ROS).

It opens any pyserial port or URL (``/dev/rfcomm0``, ``/dev/ttyUSB0``, ``socket://host:port``,
a pseudo-terminal) at 115200 8N1, sends one command at a time and waits for its reply at most
``timeout`` seconds. Before each attempt it discards whatever the robot sent unasked (junk); a
malformed reply or a timeout is retried ``retries`` times, then raised. A reply is only ever
taken as the answer to the request just sent: after an attempt that failed (no reply in time,
or one that does not parse), the next request first drains the line until it is quiet for
``timeout`` seconds (so a late reply is read and dropped, never paired with a later request);
a line that never goes quiet is a :class:`LinkTimeout`. :attr:`KheperaClient.sent_at` is when
the request of the last reply was written (``time.monotonic()``), for stamping. Every
method raises :class:`LinkTimeout`, :class:`LinkDown` or a
:class:`~khepera3.protocol.ReplyError` and nothing else. Lines are cut by the project's one
framer (:class:`khepera3.framing.LineFramer`). :class:`LinkStats` counts round-trip times and
errors.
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

    def close(self) -> None:
        """Close the port (never raises)."""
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

    def _read_line(self, deadline: float) -> bytes:
        """The next non-empty line (without its terminator) before ``deadline``."""
        port = self._serial
        while True:
            line = self._framer.next_line()
            if line is not None:
                return line
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                partial = self._framer.pending
                raise LinkTimeout(
                    f"{self.port}: no reply within {self.timeout:g} s"
                    + (f" (partial line {partial[:40]!r})" if partial else "")
                )
            if port.timeout is None or port.timeout > remaining:
                port.timeout = remaining
            # An overlong partial line is dropped by the framer: junk.
            self.stats.junk_bytes += self._framer.push(port.read(max(1, port.in_waiting)))

    def request(self, command: bytes, expect: str) -> Reply:
        """Send ``command`` and return its parsed reply (letter ``expect``), retrying a
        timeout or a malformed reply ``retries`` times; each attempt after a failed one starts
        by draining the line until it is quiet (:meth:`_drain`), every attempt by discarding
        the input already there."""
        if self._serial is None:
            raise LinkDown(f"{self.port} is not open")
        error: LinkTimeout | ReplyError | None = None
        for attempt in range(self.retries + 1):
            if attempt:
                self.stats.retries += 1
            self.stats.requests += 1
            try:
                if self._unsettled:
                    self._drain()
                self._flush_input()
                if self._serial.timeout != self.timeout:
                    self._serial.timeout = self.timeout
                start = time.monotonic()
                self._serial.write(command)
                line = self._read_line(start + self.timeout)
                reply = protocol.parse_reply(line, expect)
            except LinkTimeout as timeout:
                self.stats.timeouts += 1
                self._unsettled = True
                error = timeout
                continue
            except ReplyError as bad:
                self.stats.protocol_errors += 1
                self._unsettled = True
                error = bad
                continue
            except (serial.SerialException, OSError, TypeError, AttributeError) as failure:
                # pyserial reports a vanished device as SerialException or OSError (EIO), and
                # as TypeError/AttributeError when it closed itself underneath us.
                raise self._down(failure) from failure
            self.stats.replies += 1
            self.stats.add_rtt(time.monotonic() - start)
            self.sent_at = start
            return reply
        assert error is not None
        raise error
