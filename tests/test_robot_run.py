"""`make robot` (``python -m gpfrl_bringup.robot``): the real-robot graph against a scripted
Khepera III on a pseudo-terminal with a Bluetooth round trip."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from khepera3 import protocol
from tests.khepera_peer import SAMPLE_IR, KheperaPeer
from tests.policies import trained_khepera_policy


def _robot(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "gpfrl_bringup.robot", *args],
                          capture_output=True, text=True, timeout=timeout)  # fmt: skip


def test_the_robot_graph_drives_a_frozen_policy_within_the_limit_and_stops(
    tmp_path: Path,
) -> None:
    policy = tmp_path / "policy.npz"
    trained_khepera_policy(policy)
    before = policy.read_bytes()
    with KheperaPeer(link=tmp_path / "rfcomm0", latency=0.12) as peer:
        peer.ir = list(SAMPLE_IR)
        run = _robot("--port", peer.port, "--policy", str(policy), "--minutes", "0.25",
                     "--out", str(tmp_path / "run"))  # fmt: skip
        received = list(peer.received)
    assert run.returncode == 0, run.stdout + run.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    # frozen: the learner reports the policy's own 5 steps, no more
    assert summary["driver"]["connected"] == "true" and summary["steps"] == 5
    speeds = [protocol.parse_command(c).args for c in received if c[:2] == b"D,"]
    moving = [s for s in speeds if s != (0, 0)]
    assert moving, "the policy never drove"
    limit = round(0.05 * 218720.0)  # --max-wheel-speed 0.05 m/s, firmware 3.0 units
    assert max(max(abs(a), abs(b)) for a, b in moving) <= limit
    assert speeds[0] == (0, 0) and speeds[-1] == (0, 0)  # a stop first, and last
    assert policy.read_bytes() == before  # a frozen policy is never written
    assert list((tmp_path / "run" / "recording").glob("*.mcap"))


def test_the_robot_graph_refuses_a_missing_policy(tmp_path: Path) -> None:
    run = _robot("--port", str(tmp_path / "absent"), "--policy", str(tmp_path / "typo.npz"))
    assert run.returncode == 2
    assert "--policy" in run.stderr and "no such file" in run.stderr
