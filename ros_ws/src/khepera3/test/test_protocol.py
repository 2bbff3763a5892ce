"""The protocol, both sides: commands encoded and parsed as the robot (and the simulator) reads
them, replies parsed or rejected with the specific error, and (hypothesis) no other exception
for any bytes."""

from __future__ import annotations

import re

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from khepera3 import protocol, robot
from khepera3.protocol import (
    COMMANDS,
    Ack,
    Command,
    CommandError,
    Firmware,
    IrReply,
    NonNumericField,
    ReplyError,
    ValueOutOfRange,
    WheelPositions,
    WheelSpeeds,
    WrongFieldCount,
    WrongReplyLetter,
)

IR_LINE = b"n,3983,10,0,420,1093,4095,7,800,12,301,302,123456"


def test_the_table_holds_the_seven_commands_and_their_arities() -> None:
    assert {letter: spec.arity for letter, spec in COMMANDS.items()} == {
        "N": 0, "O": 0, "D": 2, "E": 0, "B": 0, "A": 1, "R": 0,
    }  # fmt: skip
    assert len(COMMANDS["N"].reply) == robot.N_IR + 1
    assert not issubclass(CommandError, ReplyError) and not issubclass(ReplyError, CommandError)


# --- host side -----------------------------------------------------------------------------------


def test_commands_are_encoded_as_the_firmware_reads_them() -> None:
    assert protocol.encode_read_ir() == b"N\n"
    assert protocol.encode_read_ambient() == b"O\n"
    assert protocol.encode_read_speed() == b"E\n"
    assert protocol.encode_read_position() == b"R\n"
    assert protocol.encode_firmware() == b"B\n"
    assert protocol.encode_set_speed(12000, -48000) == b"D,12000,-48000\n"
    assert protocol.encode_braitenberg(2) == b"A,2\n"


def test_commands_out_of_range_are_refused() -> None:
    with pytest.raises(CommandError, match="D argument 1 = 48001"):
        protocol.encode_set_speed(48001, 0)
    with pytest.raises(CommandError, match="D argument 2 = -48001"):
        protocol.encode_set_speed(0, -48001)
    with pytest.raises(TypeError):
        protocol.encode_set_speed(1.5, 0)  # type: ignore[arg-type]
    with pytest.raises(CommandError):
        protocol.encode_braitenberg(3)
    with pytest.raises(CommandError, match="takes 0"):
        protocol.encode("N", 1)
    with pytest.raises(CommandError, match="unknown"):
        protocol.encode("Q")


@pytest.mark.parametrize("ending", [b"", b"\n", b"\r", b"\r\n"])
def test_ir_reply_parsed_with_any_line_ending(ending: bytes) -> None:
    reply = protocol.parse_reply(IR_LINE + ending, "n")
    assert reply == IrReply((3983, 10, 0, 420, 1093, 4095, 7, 800, 12, 301, 302), 123456)
    assert len(reply.values) == len(robot.IR_NAMES)


def test_every_reply_type() -> None:
    assert protocol.parse_reply(b"e,-21872,300\r\n", "e") == WheelSpeeds(-21872, 300)
    assert protocol.parse_reply(b"r,-5,2764", "r") == WheelPositions(-5, 2764)
    assert protocol.parse_reply(b"b,2,7", "b") == Firmware(2, 7)
    assert protocol.parse_reply(b"d\r\n", "d") == Ack("d")
    assert protocol.parse_reply(b"a", "A") == Ack("a")  # the command letter works as well
    assert protocol.parse_reply(b"o,1,2,3,4,5,6,7,8,9,10,11,0") == IrReply(tuple(range(1, 12)), 0)
    assert protocol.parse_reply(b"e, 5 ,6") == WheelSpeeds(5, 6)  # spaces around fields


