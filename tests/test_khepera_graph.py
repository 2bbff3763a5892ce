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
        "robot_markers",
        "mcap_recorder",
    }  # (foxglove_live only with --live)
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


def test_the_recording_holds_odometry_and_the_frames(demo_run) -> None:
    """odom, /tf (odom -> base_link from the driver, map -> odom from the simulator's truth) and
    /tf_static (base_link -> ir_<sensor> at the documented poses) are recorded; odom composed
    with map -> odom is the true pose (sim/pose) the robot had, and while the robot has not yet
    touched anything map -> odom stays near the identity (odometry and simulator agree)."""
    import math

    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message

    from gpfrl_bringup.recorder import message_class
    from gpfrl_ros.frames import compose, quaternion_yaw
    from khepera3 import robot

    out, _ = demo_run
    odom: list = []
    tf: dict[tuple[str, str], list] = {}
    static: list = []
    truth: list[tuple[float, float, float]] = []
    collisions: list[tuple[int, int]] = []  # (log time, count)
    stamps: dict[str, set[int]] = {"/sim/pose": set(), "/ir/proximity": set(), "/odom": set()}
    log_times: list[int] = []
    for path in sorted((out / "recording").glob("*.mcap")):
        with path.open("rb") as f:
            for schema, channel, message in make_reader(f).iter_messages(
                topics=["/odom", "/tf", "/tf_static", "/sim/pose", "/sim/collisions",
                        "/ir/proximity"]
            ):
                msg = deserialize_message(message.data, message_class(schema.name))
                log_times.append(message.log_time)
                if channel.topic in stamps:
                    h = msg.header.stamp
                    stamps[channel.topic].add(h.sec * 10**9 + h.nanosec)
                if channel.topic == "/odom":
                    odom.append((message.log_time, msg))
                elif channel.topic == "/tf":
                    for t in msg.transforms:
                        tf.setdefault((t.header.frame_id, t.child_frame_id), []).append(t)
                elif channel.topic == "/tf_static":
                    static.extend(msg.transforms)
                elif channel.topic == "/sim/pose":
                    p = msg.pose
                    truth.append((p.position.x, p.position.y, quaternion_yaw(p.orientation)))
                elif channel.topic == "/sim/collisions":
                    collisions.append((message.log_time, msg.data))
    # one time base, the simulator's (sim_time): each reading and odometry is stamped with the
    # simulated time of the step it was taken at, and the log times are simulated time too
    assert stamps["/ir/proximity"] <= stamps["/sim/pose"]
    assert stamps["/odom"] <= stamps["/sim/pose"]
    assert max(log_times) <= max(stamps["/sim/pose"]) + 10**9 < 3600 * 10**9
    assert len(odom) > 1000 and set(tf) == {("odom", "base_link"), ("map", "odom")}
    # one odom -> base_link for each odom (those published before the recorder subscribed aside)
    assert len(tf["odom", "base_link"]) == pytest.approx(len(odom), rel=0.01)
    frames = {t.child_frame_id: t for t in static}
    assert set(frames) == {f"ir_{name}" for name in robot.IR_NAMES}
    fl = frames["ir_front_left"].transform
    assert (fl.translation.x, fl.translation.y) == pytest.approx((0.0656, 0.0155))
    assert math.degrees(quaternion_yaw(fl.rotation)) == pytest.approx(13.3)

    def stamp(msg) -> tuple[int, int]:
        return msg.header.stamp.sec, msg.header.stamp.nanosec

    map_odom = {stamp(t): t.transform for t in tf["map", "odom"]}
    first_contact = next((at for at, n in collisions if n > 0), math.inf)
    placed, offsets, start = [], [], None  # offsets: how far map -> odom moved from its start
    for at, msg in odom:
        m = map_odom.get(stamp(msg))
        if m is None:
            continue
        p = msg.pose.pose
        estimate = (p.position.x, p.position.y, quaternion_yaw(p.orientation))
        correction = (m.translation.x, m.translation.y, quaternion_yaw(m.rotation))
        start = start or correction  # the world's start pose: odom's origin in map
        offsets.append((at, math.dist(correction[:2], start[:2])))
        placed.append(compose(correction, estimate))
    assert len(placed) >= 0.9 * len(odom)
    # each corrected estimate is a pose the simulator published (the truth at that step)
    poses = np.array(truth)
    for x, y, yaw in placed[:: max(1, len(placed) // 50)]:
        i = np.argmin(np.hypot(poses[:, 0] - x, poses[:, 1] - y))
        assert math.hypot(poses[i, 0] - x, poses[i, 1] - y) < 1e-6
        assert math.cos(poses[i, 2] - yaw) == pytest.approx(1.0, abs=1e-9)
    free = max((d for at, d in offsets if at < first_contact), default=0.0)
    drift = max(d for _, d in offsets)
    print(f"map -> odom moved at most {free * 1000:.2f} mm before the first contact, "
          f"{drift * 1000:.1f} mm over the run")
    assert free < 0.005  # encoder counts are whole pulses: the two agree to millimetres


def test_foxglove_javascript_libraries_decode_the_recording(demo_run) -> None:
    """Foxglove's own JavaScript libraries (@mcap/core, @foxglove/rosmsg,
    @foxglove/rosmsg2-serialization: tests/js) decode every message of the recording from its
    schemas alone, odom, /tf and /tf_static among them, with base_link -> ir_front_left at the
    sensor's documented pose (65.6 mm ahead, 15.5 mm left, turned 13.3 degrees left)."""
    import math
    import shutil

    script = Path(__file__).parent / "js" / "decode_recording.mjs"
    if shutil.which("node") is None or not (script.parent / "node_modules").is_dir():
        pytest.skip("Node.js or tests/js/node_modules missing (make js installs them)")
    out, _ = demo_run
    files = sorted(str(p) for p in (out / "recording").glob("*.mcap"))
    proc = subprocess.run(["node", str(script), *files], capture_output=True, text=True,
                          timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr or proc.stdout[-2000:]
    result = json.loads(proc.stdout)
    topics = result["topics"]
    assert all(t["failed"] == 0 for t in topics.values()), topics
    assert topics["/odom"]["schema"] == "nav_msgs/msg/Odometry"
    assert topics["/odom"]["decoded"] > 1000
    assert topics["/tf"]["schema"] == topics["/tf_static"]["schema"] == "tf2_msgs/msg/TFMessage"
    assert set(result["tf"]) == {"odom -> base_link", "map -> odom"}
    front_left = [t for t in result["tf_static"] if t["child"] == "ir_front_left"]
    assert len(front_left) == 1 and front_left[0]["parent"] == "base_link"
    t, q = front_left[0]["translation"], front_left[0]["rotation"]
    assert (t["x"], t["y"], t["z"]) == pytest.approx((0.0656, 0.0155, 0.0))
    yaw = math.degrees(2 * math.atan2(q["z"], q["w"]))
    assert yaw == pytest.approx(13.3) and q["x"] == q["y"] == 0
    odom = result["odom"]
    assert (odom["frame"], odom["child"]) == ("odom", "base_link") and len(odom["covariance"]) == 36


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
