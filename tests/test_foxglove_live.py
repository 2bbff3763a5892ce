"""The live view end to end: `make demo ARGS='--live'` (gpfrl_bringup.khepera_demo --live) runs
the simulated graph in real time with foxglove_live; a client of the Foxglove WebSocket protocol
(tests/foxglove_client.py) sees the graph's topics advertised with their ros2msg schemas,
subscribes, and decodes from those schemas alone the readings, the commands, the odometry, the
frames and the scene; it publishes teleop on cmd_vel (json and cdr), which reaches the graph,
and what it may not publish is refused. The recording of the same run holds the same scene and
frames, so a recording looks like the live view. The layout file is what the code builds."""

from __future__ import annotations

import json
import math
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from tests.foxglove_client import FoxgloveClient

REPO = Path(__file__).resolve().parents[1]
SERVED = {"/ir/proximity", "/wheel_cmd", "/odom", "/sim/scene", "/tf", "/tf_static",
          "/robot/markers", "/joint_states"}  # fmt: skip


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def live(ros_workspace: Path, ros_isolation: object, tmp_path_factory: pytest.TempPathFactory):
    """A live demo, a client's session with it, and the demo's results once stopped."""
    from geometry_msgs.msg import Twist
    from rclpy.serialization import serialize_message

    out = tmp_path_factory.mktemp("live")
    port = free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "gpfrl_bringup.khepera_demo", "--live", "--live-port", str(port),
         "--minutes", "2", "--seed", "3", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    session: dict = {}
    try:
        with FoxgloveClient(f"ws://127.0.0.1:{port}", timeout=60.0) as client:
            ids = client.wait_for_channels(SERVED, timeout=60.0)
            client.subscribe(list(ids.values()))
            as_json = client.advertise("/cmd_vel", "json", "geometry_msgs/msg/Twist")
            as_cdr = client.advertise("/cmd_vel", "cdr", "geometry_msgs/msg/Twist")
            forbidden = client.advertise("/wheel_cmd", "json", "khepera_msgs/msg/WheelCommand")
            client.advertise("not a topic!", "json", "geometry_msgs/msg/Twist")
            client.advertise("/cmd_vel", "json", "os/msg/System")  # no such message type
            client.pump(1.0)
            twist = Twist()
            twist.linear.x, twist.angular.z = 0.031, -0.25
            for _ in range(5):
                client.publish(as_json, b'{"linear": {"x": 0.042}, "angular": {"z": 0.5}}')
                client.publish(as_cdr, bytes(serialize_message(twist)))
                client.publish(as_cdr, b"\x00\x01\x00")  # not a Twist
                client.publish(as_json, b'{"linear": {"x": "fast"}}')  # not a number
                client.publish(forbidden, b'{"left": 0.2, "right": 0.2}')
                client.pump(0.5)
            client.pump(4.0)
            last = {topic: payload for topic, _, payload in client.messages}
            session = {"info": client.info, "channels": dict(client.channels),
                       "messages": list(client.messages),
                       "decoded": {t: client.decode(t, p) for t, p in last.items()}}
    finally:
        proc.send_signal(signal.SIGINT)  # Ctrl-C, as a user stops the live demo
        try:
            output, _ = proc.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            proc.kill()
            output, _ = proc.communicate()
    return session, out, proc.returncode, output


def test_the_graph_is_served_with_its_schemas(live) -> None:
    session, _, code, output = live
    assert code == 0, output
    assert "live view at ws://127.0.0.1:" in output
    info = session["info"]
    assert {"clientPublish", "time"} <= set(info["capabilities"])
    assert set(info["supportedEncodings"]) == {"cdr", "json"}
    by_topic = {c["topic"]: c for c in session["channels"].values()}
    assert set(by_topic) >= SERVED
    proximity = by_topic["/ir/proximity"]
    assert (proximity["encoding"], proximity["schemaEncoding"]) == ("cdr", "ros2msg")
    assert proximity["schemaName"] == "khepera_msgs/msg/IrReadings"
    assert "MSG: std_msgs/Header" in proximity["schema"]  # the full definition, dependencies too
    assert by_topic["/tf"]["schemaName"] == "tf2_msgs/msg/TFMessage"


