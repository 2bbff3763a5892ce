"""The driver's tests' robot: a scripted Khepera III on a real pseudo-terminal."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.khepera_peer import SAMPLE_IR, KheperaPeer


@pytest.fixture
def peer(tmp_path: Path) -> Iterator[KheperaPeer]:
    """The stand-in behind ``tmp_path / "rfcomm0"``, answering ``N`` with ``SAMPLE_IR``."""
    with KheperaPeer(link=tmp_path / "rfcomm0") as robot:
        robot.ir = list(SAMPLE_IR)
        yield robot
