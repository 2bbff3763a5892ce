"""End to end: `make demo` (gpfrl_bringup.khepera_demo). The whole Khepera graph (simulator on
a pseudo-terminal, the real driver, the learning node, the recorder: the nodes and parameters
of gpfrl_bringup.graphs.khepera_sim) learns to avoid obstacles and keeps travelling; the
recording opens and every message in it decodes. The plant graphs (--task cartpole|dc_motor)
run, stop on their criterion and leave their results; the cart-pole graph takes the steps of
the cart-pole benchmark's run for the same seed and settings.

The driver runs in lock-step with the learner and the simulator advances one control period
per reading, so the run is a function of its seed: the figures below do not depend on the
machine's load (benchmarks.khepera_learning measures the same learner over many seeds)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from gpfrl_bringup import graphs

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


def _node_parameters(out: Path, name: str) -> dict:
    return yaml.safe_load((out / "params" / f"{name}.yaml").read_text())["/**"]["ros__parameters"]


def test_the_demo_runs_the_simulated_graph(demo_run) -> None:
    """Every node of the graph ran (its log), with the graph's parameters for the demo's
    options: what `ros2 launch gpfrl_bringup khepera_sim.launch.py` starts."""
    out, _ = demo_run
    nodes = graphs.khepera_sim().resolve(
        port_link=str(out.resolve() / "khepera3.pty"),
        seed=0,
        policy_file=str(out.resolve() / "policy.npz"),
        output=str(out.resolve() / "recording"),
    )
    assert {n.name for n in nodes} == {
        "khepera_sim",
        "khepera_driver",
        "gpfrl_node",
        "mcap_recorder",
    }
    assert {p.stem for p in (out / "logs").glob("*.log")} == {n.name for n in nodes}
    for n in nodes:
        assert _node_parameters(out, n.name) == dict(n.parameters), n.name


def test_the_learned_robot_stops_colliding_and_travels(demo_run) -> None:
    out, s = demo_run
    assert s["sim_seconds"] >= MINUTES * 60.0
    assert s["figures_from"] == "recording"  # whole, whatever the machine's load
    per_minute = s["collisions_per_minute"]
    assert len(per_minute) == MINUTES
    # issue 14's goal: collisions fall 3x from the first minute to the last (or none in both)
    assert 3 * s["collisions_last_minute"] <= s["collisions_first_minute"], s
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
    # it learned: near obstacles the learner was punished, and the rule table moved there
    # (the shipped learner starts at 0 plus its declared prior)
    fresh = GPFRL(learner.config)
    assert np.abs(learner.w - fresh.w).max() > 1.0
    assert (learner.w < fresh.w - 1.0).any()


def test_the_bluetooth_rehearsal_keeps_the_control_rate(demo_run, tmp_path: Path) -> None:
    """`make demo ARGS='--policy FILE --frozen --link bluetooth'`: the learned policy, frozen,
    against the simulator in real time behind 120-150 ms round trips (a delay line). The
    driver, pipelined, keeps at least 15 of its 20 cycles a second, and each command answers a
    reading about one round trip old (stop-and-wait: 2.4 Hz, readings 280 ms old)."""
    out, _ = demo_run
    policy = out / "policy.npz"
    before = policy.read_bytes()
    rehearsal = tmp_path / "bluetooth"
    proc = subprocess.run(
        [sys.executable, "-m", "gpfrl_bringup.khepera_demo", "--minutes", "0.25",
         "--policy", str(policy), "--frozen", "--link", "bluetooth", "--out", str(rehearsal)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr}"
    s = json.loads((rehearsal / "summary.json").read_text())
    print({k: s[k] for k in ("loop_rate_hz", "round_trip_ms", "reading_age_ms", "timeouts")})
    driver = _node_parameters(rehearsal, "khepera_driver")
    assert (driver["max_in_flight"], driver["lockstep"], driver["rate_hz"]) == (12, False, 20.0)
    assert s["loop_rate_hz"] >= 15.0, s
    assert 120.0 <= s["round_trip_ms"] <= 175.0, s
    assert s["reading_age_ms"]["mean"] <= 200.0, s  # one round trip and the learner's step
    # real time on a shared machine: a reply now and then later than request_timeout (0.25 s)
    # is given up on and drained (the rate above is kept); the wheels wait for a command long
    # enough for the watchdog (0.5 s) at most once in the 15 s (a CI run on 2 loaded cores
    # stalled the graph once for about 0.5 s: reading age max 492 ms), and then stop, as they must
    assert s["timeouts"] <= 2 and s["watchdog_stops"] <= 1, s
    assert policy.read_bytes() == before  # frozen: never written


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


def _plant_run(out: Path, *args: str) -> dict:
    proc = subprocess.run(
        [sys.executable, "-m", "gpfrl_bringup.khepera_demo", *args, "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    logs = "\n".join(f"--- {p.name} ---\n{p.read_text()}" for p in sorted(out.glob("logs/*.log")))
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr}\n{logs}"
    return json.loads((out / "summary.json").read_text())


def _topic_counts(folder: Path) -> dict[str, int]:
    from mcap.reader import make_reader

    counts: dict[str, int] = {}
    for path in sorted(folder.glob("*.mcap")):
        with path.open("rb") as f:
            for _, channel, _ in make_reader(f).iter_messages():
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
    return counts


#: The cart-pole run compared with the benchmark's: seed 1 learns to balance 500 steps in its
#: 14th trial (3341 steps; four of its failed trials are longer than 400 steps).
CARTPOLE_SEED, BALANCE, MAX_TRIALS = 1, 500, 500


def _recorded_state(folder: Path, step: int) -> list[float]:
    """The recorded cartpole/state [x, x_dot, theta, theta_dot] after plant step ``step`` (its
    stamp is step x tau; a failing step's state comes before the reset state of that stamp)."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from gpfrl_sim.plants.cartpole import CartPoleParams

    stamp = round(step * CartPoleParams().tau * 1e9)
    for path in sorted(folder.glob("*.mcap")):
        with path.open("rb") as f:
            for _, _, message in make_reader(f).iter_messages(topics=["/cartpole/state"]):
                msg = deserialize_message(message.data, JointState)
                if msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == stamp:
                    (x, theta), (x_dot, theta_dot) = msg.position, msg.velocity
                    return [x, x_dot, theta, theta_dot]
    raise AssertionError(f"no cartpole/state after step {step} in the recording")


def test_the_cartpole_demo_takes_the_benchmarks_steps(
    ros_workspace: Path, ros_isolation: object, tmp_path: Path
) -> None:
    """`make demo ARGS='--task cartpole'` (the graph in lock-step) and the benchmark's run
    (benchmarks.cartpole.run_one, its default variant: the task file's learner) for the same seed,
    max_steps = --balance and max trials report the same figures, and the plant is in the same
    state, to the bit, after the benchmark's last step: the graph took the benchmark's steps."""
    from benchmarks import cartpole as bench
    from gpfrl_core import GPFRL

    s = _plant_run(tmp_path, "--task", "cartpole", "--seed", str(CARTPOLE_SEED),
                   "--balance", str(BALANCE), "--max-trials", str(MAX_TRIALS),
                   "--max-steps", "30000")  # fmt: skip
    variant = bench.VARIANTS[bench.DEFAULT]
    ref = bench.run_one(variant, CARTPOLE_SEED, MAX_TRIALS, BALANCE)
    assert ref["outcome"] == "balanced" and ref["trials"] > 2, ref  # failures are compared too
    assert s["figures_from"] == "recording", s
    for key in ("outcome", "trials", "trials_to_learn", "trial_steps", "steps"):
        assert s[key] == ref[key], f"{key}: demo {s[key]}, benchmark {ref[key]}"
    assert s["learned"] and s["steps_run"] >= s["steps"], s  # stopped on the criterion
    assert _recorded_state(tmp_path / "recording", ref["steps"]) == ref["end_state"]
    policy = GPFRL.load(tmp_path / "policy.npz")  # saved on SIGINT
    assert policy.config == bench.make_config(variant, CARTPOLE_SEED)  # the learner and its seed
    assert policy.steps >= s["steps_run"]  # one learning step per plant step
    nodes = graphs.plant().resolve(plant="cartpole", record=True)
    assert {p.stem for p in (tmp_path / "logs").glob("*.log")} == {n.name for n in nodes}
    counts = _topic_counts(tmp_path / "recording")
    for topic in ("/gpfrl/step", "/cartpole/force", "/cartpole/state"):
        assert counts.get(topic, 0) >= 100, counts
    assert counts.get("/cartpole/failures", 0) >= ref["trials"] - 1, counts
    assert (tmp_path / "cartpole_demo.png").stat().st_size > 0


def test_the_dc_motor_demo_stops_at_max_steps_with_its_figures(
    ros_workspace: Path, ros_isolation: object, tmp_path: Path
) -> None:
    s = _plant_run(tmp_path, "--task", "dc_motor", "--max-steps", "2000",
                   "--balance", "1000000")  # fmt: skip
    assert s["steps"] >= 2000 and not s["learned"] and s["trials_to_learn"] is None, s
    # 0.2 s of plant time: the first level is not over, so nothing held to take figures over
    assert not s["completed"] and s["steady_state_error_deg"] is None, s
    assert s["overshoot_deg"] is None and s["inversion_failures"] is None, s
    counts = _topic_counts(tmp_path / "recording")
    for topic in ("/gpfrl/step", "/dc_motor/voltage", "/dc_motor/state", "/dc_motor/reference"):
        assert counts.get(topic, 0) >= 100, counts
    assert (tmp_path / "dc_motor_demo.png").stat().st_size > 0
