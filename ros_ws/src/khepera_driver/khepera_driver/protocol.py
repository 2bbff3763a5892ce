"""The Khepera III serial protocol: commands encoded, replies parsed into typed values (no ROS).

A command is one upper-case letter and comma-separated integer arguments, ended by LF; a reply
is the same letter in lower case and comma-separated fields, ended by CR, LF or CR LF (see
``/work/shared/khepera3.md``). :func:`parse_reply` turns any line (bytes, without or with its
terminator) into a typed reply or raises one of the :class:`ProtocolError` subclasses; it never
raises anything else, whatever the bytes. The robot side (:func:`parse_command` and the
``format_*`` functions) is here too, for robot stand-ins and the simulator.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Final

from khepera_driver.robot import IR_MAX_READING, N_IR, SPEED_MAX_UNITS, speed_factor_for_firmware

TERMINATOR: Final = b"\n"  # what the driver ends a command with (the robot accepts CR too)
LINE_ENDINGS: Final = b"\r\n"  # any of these ends a reply line

#: Largest wheel speed (firmware units, either sign) a ``D`` command may carry.
SPEED_COMMAND_LIMIT: Final = SPEED_MAX_UNITS
#: Largest wheel speed an ``E`` reply may report: twice the open-loop maximum; beyond that the
#: line is corrupt, not a measurement.
SPEED_REPLY_LIMIT: Final = 2 * SPEED_MAX_UNITS
TIMESTAMP_LIMIT: Final = 2**32 - 1  # the relative time stamp of ``N`` / ``O`` replies
POSITION_LIMIT: Final = 2**31 - 1  # encoder pulses of an ``R`` reply, either sign
FIRMWARE_LIMIT: Final = 255  # version and revision numbers of a ``B`` reply
MAX_FIELD_DIGITS: Final = 12  # a longer number is out of every range here

_INTEGER = re.compile(r"-?[0-9]+")


# --- errors ----------------------------------------------------------------------------------


class ProtocolError(ValueError):
    """A reply (or command) that does not follow the protocol. ``line`` is what was received."""

    def __init__(self, message: str, line: bytes = b"") -> None:
        super().__init__(message)
        self.line = line


class WrongReplyLetter(ProtocolError):
    """The reply's letter is not the one the command expects (also: an empty line, ``$``)."""


class WrongFieldCount(ProtocolError):
    """The reply has more or fewer comma-separated fields than its letter calls for."""


class NonNumericField(ProtocolError):
    """A field that must be a decimal integer is not one."""


class ValueOutOfRange(ProtocolError):
    """A field (or a command argument) is an integer outside the range it can take."""


# --- typed replies ---------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class IrReply:
    """``n`` (proximity) or ``o`` (ambient) reply: 11 readings in :data:`robot.IR_NAMES` order."""

    values: tuple[int, ...]
    timestamp: int


@dataclass(frozen=True, slots=True)
class WheelSpeeds:
    """``e`` reply: wheel speeds in firmware units."""

    left: int
    right: int


@dataclass(frozen=True, slots=True)
class WheelPositions:
    """``r`` reply: wheel positions in encoder pulses."""

    left: int
    right: int


@dataclass(frozen=True, slots=True)
class Firmware:
    """``b`` reply: firmware version and revision."""

    version: int
    revision: int


@dataclass(frozen=True, slots=True)
class Ack:
    """A reply without fields (``d``, ``a``): the command was taken."""

    letter: str


Reply = IrReply | WheelSpeeds | WheelPositions | Firmware | Ack

#: Per reply letter: the number of fields after the letter.
FIELD_COUNTS: Final[dict[str, int]] = {
    "n": N_IR + 1, "o": N_IR + 1, "e": 2, "r": 2, "b": 2, "d": 0, "a": 0,
}  # fmt: skip


# --- commands (driver side) ------------------------------------------------------------------


def _command(letter: str, *args: int) -> bytes:
    return ",".join([letter, *(str(int(a)) for a in args)]).encode("ascii") + TERMINATOR