def test_the_client_decodes_readings_commands_odometry_and_the_scene(live) -> None:
    session, _, _, _ = live
    topics = {t for t, _, _ in session["messages"]}
    assert topics >= SERVED, f"no message on {sorted(SERVED - topics)}"
    d = session["decoded"]
    ir = d["/ir/proximity"]
    assert ir.header.frame_id == "base_link" and len(ir.proximity) == 11
    assert all(0.0 <= v <= 1.0 for v in ir.proximity)
    cmd = d["/wheel_cmd"]
    assert math.isfinite(cmd.left) and math.isfinite(cmd.right)
    odom = d["/odom"]
    assert (odom.header.frame_id, odom.child_frame_id) == ("odom", "base_link")
    assert len(odom.pose.covariance) == 36
    scene = d["/sim/scene"]  # latched: sent again when the client subscribed
    frames = {m.header.frame_id for m in scene.markers[1:]}
    assert frames == {"map"} and len(scene.markers) > 10  # the arena's walls and obstacles
    static = {t.child_frame_id: t for t in d["/tf_static"].transforms}
    fl = static["ir_front_left"].transform.translation
    assert (fl.x, fl.y) == pytest.approx((0.0656, 0.0155))
    markers = d["/robot/markers"].markers
    assert len(markers) == 2 + 9  # the body, its heading, a ray per ring sensor
    assert {m.header.frame_id for m in markers[2:]} == {f"ir_{n}" for n in
                                                        ("back_left", "left_90", "left_45",
                                                         "front_left", "front_right", "right_45",
                                                         "right_90", "back_right", "back")}
    # the messages' times are the simulator's clock (use_sim_time): seconds, not the epoch
    times = [t for _, t, _ in session["messages"]]
    assert max(times) < 3600 * 10**9


def test_teleop_reaches_the_graph_and_the_rest_is_refused(live) -> None:
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message

    from gpfrl_bringup.recorder import message_class

    _, out, _, _ = live
    cmd_vel = []
    topics = set()
    for path in sorted((out / "recording").glob("*.mcap")):
        with path.open("rb") as f:
            for schema, channel, message in make_reader(f).iter_messages():
                topics.add(channel.topic)
                if channel.topic == "/cmd_vel":
                    msg = deserialize_message(message.data, message_class(schema.name))
                    cmd_vel.append((round(msg.linear.x, 6), round(msg.angular.z, 6)))
    assert set(cmd_vel) == {(0.042, 0.5), (0.031, -0.25)}  # json and cdr; no malformed one
    assert cmd_vel.count((0.042, 0.5)) == cmd_vel.count((0.031, -0.25)) == 5
    # the same scene, frames and markers as the live view
    assert {"/sim/scene", "/tf", "/tf_static", "/robot/markers", "/odom", "/live/url"} <= topics
    log = (out / "logs" / "foxglove_live.log").read_text()
    assert "refused to publish on '/wheel_cmd'" in log
    assert "refused to publish on 'not a topic!'" in log
    assert "os/msg/System" in log and "not in the ament index" in log
    assert "refused a message on /cmd_vel" in log


def test_the_summary_of_a_live_run(live) -> None:
    _, out, _, _ = live
    summary = json.loads((out / "summary.json").read_text())
    assert summary["parameters"]["live"] is True
    assert summary["minutes_asked"] == 2
    assert summary["sim_seconds"] > 5.0  # it ran in real time until stopped


def test_the_layout_file_is_what_the_code_builds(ros_workspace: Path) -> None:
    from gpfrl_bringup.foxglove_layout import LAYOUT_FILE, layout_json

    shipped = (REPO / LAYOUT_FILE).read_text()
    assert shipped == layout_json(), "run python -m gpfrl_bringup.foxglove_layout"
    text = json.loads(shipped)
    panels = json.dumps(text)
    for topic in ("/sim/scene", "/robot/markers", "/ir/proximity.proximity[3]", "/cmd_vel",
                  "/gpfrl/reward.data[0]", "/sim/collisions.data"):  # fmt: skip
        assert topic in panels, topic
