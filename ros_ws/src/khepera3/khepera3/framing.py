"""Lines out of a byte stream, and the robot's end of the link (no I/O: bytes in, bytes out).

:class:`LineFramer` is the one line framer of the project: the host's client, the simulator's
server and the test stand-in all cut lines with it. :class:`RobotSide` answers command bytes
with reply bytes through :func:`~khepera3.protocol.parse_command`; the simulator and the stand-in
only say what each command returns. Rules: ``docs/khepera3.md`` ("Lines").
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator
from typing import Final

from khepera3.protocol import ERROR_REPLY, Command, CommandError, parse_command

LINE_ENDINGS: Final = b"\r\n"  # either byte ends a line; CR LF gives an empty line, skipped
MAX_LINE: Final = 256  # bytes: a longer partial line (no terminator yet) is junk, dropped


class LineFramer:
    """Accumulates bytes and gives back complete, non-empty lines without their terminator.

    A partial line longer than ``max_line`` bytes is dropped: ``overflows`` counts those
    events and ``dropped`` their bytes.
    """

    def __init__(self, max_line: int = MAX_LINE) -> None:
        if max_line < 1:
            raise ValueError(f"max_line must be >= 1, got {max_line}")
        self.max_line = max_line
        self._buffer = bytearray()
        self.overflows = 0
        self.dropped = 0

    def push(self, data: bytes) -> int:
        """Add ``data``; returns the bytes dropped as an overlong partial line (usually 0)."""
        self._buffer += data
        start = max(self._buffer.rfind(b"\r"), self._buffer.rfind(b"\n")) + 1
        tail = len(self._buffer) - start
        if tail <= self.max_line:
            return 0
        del self._buffer[start:]
        self.overflows += 1
        self.dropped += tail
        return tail

    def next_line(self) -> bytes | None:
        """The oldest complete non-empty line, or None when there is none (yet)."""
        while True:
            ends = [i for i in (self._buffer.find(b"\r"), self._buffer.find(b"\n")) if i >= 0]
            if not ends:
                return None
            end = min(ends)
            line = bytes(self._buffer[:end])
            del self._buffer[: end + 1]
            if line:
                return line

    def feed(self, data: bytes) -> list[bytes]:
        """:meth:`push` ``data``, then every complete line, in order (as :meth:`next_line`
        would give them one by one)."""
        self.push(data)
        buffer = self._buffer
        end = max(buffer.rfind(b"\r"), buffer.rfind(b"\n"))
        if end < 0:
            return []
        complete = bytes(buffer[:end])
        del buffer[: end + 1]
        return [line for line in complete.replace(b"\r", b"\n").split(b"\n") if line]

    @property
    def pending(self) -> bytes:
        """What is buffered: a partial line (and terminators not consumed yet)."""
        return bytes(self._buffer)

    def clear(self) -> bytes:
        """Discard the buffer; returns what it held."""
        held = bytes(self._buffer)
        self._buffer.clear()
        return held


class RobotSide(ABC):
    """The robot's end of the link: command bytes in, reply bytes out, one reply per line.

    A line :func:`~khepera3.protocol.parse_command` rejects, and an overlong partial line, get
    :data:`~khepera3.protocol.ERROR_REPLY`. ``handled`` counts the lines handled, ``errors``
    the error replies. Subclasses implement :meth:`answer`.
    """

    def __init__(self, max_line: int = MAX_LINE) -> None:
        self.framer = LineFramer(max_line)
        self.handled = 0
        self.errors = 0

    @abstractmethod
    def answer(self, command: Command) -> bytes:
        """The reply line (terminator included) to a valid command."""

    def handle(self, line: bytes) -> bytes:
        """One command line (no terminator) -> its reply, terminator included."""
        self.handled += 1
        try:
            command = parse_command(line)
        except CommandError:
            self.errors += 1
            return ERROR_REPLY
        return self.answer(command)

    def exchanges(self, data: bytes) -> Iterator[tuple[bytes, bytes]]:
        """Bytes from the link -> ``(line, reply)`` for each complete line, in order, each
        handled when the caller asks for it; ``(b"", ERROR_REPLY)`` last when the bytes ended
        in an overlong partial line."""
        overflows = self.framer.overflows
        lines = self.framer.feed(data)
        overflowed = self.framer.overflows > overflows
        for line in lines:
            yield line, self.handle(line)
        if overflowed:
            self.errors += 1
            yield b"", ERROR_REPLY

    def feed(self, data: bytes) -> list[bytes]:
        """Bytes from the link -> the replies they call for, in order."""
        return [reply for _, reply in self.exchanges(data)]
