"""The Khepera III serial protocol, both sides, as pure functions (bytes in, values out; no I/O).

The rules are written down in ``docs/khepera3.md`` ("Lines", "The commands"); in short:

* :data:`COMMANDS` is the one table of the commands: letter, the range of each argument (so
  its arity) and the range of each field of its reply.
* Host side: ``encode_*`` build command lines; :func:`parse_reply` turns any reply line into a
  typed value (:class:`IrReply`, :class:`WheelSpeeds`, :class:`WheelPositions`,
  :class:`Firmware`, :class:`Ack`) or raises a :class:`ReplyError` subclass, nothing else.
* Robot side (the simulator and the test stand-in): :func:`parse_command` turns a command line
  into a :class:`Command` (integer arguments, ``d`` / ``l`` / ``f`` prefixes accepted) or raises
  :class:`CommandError`, nothing else; :func:`format_reply` builds the reply line, and a
  rejected command gets :data:`ERROR_REPLY`.

Lines are cut out of the byte stream by :class:`khepera3.framing.LineFramer`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Final

from khepera3.robot import IR_MAX_READING, N_IR, SPEED_MAX_UNITS

COMMAND_END: Final = b"\n"  # what the host ends a command with (the robot accepts CR too)
REPLY_END: Final = b"\r\n"  # what the robot ends a reply with (the host accepts CR, LF or both)
ERROR_REPLY: Final = b"$" + REPLY_END  # the robot's answer to a command it rejects

TIMESTAMP_LIMIT: Final = 2**32 - 1  # the relative time stamp of ``N`` / ``O`` replies
POSITION_LIMIT: Final = 2**31 - 1  # encoder pulses of an ``R`` reply, either sign
FIRMWARE_LIMIT: Final = 255  # version and revision numbers of a ``B`` reply
#: Largest wheel speed an ``E`` reply may report: twice the open-loop maximum; beyond that the
#: line is corrupt, not a measurement.
SPEED_REPLY_LIMIT: Final = 2 * SPEED_MAX_UNITS
MAX_FIELD_DIGITS: Final = 12  # a longer number is out of every range here
#: Ranges of the integer type prefixes of a command argument (``d`` 16-bit, ``l`` 32-bit).
PREFIX_RANGE: Final[Mapping[str, tuple[int, int]]] = {
    "d": (-(2**15), 2**15 - 1), "l": (-(2**31), 2**31 - 1),
}  # fmt: skip


# --- errors --------------------------------------------------------------------------------------


class ProtocolError(ValueError):
    """A line that does not follow the protocol (a reply or a command). ``line`` is the line."""

    def __init__(self, message: str, line: bytes = b"") -> None:
        super().__init__(message)
        self.line = line


class ReplyError(ProtocolError):
    """A reply line the host cannot use."""


class WrongReplyLetter(ReplyError):
    """The reply's letter is not the one the command expects (also: an empty line, ``$``)."""


class WrongFieldCount(ReplyError):
    """The reply has more or fewer comma-separated fields than its letter calls for."""


class NonNumericField(ReplyError):
    """A field that must be a decimal integer is not one."""


class ValueOutOfRange(ReplyError):
    """A field is an integer outside the range it can take."""


class CommandError(ProtocolError):
    """A command line the robot rejects (it answers :data:`ERROR_REPLY`), or arguments a host
    cannot encode."""


# --- the table of commands -----------------------------------------------------------------------

Range = tuple[int, int]  # inclusive


@dataclass(frozen=True, slots=True)
class CommandSpec:
    """One command: its letter, the range of each argument, the range of each reply field."""

    letter: str
    meaning: str
    args: tuple[Range, ...]
    reply: tuple[Range, ...]

    @property
    def arity(self) -> int:
        return len(self.args)

    @property
    def reply_letter(self) -> str:
        return self.letter.lower()


_IR_FIELDS: Final = ((0, IR_MAX_READING),) * N_IR + ((0, TIMESTAMP_LIMIT),)
_SPEED: Final = (-SPEED_MAX_UNITS, SPEED_MAX_UNITS)

#: Every command the robot answers, by letter.
COMMANDS: Final[Mapping[str, CommandSpec]] = {
    spec.letter: spec
    for spec in (
        CommandSpec("N", "the 11 IR proximity readings, then a time stamp", (), _IR_FIELDS),
        CommandSpec("O", "the 11 ambient light readings, then a time stamp", (), _IR_FIELDS),
        CommandSpec("D", "set the wheel speeds (firmware units)", (_SPEED, _SPEED), ()),
        CommandSpec("E", "the wheel speeds (firmware units)", (),
                    ((-SPEED_REPLY_LIMIT, SPEED_REPLY_LIMIT),) * 2),
        CommandSpec("B", "firmware version and revision", (), ((0, FIRMWARE_LIMIT),) * 2),
        CommandSpec("A", "Braitenberg mode: 0 on IR, 1 on ultrasound, 2 stop", ((0, 2),), ()),
        CommandSpec("R", "wheel positions (encoder pulses)", (),
                    ((-POSITION_LIMIT, POSITION_LIMIT),) * 2),
    )
}  # fmt: skip
#: The same table by reply letter.
REPLIES: Final[Mapping[str, CommandSpec]] = {s.reply_letter: s for s in COMMANDS.values()}