#: Malformed replies by the error each must raise: (line, expected letter, message).
MALFORMED: dict[type[ReplyError], list[tuple[bytes, str | None, str]]] = {
    WrongReplyLetter: [
        (b"e,1,2", "n", "expected reply 'n', got 'e'"), (b"$", "d", "got '\\$'"),
        (b"z,Protocol error", None, "unknown reply letter 'z'"), (b"", "n", "got ''"),
        (b"N,1", "n", "got 'N'"),
    ],
    WrongFieldCount: [
        (b"n,1,2,3", "n", "needs 12 fields, got 3"), (IR_LINE + b",7", "n", "got 13"),
        (b"d,0", "d", "needs 0 fields, got 1"), (b"e,1", "e", "got 1"),
    ],
    NonNumericField: [
        (b"e,1,x", "e", "field 2"), (b"e,1.5,2", "e", "field 1"), (b"e,,2", "e", "field 1"),
        (b"e,+1,2", "e", "field 1"), (b"e,1,\xff", "e", "field 2"),
    ],
    ValueOutOfRange: [
        (b"n,4096,0,0,0,0,0,0,0,0,0,0,0", "n", "field 1 = 4096"),
        (b"n,0,0,0,0,0,0,0,0,0,0,-1,0", "n", "field 11 = -1"),
        (b"n,0,0,0,0,0,0,0,0,0,0,0,-1", "n", "field 12"),
        (b"e,96001,0", "e", "96001"), (b"b,256,0", "b", "256"),
        (b"e," + b"9" * 5000 + b",0", "e", "digits"),
    ],
}  # fmt: skip


@pytest.mark.parametrize(
    ("line", "expect", "error", "match"),
    [(line, expect, error, match) for error, cases in MALFORMED.items()
     for line, expect, match in cases],
)  # fmt: skip
def test_malformed_replies_raise_their_specific_error(
    line: bytes, expect: str | None, error: type[ReplyError], match: str
) -> None:
    with pytest.raises(error, match=match) as raised:
        protocol.parse_reply(line, expect)
    assert raised.value.line == line


# Lines that look almost like replies: a known or unknown letter, numbers and junk.
_field = st.one_of(
    st.integers(-(2**40), 2**40).map(str),
    st.text(alphabet="0123456789-+ .,xe\r\n\x00\xff", max_size=8),
)
_near_lines = st.builds(
    lambda letter, fields: ",".join([letter, *fields]).encode("latin-1"),
    st.sampled_from(["n", "o", "e", "r", "b", "d", "a", "z", "$", "", "N"]),
    st.lists(_field, max_size=14),
)


@given(
    line=st.one_of(st.binary(max_size=200), _near_lines), expect=st.sampled_from([None, *"nebdaro"])
)
@example(line=b"\xff" * 3, expect="n")
@example(line=b"n" + b",4095" * 11 + b",1", expect=None)
def test_any_bytes_give_a_reply_or_a_reply_error(line: bytes, expect: str | None) -> None:
    try:
        reply = protocol.parse_reply(line, expect)
    except ReplyError as error:
        assert error.line == line
        return
    assert isinstance(reply, IrReply | WheelSpeeds | WheelPositions | Firmware | Ack)
    if expect is not None:
        assert type(reply) is {
            "n": IrReply, "o": IrReply, "e": WheelSpeeds, "r": WheelPositions, "b": Firmware,
            "d": Ack, "a": Ack,
        }[expect]  # fmt: skip


@given(
    values=st.lists(st.integers(0, robot.IR_MAX_READING), min_size=11, max_size=11),
    stamp=st.integers(0, protocol.TIMESTAMP_LIMIT),
)
def test_formatted_ir_replies_parse_back(values: list[int], stamp: int) -> None:
    assert protocol.parse_reply(protocol.format_reply("n", *values, stamp), "n") == IrReply(
        tuple(values), stamp
    )


def test_replies_are_formatted_with_cr_lf_and_the_tables_field_count() -> None:
    assert protocol.format_reply("E", 20000, -20000) == b"e,20000,-20000\r\n"
    assert protocol.format_reply("d") == b"d\r\n"
    assert protocol.format_reply("b", 2, 7) == b"b,2,7\r\n"
    with pytest.raises(ValueError, match="has 2 fields"):
        protocol.format_reply("e", 1)
    with pytest.raises(ValueError, match="unknown"):
        protocol.format_reply("q")


