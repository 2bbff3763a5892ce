"""The simulated robot's end of the serial link: what each command returns for a
:class:`KheperaSim` (pure: bytes in, bytes out, no I/O).

Framing, command parsing and the ``$`` answer to a rejected command are the robot side of
:mod:`khepera3` (:class:`khepera3.framing.RobotSide`), the same as the test stand-in's; the
rules (``d`` / ``l`` / ``f`` prefixes, ranges) are in ``docs/khepera3.md``. The time stamp
of ``N`` / ``O`` is the simulated time in milliseconds since the simulator started, modulo
2^32.
"""

from __future__ import annotations

from collections.abc import Callable

from gpfrl_sim.khepera.robot_sim import KheperaSim
from khepera3.framing import RobotSide
from khepera3.protocol import ERROR_REPLY, Command, format_reply

__all__ = ["ERROR_REPLY", "ProtocolServer"]


class ProtocolServer(RobotSide):
    """Answers command lines for one :class:`KheperaSim`.

    ``before_sensing`` is called before ``N`` is answered (the node uses it to advance one
    control period per request). :attr:`pose_at_positions` is the true pose (x, y, yaw) when
    the last ``R`` was answered: the pose that odometry from those counts estimates.
    """

    def __init__(
        self, sim: KheperaSim, version: int = 2, revision: int = 0,
        before_sensing: Callable[[], None] | None = None,
    ) -> None:  # fmt: skip
        super().__init__()
        self.sim = sim
        self.version, self.revision = version, revision
        self.before_sensing = before_sensing
        self.pose_at_positions: tuple[float, float, float] | None = None

    def _stamp(self) -> int:
        return round(self.sim.time * 1000.0) % 2**32

    def answer(self, command: Command) -> bytes:
        sim, letter, args = self.sim, command.letter, command.args
        if letter == "N":
            if self.before_sensing is not None:
                self.before_sensing()
            return format_reply("n", *sim.sense(), self._stamp())
        if letter == "O":
            return format_reply("o", *sim.ambient(), self._stamp())
        if letter == "D":
            sim.set_speeds(args[0], args[1])
        elif letter == "E":
            return format_reply("e", *sim.wheel_speeds())
        elif letter == "B":
            return format_reply("b", self.version, self.revision)
        elif letter == "A":
            sim.set_braitenberg(args[0])
        elif letter == "R":
            x, y, yaw = (float(v) for v in sim.pose)
            self.pose_at_positions = (x, y, yaw)
            return format_reply("r", *sim.encoder_counts())
        return format_reply(letter)  # D, A: acknowledged