def encode_read_ir() -> bytes:
    """``N``: read the 11 IR proximity readings."""
    return _command("N")


def encode_read_ambient() -> bytes:
    """``O``: read the 11 ambient light readings."""
    return _command("O")


def encode_set_speed(left: int, right: int) -> bytes:
    """``D,left,right``: set the wheel speeds (firmware units, no type prefix)."""
    for name, value in (("left", left), ("right", right)):
        if not isinstance(value, int) or isinstance(value, bool):
            raise TypeError(f"D {name} speed must be an int (firmware units), got {value!r}")
        if abs(value) > SPEED_COMMAND_LIMIT:
            raise ValueOutOfRange(f"D {name} speed {value} outside ±{SPEED_COMMAND_LIMIT}")
    return _command("D", left, right)


def encode_read_speed() -> bytes:
    """``E``: read the wheel speeds."""
    return _command("E")


def encode_read_position() -> bytes:
    """``R``: read the wheel positions."""
    return _command("R")


def encode_firmware() -> bytes:
    """``B``: read the firmware version."""
    return _command("B")


def encode_braitenberg(mode: int) -> bytes:
    """``A,mode``: 0 Braitenberg on IR, 1 on ultrasound, 2 stop."""
    if mode not in (0, 1, 2):
        raise ValueOutOfRange(f"A mode must be 0, 1 or 2, got {mode!r}")
    return _command("A", mode)


#: Reply letter for each command letter.
REPLY_LETTER: Final[dict[str, str]] = {c: c.lower() for c in "NOEDBAR"}


# --- replies (driver side) -------------------------------------------------------------------


def _text(line: bytes) -> str:
    # latin-1 maps every byte to a character, so decoding never fails; the checks below then
    # reject whatever is not ASCII digits, commas and letters.
    return line.decode("latin-1").strip("\r\n ")


def _integer(field: str, index: int, low: int, high: int, line: bytes) -> int:
    field = field.strip(" ")
    if not _INTEGER.fullmatch(field):
        raise NonNumericField(f"field {index} is not an integer: {field[:20]!r}", line)
    if len(field.lstrip("-")) > MAX_FIELD_DIGITS:
        raise ValueOutOfRange(f"field {index} has {len(field)} digits", line)
    value = int(field)
    if not low <= value <= high:
        raise ValueOutOfRange(f"field {index} = {value} outside [{low}, {high}]", line)
    return value


def parse_reply(line: bytes, expect: str | None = None) -> Reply:
    """Parse one reply line into its typed value.

    ``expect`` is the reply letter the command calls for (``"n"``, ``"d"``, ...; the command's
    letter is accepted too); ``None`` takes any known letter. Raises :class:`WrongReplyLetter`,
    :class:`WrongFieldCount`, :class:`NonNumericField` or :class:`ValueOutOfRange`, and nothing
    else, for any ``line``.
    """
    if not isinstance(line, bytes | bytearray | memoryview):
        raise TypeError(f"a reply line is bytes, got {type(line).__name__}")
    line = bytes(line)
    fields = _text(line).split(",")
    letter = fields[0]
    want = expect.lower() if expect else None
    if want is not None and letter != want:
        raise WrongReplyLetter(f"expected reply {want!r}, got {letter[:20]!r}", line)
    if letter not in FIELD_COUNTS:
        raise WrongReplyLetter(f"unknown reply letter {letter[:20]!r}", line)
    values = fields[1:]
    if len(values) != FIELD_COUNTS[letter]:
        raise WrongFieldCount(
            f"reply {letter!r} needs {FIELD_COUNTS[letter]} fields, got {len(values)}", line
        )
    if letter in ("n", "o"):
        readings = tuple(
            _integer(v, i + 1, 0, IR_MAX_READING, line) for i, v in enumerate(values[:-1])
        )
        stamp = _integer(values[-1], N_IR + 1, 0, TIMESTAMP_LIMIT, line)
        return IrReply(readings, stamp)
    if letter == "e":
        lim = SPEED_REPLY_LIMIT
        return WheelSpeeds(*(_integer(v, i + 1, -lim, lim, line) for i, v in enumerate(values)))
    if letter == "r":
        lim = POSITION_LIMIT
        return WheelPositions(*(_integer(v, i + 1, -lim, lim, line) for i, v in enumerate(values)))
    if letter == "b":
        return Firmware(
            *(_integer(v, i + 1, 0, FIRMWARE_LIMIT, line) for i, v in enumerate(values))
        )
    return Ack(letter)


