"""The robot's side of the Khepera III serial protocol (pure: bytes in, bytes out, no I/O).

Commands (``/work/shared/khepera3.md``, the K-Team manual and ``kh3server.c``): one upper-case
letter, then comma-separated arguments, terminated by LF or CR (CR LF gives an empty line,
ignored). A numeric argument may carry a type prefix: ``d`` (16-bit), ``l`` (32-bit) or ``f``
(float, rounded to the nearest integer where an integer is needed): ``D,l20000,l20000``.

Replies: the command's letter in lower case, then comma-separated fields, terminated by CR LF
(as ``kh3server.c``). Anything unknown or malformed gets ``$`` CR LF.

=============  =========================  =============================================
command        reply                      meaning
=============  =========================  =============================================
``N``          ``n,v0,...,v10,t``         11 IR readings (0..4095) and the time stamp t
``O``          ``o,v0,...,v10,t``         11 ambient-light readings and t
``D,l,r``      ``d``                      wheel speeds (firmware units, +-48000)
``E``          ``e,l,r``                  current wheel speeds (firmware units)
``B``          ``b,version,revision``     firmware version
``A,m``        ``a``                      Braitenberg: 0 on IR, 1 on ultrasound, 2 stop
``R``          ``r,l,r``                  wheel positions (encoder pulses)
=============  =========================  =============================================

The time stamp t is the simulated time in milliseconds since the simulator started, modulo
2^32.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable

from gpfrl_sim.khepera.robot_sim import KheperaSim

ERROR = b"$\r\n"
TERMINATOR = b"\r\n"
MAX_LINE = 256  # bytes; a longer line without terminator is dropped and answered with $

_INTEGER = re.compile(r"[+-]?[0-9]+")
INT_RANGE = {"d": (-(2**15), 2**15 - 1), "l": (-(2**31), 2**31 - 1), "": (-(2**31), 2**31 - 1)}


class ProtocolError(ValueError):
    """A command line that gets the error reply."""


def parse_number(field: str) -> float:
    """A numeric argument with its optional type prefix (``d``, ``l`` integer; ``f`` float)."""
    prefix = field[0] if field[:1] in ("d", "l", "f") else ""
    body = field[len(prefix) :]
    if not body:
        raise ProtocolError(f"empty number {field!r}")
    if prefix == "f":
        try:
            value = float(body)
        except ValueError:
            raise ProtocolError(f"not a float: {field!r}") from None
        if not math.isfinite(value):
            raise ProtocolError(f"not a finite float: {field!r}")
        return value
    if not _INTEGER.fullmatch(body):
        raise ProtocolError(f"not an integer: {field!r}")
    value = int(body)
    lo, hi = INT_RANGE[prefix]
    if not lo <= value <= hi:
        raise ProtocolError(f"{field!r} out of range for its type")
    return float(value)


def parse_command(line: bytes) -> tuple[str, list[float]]:
    """``b"D,l20000,l20000"`` -> ``("D", [20000.0, 20000.0])``; raises ProtocolError."""
    try:
        text = line.decode("ascii")
    except UnicodeDecodeError:
        raise ProtocolError(f"not ASCII: {line!r}") from None
    fields = text.split(",")
    letter = fields[0]
    if len(letter) != 1 or not ("A" <= letter <= "Z"):
        raise ProtocolError(f"a command is one upper-case letter, got {letter!r}")
    return letter, [parse_number(f) for f in fields[1:]]


class ProtocolServer:
    """Answers command lines for one :class:`KheperaSim`.

    ``before_sensing`` is called before ``N`` is answered (the node uses it to advance one
    control period per request); ``lock`` guards the simulator against a stepping thread.
    """

    def __init__(
        self, sim: KheperaSim, version: int = 2, revision: int = 0,
        before_sensing: Callable[[], None] | None = None,
    ) -> None:  # fmt: skip
        self.sim = sim
        self.version, self.revision = version, revision
        self.before_sensing = before_sensing
        self._buffer = b""
        self.commands = 0
        self.errors = 0

    def feed(self, data: bytes) -> list[bytes]:
        """Bytes from the link -> the complete replies they call for, in order."""
        self._buffer += data
        replies = []
        while True:
            cut = min((i for i in (self._buffer.find(b"\n"), self._buffer.find(b"\r")) if i >= 0),
                      default=-1)  # fmt: skip
            if cut < 0:
                break
            line, self._buffer = self._buffer[:cut], self._buffer[cut + 1 :]
            if line:
                replies.append(self.handle(line))
        if len(self._buffer) > MAX_LINE:
            self._buffer = b""
            self.errors += 1
            replies.append(ERROR)
        return replies

    def handle(self, line: bytes) -> bytes:
        """One command line (no terminator) -> its reply, terminator included."""
        self.commands += 1
        try:
            fields = self._answer(*parse_command(line.strip(b" \t")))
        except ProtocolError:
            self.errors += 1
            return ERROR
        return ",".join(fields).encode("ascii") + TERMINATOR

    def _stamp(self) -> str:
        return str(round(self.sim.time * 1000.0) % 2**32)

    def _answer(self, letter: str, args: list[float]) -> list[str]:
        sim = self.sim
        arity = {"N": 0, "O": 0, "D": 2, "E": 0, "B": 0, "A": 1, "R": 0}
        if letter not in arity:
            raise ProtocolError(f"unknown command {letter!r}")
        if len(args) != arity[letter]:
            raise ProtocolError(f"{letter} takes {arity[letter]} argument(s), got {len(args)}")
        if letter == "N":
            if self.before_sensing is not None:
                self.before_sensing()
            return ["n", *map(str, sim.sense()), self._stamp()]
        if letter == "O":
            return ["o", *map(str, sim.ambient()), self._stamp()]
        if letter == "D":
            sim.set_speeds(round(args[0]), round(args[1]))
            return ["d"]
        if letter == "E":
            return ["e", *map(str, sim.wheel_speeds())]
        if letter == "B":
            return ["b", str(self.version), str(self.revision)]
        if letter == "A":
            if args[0] not in (0.0, 1.0, 2.0):
                raise ProtocolError(f"A takes 0, 1 or 2, got {args[0]}")
            sim.set_braitenberg(int(args[0]))
            return ["a"]
        return ["r", *map(str, sim.encoder_counts())]