# --- robot side (what the simulator and the stand-in run) ----------------------------------------


def test_robot_side_takes_type_prefixes_signs_and_floats() -> None:
    parse = protocol.parse_command
    assert parse(b"D,l20000,l-20000\r") == Command("D", (20000, -20000))
    assert parse(b"D,-300,d300") == Command("D", (-300, 300))
    assert parse(b"D,+300, 5 ") == Command("D", (300, 5))
    assert parse(b"D,f1.4,f-2") == Command("D", (1, -2))  # floats rounded to the nearest
    assert parse(b"D,f2.5,f1e3") == Command("D", (2, 1000))  # half to even, exponents
    assert parse(b"A,1") == Command("A", (1,))
    assert parse(b"N") == Command("N", ())


@pytest.mark.parametrize(
    "line",
    [b"X", b"n", b"NN", b"D,1", b"D,1,2,3", b"D,a,b", b"D,d40000,0", b"D,fnan,0", b"D,finf,0",
     b"D,f,0", b"D,,", b"D,48001,0", b"D,l-48001,0", b"D,f48000.6,0", b"D,1.5,0", b"D,0x10,0",
     b"A,3", b"A,-1", b"A", b"N,1", b"B,0", b"\xff", b"", b"D,1" + b"0" * 30 + b",0"],
)  # fmt: skip
def test_unknown_or_malformed_commands_are_refused(line: bytes) -> None:
    with pytest.raises(CommandError) as raised:
        protocol.parse_command(line)
    assert raised.value.line == line


@pytest.mark.parametrize(
    ("line", "message"),
    [(b"D,48001,0", "argument 1 = 48001 outside [-48000, 48000]"),
     (b"D,0,l-48001", "argument 2 = -48001 outside [-48000, 48000]"),
     (b"D,d40000,0", "argument 1 = 40000 too wide for its prefix 'd' ([-32768, 32767])"),
     (b"A,3", "argument 1 = 3 outside")],
)  # fmt: skip
def test_an_argument_out_of_range_is_named_with_its_range(line: bytes, message: str) -> None:
    with pytest.raises(CommandError, match=re.escape(message)):
        protocol.parse_command(line)


@given(line=st.one_of(st.binary(max_size=200), _near_lines.map(bytes.upper)))
@example(line=b"D,f" + b"9" * 400 + b",0")
def test_any_bytes_give_a_command_or_a_command_error(line: bytes) -> None:
    try:
        command = protocol.parse_command(line)
    except CommandError:
        return
    spec = COMMANDS[command.letter]
    assert len(command.args) == spec.arity
    for value, (low, high) in zip(command.args, spec.args, strict=True):
        assert isinstance(value, int) and low <= value <= high


@given(left=st.integers(-48000, 48000), right=st.integers(-48000, 48000))
def test_speed_commands_parse_back_on_the_robot_side(left: int, right: int) -> None:
    assert protocol.parse_command(protocol.encode_set_speed(left, right)) == Command(
        "D", (left, right)
    )


# --- speed units ---------------------------------------------------------------------------------


def test_speed_factor_from_the_firmware_or_the_parameter() -> None:
    assert robot.units_per_m_s(2) == pytest.approx(144010.0)
    assert robot.units_per_m_s(3) == pytest.approx(218720.0)
    assert robot.units_per_m_s(3, override_per_mm_s=100.0) == 100000.0
    assert robot.units_per_m_s(None, override_per_mm_s=144.01) == pytest.approx(144010.0)
    with pytest.raises(ValueError, match="no firmware version"):
        robot.units_per_m_s(None)
    # The manual's figure: 20000 units are about 138.9 mm/s on the old firmware.
    assert robot.units_to_speed(20000, 144010.0) == pytest.approx(0.13888, abs=1e-5)
    assert robot.speed_to_units(0.1, 218720.0) == 21872
    assert robot.speed_to_units(-0.05, 218720.0) == -10936
    assert robot.speed_to_units(0.0834, 144010.0) == 12010  # 12010.43, rounded
    assert robot.speed_to_units(10.0, 218720.0) == robot.SPEED_MAX_UNITS
