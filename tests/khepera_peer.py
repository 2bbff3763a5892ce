"""A small scripted Khepera III stand-in on a real pseudo-terminal, for tests and benchmarks.

    with KheperaPeer(link=tmp_path / "rfcomm0") as peer:   # port path: str(peer.link)
        peer.ir = [...]                                     # what ``N`` answers
        ...
        peer.received                                        # every command line, in order

A thread answers the protocol (``N``, ``O``, ``E``, ``D``, ``B``, ``A``, ``R``) on the master
side of a pty, with the simulator's framer and command parser (:class:`khepera3.framing.
RobotSide`: a command they reject gets ``$``); the driver opens the slave (through the
``link`` symlink when one is given). ``script`` can replace any answer with arbitrary bytes
(junk, partial lines, silence); ``vanish()`` closes the pty and removes the link (the port
disappears, as ``/dev/rfcomm0`` does when Bluetooth drops), ``reappear()`` opens a new pty
under the same link. ``latency`` (+ a uniform ``jitter``) makes the link a delay line, as a
Bluetooth one is: each reply is due that long after its command arrived, while later commands
are already on their way (so pipelined requests overlap); replies leave in the order of the
commands. With ``baud`` each reply also waits for the time the command and its reply take on
a real 8N1 line (one byte after the other: replies do not overlap on the wire).
"""

from __future__ import annotations

import contextlib
import math
import os
import random
import select
import threading
import time
import tty
from collections import deque
from collections.abc import Callable
from pathlib import Path

from khepera3.framing import RobotSide
from khepera3.protocol import Command, format_reply

#: ``script(command_line) -> bytes | None``: the bytes to send instead of the normal answer
#: (``b""`` for silence), or None for the normal answer.
Script = Callable[[bytes], bytes | None]

#: A proximity reading for tests: near and far, the 12-bit maximum 4095, zero.
SAMPLE_IR = [3983, 10, 0, 420, 1093, 4095, 7, 800, 12, 301, 302]


class KheperaPeer(RobotSide):
    """The robot's side of a pseudo-terminal, answering in a background thread."""

    def __init__(
        self,
        link: Path | None = None,
        firmware: tuple[int, int] = (3, 0),
        baud: int | None = None,
        latency: float = 0.0,
        jitter: float = 0.0,
        seed: int = 0,
    ) -> None:
        super().__init__()
        self.link = link
        self.firmware = firmware
        self.baud = baud
        self.latency = latency
        self.jitter = jitter
        self._rng = random.Random(seed)
        self.ir: list[int] = [0] * 11
        self.timestamp = 0
        self.speeds: tuple[int, int] | None = None  # None: report the last D command
        self.wheels = (0, 0)  # the last D command
        self.positions = (0, 0)  # the encoder counts an R reports
        self.received: list[bytes] = []  # every command line, without its terminator
        self.received_at: list[float] = []  # time.monotonic() when each line arrived
        self.script: Script | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._master = -1
        self._slave = -1
        self.slave_name = ""
        self._open_pty()
        self._thread = threading.Thread(target=self._run, name="khepera-peer", daemon=True)
        self._thread.start()

    # --- the pty -------------------------------------------------------------------------

    @property
    def port(self) -> str:
        """What the driver's ``port`` parameter should be."""
        return str(self.link) if self.link is not None else self.slave_name

    def _open_pty(self) -> None:
        master, slave = os.openpty()
        tty.setraw(slave)  # no echo, no line discipline until the driver configures it
        self.slave_name = os.ttyname(slave)
        with self._lock:
            self._master, self._slave = master, slave
        if self.link is not None:
            tmp = self.link.with_name(self.link.name + ".new")
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
            tmp.symlink_to(self.slave_name)
            tmp.replace(self.link)

    def vanish(self) -> None:
        """Close the pty (the driver's reads fail) and remove the link."""
        if self.link is not None:
            with contextlib.suppress(FileNotFoundError):
                self.link.unlink()
        with self._lock:
            master, slave, self._master, self._slave = self._master, self._slave, -1, -1
        for fd in (master, slave):
            if fd >= 0:
                os.close(fd)

    def reappear(self) -> None:
        """A new pty under the same link."""
        self._open_pty()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.vanish()

    def __enter__(self) -> KheperaPeer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- answering -----------------------------------------------------------------------

    def commands(self, letter: str) -> list[bytes]:
        """The command lines received that start with ``letter``."""
        with self._lock:
            return [c for c in self.received if c[:1] == letter.encode()]

    def longest_blind(self, start: float, end: float) -> float:
        """The longest time within [start, end] that the robot drove unsupervised: its last
        ``D`` was a non-zero speed and no ``D`` came after it (the end counts as one)."""
        with self._lock:
            timed = list(zip(self.received_at, self.received, strict=True))
        moving_since: float | None = None
        longest = 0.0
        for t, line in timed:
            if t > end or line[:2] != b"D,":
                continue
            if moving_since is not None and t >= start:
                longest = max(longest, t - max(moving_since, start))
            moving = line.split(b",")[1:] != [b"0", b"0"]
            moving_since = t if moving else None
        if moving_since is not None:
            longest = max(longest, end - max(moving_since, start))
        return longest

    def answer(self, command: Command) -> bytes:
        """The normal reply to a parsed command."""
        if command.letter == "N":
            self.timestamp += 1
            return format_reply("n", *self.ir, self.timestamp)
        if command.letter == "O":
            return format_reply("o", *[50] * 11, self.timestamp)
        if command.letter == "D":
            self.wheels = (command.args[0], command.args[1])
        if command.letter == "E":
            return format_reply("e", *(self.speeds if self.speeds is not None else self.wheels))
        if command.letter == "B":
            return format_reply("b", *self.firmware)
        if command.letter == "R":
            return format_reply("r", *self.positions)
        return format_reply(command.letter)  # D, A: acknowledged

    def handle(self, line: bytes) -> bytes:
        """Record the line; the script's answer, or the normal one."""
        with self._lock:
            self.received.append(line)
            self.received_at.append(time.monotonic())
        script = self.script
        if script is not None:
            scripted = script(line)
            if scripted is not None:
                return scripted
        return super().handle(line)

    def _run(self) -> None:
        due: deque[tuple[float, bytes]] = deque()  # (time.monotonic() to send, reply), in order
        while not self._stop.is_set():
            master = self._master
            if master < 0:
                self.framer.clear()
                due.clear()  # what was on its way is lost with the link
                time.sleep(0.005)
                continue
            wait = 0.02 if not due else min(0.02, max(0.0, due[0][0] - time.monotonic()))
            try:
                ready, _, _ = select.select([master], [], [], wait)
                data = os.read(master, 4096) if ready else b""
            except OSError:  # closed by vanish(), or nobody holds the slave side
                time.sleep(0.005)
                continue
            arrived = time.monotonic()
            for line, reply in self.exchanges(data):
                at = arrived + self.latency + self.jitter * self._rng.random()
                wire = (len(line) + 1 + len(reply)) * 10 / self.baud if self.baud else 0.0
                at = max(at, due[-1][0] if due else -math.inf) + wire
                due.append((at, reply))
            while due and due[0][0] <= time.monotonic() and master == self._master:
                reply = due.popleft()[1]
                if reply:
                    with contextlib.suppress(OSError):
                        os.write(master, reply)
