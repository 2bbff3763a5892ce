"""The driver's cycle without ROS or a port: a fake link and a fake clock.

What a user relies on: the watchdog stops the wheels ``command_timeout`` after the last
command; a lost link is retried after 0.1, 0.2, 0.4, ... s up to ``reconnect_max_interval``;
in lock-step each reading waits for its answer (and gets a stop when none comes), and an
answer to an earlier reading is refused; each reading and wheel speed is reported with the
time its request was sent; the wheels get ``D,0,0`` before the link closes; pipelined over a
slow link, the loop keeps ``rate_hz`` and each reading is reported one round trip after its
request.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import pytest

from khepera3.protocol import (
    Ack,
    Firmware,
    IrReply,
    Reply,
    WheelPositions,
    WheelSpeeds,
    WrongFieldCount,
)
from khepera_driver.client import InFlight, LinkDown, LinkTimeout
from khepera_driver.cycle import (
    FIRST_BACKOFF,
    POLL_PERIOD,
    SILENT_CYCLES_BEFORE_RECONNECT,
    DriverCycle,
)

IR = IrReply(tuple(range(100, 111)), 7)
V3 = 218720.0  # firmware 3 units per m/s


class Clock:
    """A clock the test moves by hand."""

    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now

    def advance(self, dt: float) -> None:
        self.now += dt


class FakeLink:
    """The link: every request is recorded as the command line it stands for."""

    def __init__(self, clock: Clock) -> None:
        self.clock = clock
        self.is_open = False
        self.present = True  # False: open() fails (the port is gone)
        self.silent = False  # True: every request times out
        self.garbage = False  # True: every reply is malformed
        self.broken = False  # True: every request finds the link down
        self.firmware_reply = Firmware(3, 0)
        self.sent: list[str] = []
        self.opened_at: list[float] = []
        self.round_trip = 0.0  # s each request takes (the clock moves on by it)
        self.sent_at = float("nan")
        # pipelined: a delay line; each reply is due round_trip after its request
        self.pipe: deque[InFlight] = deque()
        self.timeout = 0.25  # s, the request timeout of collect()

    def open(self) -> None:
        self.opened_at.append(self.clock())
        if not self.present:
            raise LinkDown("no such port")
        self.is_open = True

    def close(self) -> None:
        self.is_open = False
        self.pipe.clear()

    @property
    def in_flight(self) -> int:
        return len(self.pipe)

    def submit(self, command: bytes, expect: str) -> InFlight:
        assert self.is_open
        if self.broken:
            raise LinkDown("EIO")
        self.sent.append(command.decode().strip())
        request = InFlight(command, expect, self.clock())
        self.pipe.append(request)
        return request

    def collect(self, wait: float = 0.0) -> tuple[InFlight, Reply] | None:
        assert wait == 0.0 and self.is_open
        if not self.pipe:
            return None
        oldest = self.pipe[0]
        if self.silent or self.garbage:
            if self.clock() - oldest.sent_at < self.timeout:
                return None
            self.pipe.clear()
            raise LinkTimeout("no reply")
        if self.clock() - oldest.sent_at < self.round_trip:
            return None
        self.pipe.popleft()
        replies = {"n": IR, "e": WheelSpeeds(21872, -10936), "d": Ack("d"),
                   "r": WheelPositions(len(self.sent), -len(self.sent))}
        return oldest, replies[oldest.expect]

    def _request(self, line: str) -> None:
        assert self.is_open
        self.sent.append(line)
        sent_at = self.clock()
        self.clock.advance(self.round_trip)
        if self.broken:
            raise LinkDown("EIO")
        if self.silent:
            raise LinkTimeout("no reply")
        if self.garbage:
            raise WrongFieldCount("reply 'n' needs 12 fields, got 3", b"n,1,2")
        self.sent_at = sent_at

    def firmware(self) -> Firmware:
        self._request("B")
        return self.firmware_reply

    def read_ir(self) -> IrReply:
        self._request("N")
        return IR

    def read_speeds(self) -> WheelSpeeds:
        self._request("E")
        return WheelSpeeds(21872, -10936)

    def read_positions(self) -> WheelPositions:
        self._request("R")
        return WheelPositions(len(self.sent), -len(self.sent))

    def set_speeds(self, left: int, right: int) -> None:
        self._request(f"D,{left},{right}")

    def stop(self) -> bool:
        try:
            self.set_speeds(0, 0)
        except (LinkDown, LinkTimeout, WrongFieldCount):
            return False
        return True

    def send_stop(self) -> bool:
        """Written, not waited for: recorded as ``D,0,0!``."""
        assert self.is_open
        self.sent.append("D,0,0!")
        return not self.broken


@dataclass
class Events:
    """What the node would publish and log."""

    controller: bool = True
    speeds: list[tuple[float, float]] = field(default_factory=list)
    readings: list[IrReply] = field(default_factory=list)
    speeds_sent: list[float] = field(default_factory=list)  # when each request was sent
    readings_sent: list[float] = field(default_factory=list)
    positions: list[tuple[int, int, float]] = field(default_factory=list)  # and when sent
    received: list[float] = field(default_factory=list)  # reading_received: when sent
    infos: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    def publish_speeds(self, left: float, right: float, sent_at: float) -> None:
        self.speeds.append((left, right))
        self.speeds_sent.append(sent_at)

    def reading_received(self, ir: IrReply, sent_at: float) -> None:
        self.received.append(sent_at)

    def publish_positions(self, left: int, right: int, sent_at: float) -> None:
        self.positions.append((left, right, sent_at))

    def publish_ir(self, ir: IrReply, sent_at: float) -> int:
        self.readings.append(ir)
        self.readings_sent.append(sent_at)
        return round(sent_at * 1e9)  # the stamp (ns) a command answering it carries

    def controller_present(self) -> bool:
        return self.controller

    def log_info(self, message: str) -> None:
        self.infos.append(message)

    def log_warning(self, message: str) -> None:
        self.warnings.append(message)


@dataclass(frozen=True)
class Settings:
    port: str = "/dev/fake"
    command_timeout: float = 0.5
    max_wheel_speed: float = 0.2
    speed_factor: float = 0.0
    reconnect_max_interval: float = 2.0
    lockstep: bool = False
    rate_hz: float = 20.0
    max_in_flight: int = 1
    speeds_every: int = 1
    odometry: bool = False


def make(**settings: object) -> tuple[DriverCycle, FakeLink, Events, Clock]:
    clock = Clock()
    link, events = FakeLink(clock), Events()
    cycle = DriverCycle(link, Settings(**settings), events, clock)  # type: ignore[arg-type]
    cycle.step()  # connects: a stop first, then the firmware
    assert link.is_open and link.sent == ["D,0,0", "B"]
    link.sent.clear()
    return cycle, link, events, clock


def test_a_cycle_reads_reports_then_sends_the_command() -> None:
    cycle, link, events, clock = make()
    cycle.step()
    assert link.sent == ["N", "E", "D,0,0"]  # no command yet: a stop
    assert events.speeds == [pytest.approx((0.1, -0.05))] and events.readings == [IR]
    cycle.accept(0.05, 1.0, "test")  # scaled to max_wheel_speed (0.2), the turn kept
    clock.advance(0.05)
    cycle.step()
    assert link.sent[-1] == f"D,{round(0.01 * V3)},{round(0.2 * V3)}"
    assert cycle.counts["cycles"] == 2


def test_with_odometry_a_cycle_reads_the_positions_before_reporting_the_reading() -> None:
    cycle, link, events, clock = make(odometry=True)
    link.round_trip = 0.1
    order: list[str] = []
    events.publish_positions = lambda left, right, t: (  # type: ignore[method-assign]
        order.append("positions"), Events.publish_positions(events, left, right, t))
    events.publish_ir = lambda ir, t: (  # type: ignore[method-assign]
        order.append("reading"), Events.publish_ir(events, ir, t))[1]
    cycle.step()
    assert link.sent == ["N", "E", "R", "D,0,0"]
    assert order == ["positions", "reading"]  # the motion is known when the reading comes
    assert events.received == events.readings_sent  # but the reading was said to be in first
    sent_r = events.positions[0][2]
    assert events.positions[0][:2] == (3, -3)  # the fake's counts: requests so far
    assert sent_r > events.readings_sent[0]
    assert sent_r == pytest.approx(clock() - 2 * link.round_trip)  # R, then D


def test_with_odometry_pipelined_r_goes_with_every_e() -> None:
    cycle, link, events, clock = make(odometry=True, max_in_flight=12, speeds_every=2)
    link.round_trip = 0.12
    cycle.accept(0.1, 0.1, "test")
    run_for(cycle, clock, 3.0)
    assert link.sent.count("R") == link.sent.count("E") > 20
    assert len(events.positions) == len(events.speeds) == pytest.approx(
        len(events.readings) / 2, abs=1)
    assert cycle.counts["pipeline_full"] == 0


def test_the_watchdog_stops_the_wheels_after_command_timeout() -> None:
    cycle, link, events, clock = make(command_timeout=0.3)
    cycle.accept(0.1, 0.1, "test")
    sent = []
    for _ in range(10):  # 0 .. 0.45 s after the command
        cycle.step()
        sent.append(link.sent[-1])
        clock.advance(0.05)
    moving = f"D,{round(0.1 * V3)},{round(0.1 * V3)}"
    assert sent == [moving] * 7 + ["D,0,0"] * 3  # up to 0.3 s the command, then a stop
    assert cycle.counts["watchdog_stops"] == 1
    assert events.infos[-1] == "no wheel command for 0.3 s: stopping"
    cycle.accept(0.1, 0.1, "test")  # a new command: the wheels move again
    cycle.step()
    assert link.sent[-1] == moving


def test_refused_commands_do_not_reach_the_robot_nor_refresh_the_watchdog() -> None:
    cycle, link, events, clock = make(command_timeout=0.3)
    cycle.accept(0.1, 0.1, "test")
    clock.advance(0.2)
    cycle.accept(float("nan"), 0.1, "wheel_cmd")
    cycle.reject("wheel_cmd", "needs [left, right], got 1 values")
    assert cycle.counts["rejected_commands"] == 2
    assert events.warnings == [
        "wheel_cmd: refused non-finite wheel command [nan, 0.1]"
    ]  # throttled
    clock.advance(0.15)  # 0.35 s after the last good command
    cycle.step()
    assert link.sent[-1] == "D,0,0"


def test_reconnection_waits_double_each_time_up_to_the_maximum() -> None:
    cycle, link, events, clock = make(reconnect_max_interval=1.0)
    link.present = False
    link.broken = True
    link.opened_at.clear()
    start = clock()
    cycle.step()  # the request finds the link down: closed, first retry after 0.1 s
    assert not link.is_open and "lost (EIO)" in events.warnings[-1]
    for _ in range(500):  # 5 s in steps of 10 ms
        clock.advance(0.01)
        cycle.step()
    gaps = [b - a for a, b in zip([start, *link.opened_at], link.opened_at, strict=False)]
    assert gaps == pytest.approx([0.1, 0.2, 0.4, 0.8, 1.0, 1.0, 1.0], abs=0.011)
    # Back: the next failure starts again at the first back-off.
    link.present, link.broken = True, False
    for _ in range(110):
        clock.advance(0.01)
        cycle.step()
    assert link.is_open and cycle.counts["connects"] == 2 and cycle.backoff == FIRST_BACKOFF


def test_a_silent_link_is_closed_after_three_cycles() -> None:
    cycle, link, _, _ = make()
    link.silent = True
    for _ in range(SILENT_CYCLES_BEFORE_RECONNECT - 1):
        cycle.step()
    assert link.is_open
    cycle.step()
    assert not link.is_open and "no reply in 3 cycles" in cycle.last_error


@pytest.mark.parametrize("fault", ["silent", "garbage"])
def test_a_link_given_up_on_gets_a_stop_first_and_again_when_it_returns(fault: str) -> None:
    """Never blind: the robot keeps no speed the cycle no longer supervises."""
    cycle, link, _, clock = make()
    cycle.accept(0.1, 0.1, "test")
    cycle.step()
    assert link.sent[-1] == "D,21872,21872"  # moving
    setattr(link, fault, True)
    link.sent.clear()
    steps = 0
    while link.is_open:
        cycle.step()
        steps += 1
    assert steps == SILENT_CYCLES_BEFORE_RECONNECT
    assert link.sent[-1] == "D,0,0!"  # written before the close, no reply awaited
    # reconnecting to a link that still fails: each attempt starts with a stop, and a link
    # given up on while connecting gets one too
    link.sent.clear()
    for _ in range(30):
        clock.advance(0.1)
        cycle.step()
    attempts = [i for i, line in enumerate(link.sent) if line == "B"]
    assert attempts and all(link.sent[i - 1] == "D,0,0" for i in attempts), link.sent
    assert link.sent[-1] == "D,0,0!" and not link.is_open
    # it answers again: the reopened link's first command is a stop
    setattr(link, fault, False)
    link.sent.clear()
    while not link.is_open:
        clock.advance(0.1)
        cycle.step()
    assert link.sent == ["D,0,0", "B"]


def test_a_link_without_firmware_reply_needs_the_speed_factor() -> None:
    clock = Clock()
    link, events = FakeLink(clock), Events()
    link.firmware = lambda: (_ for _ in ()).throw(WrongFieldCount("b,1"))  # type: ignore[method-assign]
    cycle = DriverCycle(link, Settings(), events, clock)  # type: ignore[arg-type]
    cycle.step()
    assert not link.is_open and "connecting" in cycle.last_error
    cycle = DriverCycle(link, Settings(speed_factor=100.0), events, clock)  # type: ignore[arg-type]
    cycle.step()
    assert link.is_open and cycle.units_per_m_s == 100000.0 and cycle.firmware is None


def test_lockstep_waits_for_a_controller_then_for_each_answer() -> None:
    cycle, link, events, clock = make(lockstep=True, command_timeout=0.5)
    events.controller = False
    cycle.step()
    assert link.sent == [] and "waiting for a publisher" in events.infos[-1]
    events.controller = True
    cycle.step()
    assert link.sent == ["N", "E"]  # the reading, no D: it waits for the answer
    for _ in range(5):
        clock.advance(0.05)
        cycle.step()
    assert link.sent == ["N", "E"]  # no new reading while the answer is due
    cycle.accept(0.01, -0.01, "wheel_cmd")  # the answer: sent at once
    assert link.sent[-1] == f"D,{round(0.01 * V3)},{round(-0.01 * V3)}"
    cycle.step()
    assert link.sent[-2:] == ["N", "E"]
    assert cycle.counts["lockstep_timeouts"] == 0


def test_each_report_carries_the_time_its_request_was_sent() -> None:
    cycle, link, events, clock = make()
    link.round_trip = 0.12  # Bluetooth
    start = clock()
    cycle.step()  # N at start, E at start + 0.12, D at start + 0.24
    assert link.sent == ["N", "E", "D,0,0"]
    assert events.readings_sent == [start]
    assert events.speeds_sent == [pytest.approx(start + 0.12)]
    clock.advance(0.05)
    cycle.step()
    assert events.readings_sent[-1] == pytest.approx(start + 0.41)


def test_lockstep_refuses_an_answer_to_another_reading() -> None:
    """A command names the reading it answers by its stamp: one naming an earlier reading
    (late: its reading was given up on) is stale, refused, and never sent; an unstamped
    command answers whichever reading awaits one."""
    cycle, link, events, clock = make(lockstep=True, command_timeout=0.3)
    cycle.step()
    first = round(events.readings_sent[-1] * 1e9)
    clock.advance(0.31)
    cycle.step()  # no answer in time: a stop, then the next reading
    assert link.sent == ["N", "E", "D,0,0", "N", "E"]
    second = round(events.readings_sent[-1] * 1e9)
    cycle.accept(0.1, 0.1, "wheel_cmd", answers=first)  # the first reading's, too late
    assert link.sent[-1] == "E" and cycle.counts["stale_commands"] == 1
    assert "earlier reading" in events.warnings[-1]
    cycle.accept(0.01, 0.01, "wheel_cmd", answers=second)  # the awaited reading's
    assert link.sent[-1] == f"D,{round(0.01 * V3)},{round(0.01 * V3)}"
    cycle.accept(0.02, 0.02, "wheel_cmd", answers=second)  # answered already: none awaited
    assert cycle.counts["stale_commands"] == 2
    cycle.step()
    cycle.accept(0.03, 0.03, "cmd_vel")  # unstamped: answers the reading awaiting one
    assert link.sent[-3:] == ["N", "E", f"D,{round(0.03 * V3)},{round(0.03 * V3)}"]


def test_lockstep_sends_a_stop_when_no_answer_comes_within_command_timeout() -> None:
    cycle, link, events, clock = make(lockstep=True, command_timeout=0.3)
    cycle.accept(0.1, 0.1, "wheel_cmd")  # an old command, not an answer
    cycle.step()
    assert link.sent == ["N", "E"]
    clock.advance(0.3)
    cycle.step()
    assert link.sent == ["N", "E"]  # at the timeout: still waiting
    clock.advance(0.01)
    cycle.step()  # past it: a stop, then the next reading in the same cycle
    assert link.sent == ["N", "E", "D,0,0", "N", "E"]
    assert cycle.counts["lockstep_timeouts"] == 1
    assert "no command within 0.3 s" in events.warnings[-1]


def test_close_stops_the_wheels_then_closes_the_link() -> None:
    cycle, link, events, _ = make()
    cycle.accept(0.1, 0.1, "test")
    cycle.step()
    cycle.close()
    assert link.sent[-1] == "D,0,0" and not link.is_open
    assert events.infos[-1] == "wheels stopped; closing the port"
    cycle.step()  # nothing after close
    cycle.accept(0.1, 0.1, "test")
    assert link.sent[-1] == "D,0,0" and not link.is_open and link.opened_at == [1000.0]


def test_a_command_answering_a_reading_is_not_sent_after_close() -> None:
    cycle, link, _, _ = make(lockstep=True)
    cycle.step()  # a reading, awaiting its command
    assert link.sent == ["N", "E"]
    cycle.close()
    cycle.accept(0.1, 0.1, "test")  # the answer, too late
    assert link.sent == ["N", "E", "D,0,0"] and not link.is_open


def test_close_says_when_the_stop_was_not_confirmed() -> None:
    cycle, link, events, _ = make()
    link.silent = True
    cycle.close()
    assert events.warnings[-1] == "could not confirm the stop before closing the port"
    assert not link.is_open


def test_loop_rate_over_the_last_two_seconds() -> None:
    cycle, _, _, clock = make()
    assert cycle.loop_rate() == 0.0
    for _ in range(50):
        cycle.step()
        clock.advance(0.05)
    assert cycle.loop_rate() == pytest.approx(20.0)
    clock.advance(2.5)
    assert cycle.loop_rate() == 0.0  # stalled


def test_a_port_that_cannot_be_opened_is_said_every_10_s_with_the_usual_causes() -> None:
    clock = Clock()
    link, events = FakeLink(clock), Events()
    link.present = False
    cycle = DriverCycle(link, Settings(), events, clock)  # type: ignore[arg-type]
    for _ in range(2500):  # 25 s
        cycle.step()
        clock.advance(0.01)
    said = [w for w in events.warnings if w.startswith("cannot open /dev/fake")]
    assert len(said) == 3, events.warnings  # at 0, 10 and 20 s
    assert "attempt 1," in said[0] and "rfcomm bind" in said[0] and "dialout" in said[0]
    attempts = [int(w.split("attempt ")[1].split(",")[0]) for w in said]
    assert attempts[0] < attempts[1] < attempts[2]
    # it opens but the robot is silent: said so, not "cannot open"
    link.present, link.silent = True, True
    events.warnings.clear()
    for _ in range(300):
        cycle.step()
        clock.advance(0.01)
    assert events.warnings and "opened but the robot does not answer" in events.warnings[0]


def run_for(cycle: DriverCycle, clock: Clock, seconds: float) -> None:
    """Step every POLL_PERIOD for ``seconds``, as the node does when pipelined."""
    for _ in range(round(seconds / POLL_PERIOD)):
        clock.advance(POLL_PERIOD)
        cycle.step()


@pytest.mark.parametrize("round_trip", [0.05, 0.12, 0.15])
def test_pipelined_the_loop_keeps_its_rate_and_readings_are_one_round_trip_old(
    round_trip: float,
) -> None:
    """At 120 ms round trips stop-and-wait runs 2.8 cycles/s of 20; with up to 12 requests in
    flight every cycle's N, E and D go out on time and each reading comes one round trip after
    its request (read within one poll period)."""
    cycle, link, events, clock = make(max_in_flight=12)
    link.round_trip = round_trip
    cycle.accept(0.1, 0.1, "test")
    start = clock()
    reported: list[float] = []  # when each reading was reported

    def publish_ir(ir: IrReply, sent_at: float) -> int:
        reported.append(clock())
        return Events.publish_ir(events, ir, sent_at)

    events.publish_ir = publish_ir  # type: ignore[method-assign]
    run_for(cycle, clock, 10.0)
    assert len(events.readings) == pytest.approx(20 * (10.0 - round_trip), abs=2)
    assert cycle.loop_rate() == pytest.approx(20.0, rel=0.02)
    ages = [t - sent for t, sent in zip(reported, events.readings_sent, strict=True)]
    assert min(ages) >= round_trip and max(ages) <= round_trip + POLL_PERIOD + 1e-9
    assert events.readings_sent[0] == pytest.approx(start + POLL_PERIOD)  # the first cycle
    assert len(events.speeds) == len(events.readings)  # speeds_every 1: E every cycle
    assert cycle.counts["pipeline_full"] == 0 and link.in_flight <= 12


def test_stop_and_wait_over_the_same_link_runs_far_below_the_rate() -> None:
    """The baseline pipelining is measured against: N, E and D one after the other."""
    cycle, link, _events, _clock = make()
    link.round_trip = 0.12
    for _ in range(40):  # the node's timer fires at rate_hz; each step takes 3 round trips
        cycle.step()
    assert cycle.loop_rate() == pytest.approx(1 / 0.36, rel=0.01)


def test_pipelined_commands_go_out_at_once_and_the_watchdog_still_stops() -> None:
    cycle, link, _events, clock = make(max_in_flight=12, command_timeout=0.3)
    link.round_trip = 0.12
    run_for(cycle, clock, 0.22)  # cycles at 0, 0.05, ..., 0.2 s
    link.sent.clear()
    cycle.accept(0.1, 0.1, "test")  # sent at once, not at the next cycle
    moving = f"D,{round(0.1 * V3)},{round(0.1 * V3)}"
    assert link.sent == [moving]
    run_for(cycle, clock, 0.05)  # the next cycle: no second D, its command went out
    assert link.sent == [moving, "N", "E"]
    run_for(cycle, clock, 0.5)  # no command since: D every cycle, a stop after 0.3 s
    d = [c for c in link.sent if c.startswith("D")]
    assert d[:6] == [moving] * 6 and set(d[6:]) == {"D,0,0"} and len(d) == 11
    assert cycle.counts["watchdog_stops"] == 1


def test_pipelined_speeds_every_and_a_full_pipeline() -> None:
    """speeds_every 3 reads E every third cycle; with room for 2 requests at 150 ms round
    trips the D goes first and N or E are skipped (counted), never the command."""
    cycle, link, events, clock = make(max_in_flight=8, speeds_every=3)
    link.round_trip = 0.05
    run_for(cycle, clock, 3.0)
    assert len(events.speeds) == pytest.approx(len(events.readings) / 3, abs=1)
    cycle, link, events, clock = make(max_in_flight=2)
    link.round_trip = 0.15
    cycle.accept(0.1, 0.1, "test")
    run_for(cycle, clock, 3.0)
    d = [c for c in link.sent if c.startswith("D")]
    assert cycle.counts["pipeline_full"] > 0 and link.in_flight <= 2
    assert len(events.readings) < 0.5 * 20 * 3  # the limit caps the rate
    assert len(d) >= len(events.readings)  # the command has priority


@pytest.mark.parametrize("fault", ["silent", "garbage", "broken"])
def test_pipelined_a_failing_link_is_closed_with_a_stop_first(fault: str) -> None:
    """Three failed replies in a row (each given up on after the request timeout, 0.25 s)
    close the link, a port that fails closes it at the next write: a stop written first."""
    cycle, link, events, clock = make(max_in_flight=12)
    link.round_trip = 0.12
    cycle.accept(0.1, 0.1, "test")
    run_for(cycle, clock, 0.5)
    assert len(events.readings) > 0
    setattr(link, fault, True)
    link.sent.clear()
    start = clock()
    while link.is_open and clock() - start < 5.0:
        run_for(cycle, clock, POLL_PERIOD)
    assert not link.is_open and link.sent[-1] == "D,0,0!"  # written before the port closed
    bound = 0.05 if fault == "broken" else SILENT_CYCLES_BEFORE_RECONNECT * (0.25 + 0.05)
    assert clock() - start <= bound + 1e-9
    assert "lost" in events.warnings[-1]
