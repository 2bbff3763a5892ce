"""A node for the tests of :func:`gpfrl_ros.run`: it declares parameters, spins, and on close
appends ``closed`` to ``marker`` and returns ``close_code``."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from rclpy.node import Node

from gpfrl_ros import declare, param, run


@dataclass(frozen=True)
class Settings:
    marker: str = param("", "file that close() appends to")
    close_code: int = param(0, "what close() returns", minimum=0)
    rate_hz: float = param(10.0, "a rate", above=0.0)


class NodeUnderTest(Node):
    def __init__(self) -> None:
        super().__init__("node_under_test")
        self.settings = declare(self, Settings)
        self.get_logger().info("spinning")

    def close(self) -> int:
        if self.settings.marker:
            with Path(self.settings.marker).open("a") as f:
                f.write("closed\n")
        return self.settings.close_code


if __name__ == "__main__":
    sys.exit(run("node_under_test", NodeUnderTest))
