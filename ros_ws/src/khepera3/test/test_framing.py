"""The one line framer (client, simulator, stand-in) and the robot's end of the link."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from khepera3.framing import MAX_LINE, LineFramer, RobotSide
from khepera3.protocol import ERROR_REPLY, Command, format_reply


def test_lines_end_at_cr_lf_or_both_and_empty_lines_are_skipped() -> None:
    framer = LineFramer()
    assert framer.feed(b"B\r\nD,1") == [b"B"]
    assert framer.pending == b"D,1"
    assert framer.feed(b",2\rE\n\n\r\nN") == [b"D,1,2", b"E"]
    assert framer.next_line() is None and framer.pending == b"N"
    assert framer.clear() == b"N" and framer.pending == b""


def test_an_overlong_partial_line_is_dropped_and_counted() -> None:
    framer = LineFramer()
    assert framer.push(b"Q" * MAX_LINE) == 0  # at the limit: kept
    assert framer.push(b"QQ") == MAX_LINE + 2
    assert (framer.overflows, framer.dropped, framer.pending) == (1, MAX_LINE + 2, b"")
    # The complete lines before it survive; framing resumes after it.
    assert framer.feed(b"E\n" + b"x" * 300) == [b"E"]
    assert framer.feed(b"N\n") == [b"N"]
    assert framer.overflows == 2


_line = st.binary(min_size=1, max_size=40).filter(lambda b: b"\r" not in b and b"\n" not in b)


@given(
    lines=st.lists(_line, max_size=10),
    ending=st.sampled_from([b"\n", b"\r", b"\r\n"]),
    cuts=st.lists(st.integers(0, 500), max_size=8),
)
def test_lines_come_out_whole_however_the_bytes_are_cut(
    lines: list[bytes], ending: bytes, cuts: list[int]
) -> None:
    stream = b"".join(line + ending for line in lines)
    framer = LineFramer()
    out: list[bytes] = []
    start = 0
    for cut in [*sorted(c % (len(stream) + 1) for c in cuts), len(stream)]:
        out += framer.feed(stream[start:cut])
        start = cut
    assert out == lines and framer.overflows == 0


class Echo(RobotSide):
    """Answers ``E`` with the last ``D``, acknowledges the rest."""

    def __init__(self) -> None:
        super().__init__()
        self.wheels = (0, 0)

    def answer(self, command: Command) -> bytes:
        if command.letter == "D":
            self.wheels = (command.args[0], command.args[1])
        if command.letter == "E":
            return format_reply("e", *self.wheels)
        return format_reply(command.letter) if command.letter in "DA" else ERROR_REPLY


def test_the_robot_side_answers_each_line_and_refuses_bad_ones_with_dollar() -> None:
    robot = Echo()
    assert robot.feed(b"D,f100.4,l-7\nE\r\n") == [b"d\r\n", b"e,100,-7\r\n"]
    assert robot.feed(b"D,99999,0\nX\nE\n") == [ERROR_REPLY, ERROR_REPLY, b"e,100,-7\r\n"]
    assert robot.feed(b"Q" * 300) == [ERROR_REPLY]  # no terminator for too long
    assert (robot.handled, robot.errors) == (5, 3)
    exchanges = robot.exchanges(b"A,2\nE\n")
    assert next(exchanges) == (b"A,2", b"a\r\n")  # handled one at a time, on demand
    assert robot.handled == 6
    assert list(exchanges) == [(b"E", b"e,100,-7\r\n")]
