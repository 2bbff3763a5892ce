"""End to end: the whole Khepera graph (simulator on a pseudo-terminal, the real driver, the
learning node, the recorder) learns to avoid obstacles and keeps travelling; the recording
opens and every message in it decodes.

The driver runs in lock-step with the learner and the simulator advances one control period
per reading, so the run is a function of its seed: the figures below do not depend on the
machine's load (benchmarks.khepera_learning measures the same learner over many seeds)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

MINUTES = 5.0


@pytest.fixture(scope="module")
def demo_run(ros_workspace: Path, ros_isolation: object, tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("khepera_demo")
    proc = subprocess.run(
        [sys.executable, "-m", "gpfrl_bringup.khepera_demo", "--minutes", str(MINUTES),
         "--seed", "0", "--out", str(out)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    logs = "\n".join(f"--- {p.name} ---\n{p.read_text()}" for p in sorted(out.glob("logs/*.log")))
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr}\n{logs}"
    return out, json.loads((out / "summary.json").read_text())


def test_the_learned_robot_stops_colliding_and_travels(demo_run) -> None:
    out, s = demo_run
    assert s["sim_seconds"] >= MINUTES * 60.0
    per_minute = s["collisions_per_minute"]
    assert len(per_minute) == MINUTES
    assert s["collisions_first_minute"] >= 1, s  # it had something to learn
    assert 3 * s["collisions_last_minute"] <= s["collisions_first_minute"], s  # fell 3x
    # travels: not standing still, spinning (no translation) or rocking (no forward progress)
    assert s["distance_m"] >= 3.0, s
    assert s["forward_m"] >= 0.5 * s["distance_m"], s
    assert sum(d >= 0.5 for d in s["distance_per_minute"]) >= 2, s  # moving most of the time
    assert (out / "khepera_demo.png").stat().st_size > 0


def test_the_policy_is_saved_and_loads(demo_run) -> None:
    from gpfrl_core import GPFRL

    out, summary = demo_run
    learner = GPFRL.load(out / "policy.npz")
    readings = summary["sim_seconds"] / 0.05
    # lock-step: one learning step per reading, none lost (a few more came while stopping)
    assert readings - 1 <= learner.steps <= 1.05 * readings


def test_the_recording_opens_and_every_message_decodes(demo_run) -> None:
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message

    from gpfrl_bringup.recorder import message_class

    out, _ = demo_run
    files = sorted((out / "recording").glob("*.mcap"))
    assert files
    counts: dict[str, int] = {}
    for path in files:
        with path.open("rb") as f:
            reader = make_reader(f)
            assert reader.get_header().profile == "ros2"
            for schema, channel, message in reader.iter_messages():
                deserialize_message(message.data, message_class(schema.name))
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
    for topic in ("/ir/proximity", "/wheel_cmd", "/sim/pose", "/gpfrl/probabilities"):
        assert counts.get(topic, 0) >= 100, counts