# --- speed units ----------------------------------------------------------------------------


def units_per_m_s(firmware: Firmware | None, override_per_mm_s: float = 0.0) -> float:
    """Firmware speed units per m/s: ``override_per_mm_s`` x 1000 when it is > 0, else the
    factor of the firmware version (before 3.0: 144.01 per mm/s, 3.0 on: 218.72)."""
    if override_per_mm_s > 0:
        return override_per_mm_s * 1000.0
    if firmware is None:
        raise ValueError("no firmware version known and no speed factor set")
    return speed_factor_for_firmware(firmware.version)


def speed_to_units(speed: float, factor: float) -> int:
    """A wheel speed in m/s as firmware units (``factor`` units per m/s), rounded, limited to
    the range a ``D`` command may carry."""
    units = round(speed * factor)
    return max(-SPEED_COMMAND_LIMIT, min(SPEED_COMMAND_LIMIT, units))


def units_to_speed(units: int, factor: float) -> float:
    """Firmware units as m/s."""
    return units / factor


# --- robot side: commands parsed, replies formatted ------------------------------------------


@dataclass(frozen=True, slots=True)
class Command:
    """A command as the robot receives it: its letter and integer arguments."""

    letter: str
    args: tuple[int, ...]


_COMMAND_ARGS: Final[dict[str, int]] = {"N": 0, "O": 0, "E": 0, "R": 0, "B": 0, "D": 2, "A": 1}


def parse_command(line: bytes) -> Command:
    """Parse a command line (robot side). Arguments may carry a ``d`` / ``l`` type prefix.

    Raises the same :class:`ProtocolError` subclasses as :func:`parse_reply`, nothing else.
    """
    line = bytes(line)
    fields = _text(line).split(",")
    letter = fields[0]
    if letter not in _COMMAND_ARGS:
        raise WrongReplyLetter(f"unknown command {letter[:20]!r}", line)
    args = fields[1:]
    if len(args) != _COMMAND_ARGS[letter]:
        raise WrongFieldCount(f"command {letter} takes {_COMMAND_ARGS[letter]} arguments", line)
    limit = SPEED_COMMAND_LIMIT if letter == "D" else 2
    low = -limit if letter == "D" else 0
    values = tuple(
        _integer(a[1:] if a[:1] in ("d", "l") else a, i + 1, low, limit, line)
        for i, a in enumerate(args)
    )
    return Command(letter, values)


def _reply(letter: str, *fields: int) -> bytes:
    return ",".join([letter, *(str(int(f)) for f in fields)]).encode("ascii") + b"\r\n"


def format_ir_reply(
    values: tuple[int, ...] | list[int], timestamp: int, letter: str = "n"
) -> bytes:
    """``n,v0,...,v10,timestamp`` CR LF (as ``kh3server.c`` ends its lines)."""
    if len(values) != N_IR:
        raise ValueError(f"an IR reply has {N_IR} readings, got {len(values)}")
    return _reply(letter, *values, timestamp)


def format_speed_reply(left: int, right: int) -> bytes:
    """``e,left,right`` CR LF."""
    return _reply("e", left, right)


def format_firmware_reply(version: int, revision: int) -> bytes:
    """``b,version,revision`` CR LF."""
    return _reply("b", version, revision)


def format_ack(letter: str) -> bytes:
    """``d`` / ``a`` CR LF."""
    return _reply(letter.lower())