# --- typed replies -------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class IrReply:
    """``n`` (proximity) or ``o`` (ambient) reply: 11 readings in ``robot.IR_NAMES`` order."""

    values: tuple[int, ...]
    timestamp: int


@dataclass(frozen=True, slots=True)
class _Wheels:
    left: int
    right: int


class WheelSpeeds(_Wheels):
    """``e`` reply: wheel speeds in firmware units."""

    __slots__ = ()


class WheelPositions(_Wheels):
    """``r`` reply: wheel positions in encoder pulses."""

    __slots__ = ()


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

_TYPED: Final[Mapping[str, Callable[[str, tuple[int, ...]], Reply]]] = {
    "n": lambda _, v: IrReply(v[:-1], v[-1]),
    "o": lambda _, v: IrReply(v[:-1], v[-1]),
    "e": lambda _, v: WheelSpeeds(*v),
    "r": lambda _, v: WheelPositions(*v),
    "b": lambda _, v: Firmware(*v),
    "d": lambda letter, _: Ack(letter),
    "a": lambda letter, _: Ack(letter),
}
assert set(_TYPED) == set(REPLIES)


# --- fields --------------------------------------------------------------------------------------

_INTEGER = re.compile(r"-?[0-9]+")  # a reply field
_SIGNED_INTEGER = re.compile(r"[+-]?[0-9]+")  # a command argument
_FLOAT = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")


def _fields(line: bytes) -> list[str]:
    # latin-1 maps every byte to a character, so decoding never fails; the checks then reject
    # whatever is not ASCII digits, signs, commas and the letters the table knows.
    return line.decode("latin-1").strip("\r\n \t").split(",")


def _check_line(line: object) -> bytes:
    if type(line) is bytes:
        return line
    if not isinstance(line, bytes | bytearray | memoryview):
        raise TypeError(f"a protocol line is bytes, got {type(line).__name__}")
    return bytes(line)


# --- host side: commands encoded, replies parsed -------------------------------------------------


def encode(letter: str, *args: int) -> bytes:
    """The command line ``letter,arg,...`` LF (integers, no type prefix); raises
    :class:`CommandError` for an unknown letter, a wrong count or an argument out of range,
    TypeError for an argument that is not an int."""
    spec = COMMANDS.get(letter)
    if spec is None:
        raise CommandError(f"unknown command {letter!r}")
    if len(args) != spec.arity:
        raise CommandError(f"{letter} takes {spec.arity} argument(s), got {len(args)}")
    for i, (value, (low, high)) in enumerate(zip(args, spec.args, strict=True)):
        if not isinstance(value, int) or isinstance(value, bool):
            raise TypeError(f"{letter} argument {i + 1} must be an int, got {value!r}")
        if not low <= value <= high:
            raise CommandError(f"{letter} argument {i + 1} = {value} outside [{low}, {high}]")
    return ",".join([letter, *map(str, args)]).encode("ascii") + COMMAND_END


def encode_read_ir() -> bytes:
    """``N``: read the 11 IR proximity readings."""
    return encode("N")


def encode_read_ambient() -> bytes:
    """``O``: read the 11 ambient light readings."""
    return encode("O")


def encode_set_speed(left: int, right: int) -> bytes:
    """``D,left,right``: set the wheel speeds (firmware units, +-``SPEED_MAX_UNITS``)."""
    return encode("D", left, right)


def encode_read_speed() -> bytes:
    """``E``: read the wheel speeds."""
    return encode("E")


def encode_read_position() -> bytes:
    """``R``: read the wheel positions."""
    return encode("R")


def encode_firmware() -> bytes:
    """``B``: read the firmware version."""
    return encode("B")


def encode_braitenberg(mode: int) -> bytes:
    """``A,mode``: 0 Braitenberg on IR, 1 on ultrasound, 2 stop."""
    return encode("A", mode)


