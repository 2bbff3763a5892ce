"""The K-Team Khepera III without ROS: its facts (:mod:`khepera3.robot`), its serial protocol
on both sides (:mod:`khepera3.protocol`) and the line framing (:mod:`khepera3.framing`).

Documented in ``docs/khepera3.md``.
"""

from khepera3.protocol import CommandError, ProtocolError, ReplyError

__all__ = ["CommandError", "ProtocolError", "ReplyError"]