def _reply_field(field: str, index: int, bounds: Range, line: bytes) -> int:
    field = field.strip(" ")
    if not _INTEGER.fullmatch(field):
        raise NonNumericField(f"field {index} is not an integer: {field[:20]!r}", line)
    if len(field.lstrip("-")) > MAX_FIELD_DIGITS:
        raise ValueOutOfRange(f"field {index} has {len(field)} digits", line)
    value = int(field)
    low, high = bounds
    if not low <= value <= high:
        raise ValueOutOfRange(f"field {index} = {value} outside [{low}, {high}]", line)
    return value


def parse_reply(line: bytes, expect: str | None = None) -> Reply:
    """Parse one reply line (without or with its terminator) into its typed value.

    ``expect`` is the reply letter the command calls for (``"n"``, ``"d"``, ...; the command's
    letter is accepted too); ``None`` takes any known letter. Raises :class:`WrongReplyLetter`,
    :class:`WrongFieldCount`, :class:`NonNumericField` or :class:`ValueOutOfRange` (all
    :class:`ReplyError`), and nothing else, for any bytes.
    """
    line = _check_line(line)
    letter, *values = _fields(line)
    want = expect.lower() if expect else None
    if want is not None and letter != want:
        raise WrongReplyLetter(f"expected reply {want!r}, got {letter[:20]!r}", line)
    spec = REPLIES.get(letter)
    if spec is None:
        raise WrongReplyLetter(f"unknown reply letter {letter[:20]!r}", line)
    if len(values) != len(spec.reply):
        raise WrongFieldCount(
            f"reply {letter!r} needs {len(spec.reply)} fields, got {len(values)}", line
        )
    numbers = tuple(
        _reply_field(v, i + 1, bounds, line)
        for i, (v, bounds) in enumerate(zip(values, spec.reply, strict=True))
    )
    return _TYPED[letter](letter, numbers)


# --- robot side: commands parsed, replies formatted ----------------------------------------------


@dataclass(frozen=True, slots=True)
class Command:
    """A command as the robot receives it: its letter and integer arguments."""

    letter: str
    args: tuple[int, ...]


def _argument(field: str, index: int, bounds: Range, line: bytes) -> int:
    """One argument: an optional type prefix (``d`` 16-bit, ``l`` 32-bit, ``f`` float rounded
    to the nearest integer), then the number, within its prefix's range and ``bounds``."""
    field = field.strip(" \t")
    prefix = field[:1] if field[:1] in ("d", "l", "f") else ""
    body = field[len(prefix) :]
    if len(body) > MAX_FIELD_DIGITS + 8:
        raise CommandError(f"argument {index} is too long ({len(body)} characters)", line)
    if prefix == "f":
        if not _FLOAT.fullmatch(body):
            raise CommandError(f"argument {index} is not a number: {field[:20]!r}", line)
        number = float(body)
        if not math.isfinite(number):
            raise CommandError(f"argument {index} is not finite: {field[:20]!r}", line)
        value = round(number)
    else:
        if not _SIGNED_INTEGER.fullmatch(body):
            raise CommandError(f"argument {index} is not an integer: {field[:20]!r}", line)
        value = int(body)
        if prefix:
            low, high = PREFIX_RANGE[prefix]
            if not low <= value <= high:
                raise CommandError(f"argument {index} = {value} too wide for its prefix "
                                   f"{prefix!r} ([{low}, {high}])", line)  # fmt: skip
    low, high = bounds
    if not low <= value <= high:
        raise CommandError(f"argument {index} = {value} outside [{low}, {high}]", line)
    return value


def parse_command(line: bytes) -> Command:
    """Parse a command line as the robot does (``b"D,l20000,-300"`` -> ``Command("D", (20000,
    -300))``); raises :class:`CommandError`, and nothing else, for any bytes."""
    line = _check_line(line)
    letter, *args = _fields(line)
    spec = COMMANDS.get(letter)
    if spec is None:
        raise CommandError(f"unknown command {letter[:20]!r}", line)
    if len(args) != spec.arity:
        raise CommandError(f"{letter} takes {spec.arity} argument(s), got {len(args)}", line)
    if not args:
        return Command(letter, ())
    bounds = spec.args
    return Command(
        letter, tuple([_argument(a, i + 1, bounds[i], line) for i, a in enumerate(args)])
    )


def format_reply(letter: str, *fields: int) -> bytes:
    """The reply line ``letter,field,...`` CR LF (``letter``: the command's or the reply's);
    ValueError when the count of fields is not the table's."""
    spec = COMMANDS.get(letter.upper())
    if spec is None:
        raise ValueError(f"unknown command {letter!r}")
    if len(fields) != len(spec.reply):
        raise ValueError(f"a {spec.reply_letter} reply has {len(spec.reply)} fields, got "
                         f"{len(fields)}")  # fmt: skip
    return ",".join([spec.reply_letter, *(str(int(f)) for f in fields)]).encode("ascii") + REPLY_END
