"""mcap_record and mcap_play as processes: what the files hold, signals, crashes, rolling,
replay. Each recording is read back with the ``mcap`` reader and decoded with rclpy."""

from __future__ import annotations

import itertools
import os
import re
import signal
import time
import uuid
from pathlib import Path
from typing import Any

import pytest
import yaml

from tests.rosfixtures import INSTALL, reliable_qos, ros_args, wait_for, wait_for_subscriber

BIN = INSTALL / "gpfrl_bringup" / "lib" / "gpfrl_bringup"


def _name() -> str:
    return f"/rec_test_{uuid.uuid4().hex[:8]}"


def _files(folder: Path) -> list[Path]:
    return sorted(folder.glob("*.mcap"))


def _decode(folder: Path) -> dict[str, list[Any]]:
    """Every message of every (finished) file, decoded per topic, in file order."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message

    from gpfrl_bringup.recorder import message_class

    out: dict[str, list[Any]] = {}
    for path in _files(folder):
        with path.open("rb") as stream:
            reader = make_reader(stream)
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                kind = message_class(schema.name)
                out.setdefault(channel.topic, []).append(deserialize_message(message.data, kind))
    return out


def _recorder(ros_process, folder: Path, **params: Any):
    """A recorder process, started; it subscribes once the publishers exist."""
    process = ros_process(BIN / "mcap_record", *ros_args(output=folder, **params), name="record")
    process.wait_for_output("recording ")
    return process


def _range(i: int) -> Any:
    from sensor_msgs.msg import Range

    msg = Range(radiation_type=Range.INFRARED, field_of_view=0.5, min_range=0.0, max_range=0.25)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1000 + i, 250 * i
    msg.header.frame_id = f"ir{i % 9}"
    msg.range = i / 64.0
    return msg


def _floats(i: int) -> Any:
    from std_msgs.msg import Float32MultiArray, MultiArrayDimension

    msg = Float32MultiArray(data=[i + k / 4.0 for k in range(11)])
    msg.layout.dim = [MultiArrayDimension(label="ir", size=11, stride=11)]
    return msg


def _string(i: int) -> Any:
    from std_msgs.msg import String

    return String(data=f"message {i} " + "x" * (i % 17))


MAKERS = {"String": _string, "Range": _range, "Floats": _floats}


def _publish(node, base: str, count: int, kinds=("String", "Range", "Floats")) -> dict:
    """Publish ``count`` messages of each kind on ``base/<kind>``; returns them per topic."""
    from rclpy.duration import Duration
    from sensor_msgs.msg import Range
    from std_msgs.msg import Float32MultiArray, String

    types = {"String": String, "Range": Range, "Floats": Float32MultiArray}
    publishers = {
        f"{base}/{k}": node.create_publisher(types[k], f"{base}/{k}", reliable_qos()) for k in kinds
    }
    for topic in publishers:
        wait_for_subscriber(node, topic)
    sent: dict[str, list[Any]] = {topic: [] for topic in publishers}
    for i in range(count):
        for kind, (topic, publisher) in zip(kinds, publishers.items(), strict=True):
            msg = MAKERS[kind](i)
            publisher.publish(msg)
            sent[topic].append(msg)
    for topic, publisher in publishers.items():
        assert publisher.wait_for_all_acked(Duration(seconds=10)), f"{topic} not acknowledged"
    return sent


def test_recording_opens_with_the_mcap_reader_and_every_message_decodes(
    node_factory, ros_process, tmp_path
):
    from mcap.reader import make_reader

    base = _name()
    recorder = ros_process(BIN / "mcap_record", *ros_args(output=tmp_path), name="record")
    recorder.wait_for_output("recording every topic")
    node = node_factory("rec_source")  # publishers that appear after the recorder started
    sent = _publish(node, base, 40)
    assert recorder.stop() == 0
    summary_lines = recorder.output().split("recorded ", 1)[1]
    for topic, messages in sent.items():
        assert f"{topic} [" in summary_lines and f": {len(messages)} recorded, 0 dropped" in (
            summary_lines
        )

    (path,) = _files(tmp_path)
    with path.open("rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        header = reader.get_header()
        assert header.profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        schemas = {s.name: s for s in summary.schemas.values()}
        for name in ("std_msgs/msg/String", "sensor_msgs/msg/Range",
                     "std_msgs/msg/Float32MultiArray"):  # fmt: skip
            assert schemas[name].encoding == "ros2msg"
        range_text = schemas["sensor_msgs/msg/Range"].data.decode()
        assert "\nMSG: std_msgs/Header\n" in range_text
        assert "\nMSG: builtin_interfaces/Time\n" in range_text
        assert (
            "=" * 80 + "\nMSG: std_msgs/MultiArrayLayout\n"
            in schemas["std_msgs/msg/Float32MultiArray"].data.decode()
        )
        channels = {c.topic: c for c in summary.channels.values()}
        for topic in sent:
            channel = channels[topic]
            assert channel.message_encoding == "cdr"
            (qos,) = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            assert qos["reliability"] == "reliable" and qos["durability"] == "volatile"
            assert set(qos) >= {"history", "depth", "deadline", "lifespan", "liveliness"}
            count = summary.statistics.channel_message_counts[channel.id]
            assert count == len(sent[topic])
        for _, _, message in reader.iter_messages(topics=list(sent)):
            assert message.publish_time > 0 and message.log_time >= message.publish_time - 10**8

    decoded = _decode(tmp_path)
    for topic, messages in sent.items():
        assert decoded[topic] == messages  # same messages, same order, same count
    _check_with_rosbags(path, sent)
    assert re.search(r"dropped (at least )?0,", recorder.output())  # (/rosout: many publishers)


def _check_with_rosbags(path: Path, sent: dict[str, list[Any]]) -> None:
    """A third-party reader: rosbags builds its types from the file's schema text alone."""
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as reader:
        connections = [c for c in reader.connections if c.topic in sent]
        assert {c.topic for c in connections} == set(sent)
        got: dict[str, list[Any]] = {topic: [] for topic in sent}
        for connection, _, raw in reader.messages(connections=connections):
            got[connection.topic].append(reader.deserialize(raw, connection.msgtype))
    for topic, messages in sent.items():
        assert len(got[topic]) == len(messages)
        for mine, theirs in zip(messages, got[topic], strict=True):
            if topic.endswith("/String"):
                assert theirs.data == mine.data
            elif topic.endswith("/Range"):
                assert theirs.header.frame_id == mine.header.frame_id
                assert theirs.header.stamp.nanosec == mine.header.stamp.nanosec
                assert (theirs.range, theirs.radiation_type) == (mine.range, mine.radiation_type)
            else:
                assert list(theirs.data) == list(mine.data)
                assert theirs.layout.dim[0].label == mine.layout.dim[0].label


def test_sigterm_also_finishes_the_file(node_factory, ros_process, tmp_path):
    from mcap.reader import make_reader

    base = _name()
    recorder = _recorder(ros_process, tmp_path, topics=[f"{base}/String"])
    node = node_factory("rec_term")
    sent = _publish(node, base, 25, kinds=("String",))
    recorder.stopped = True
    os.killpg(recorder.pid, signal.SIGTERM)
    assert recorder.popen.wait(10) == 0, recorder.output()
    (path,) = _files(tmp_path)
    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None and summary.statistics.message_count == 25
    assert _decode(tmp_path) == sent


def test_a_killed_recorder_leaves_a_file_readable_up_to_the_last_chunk(
    node_factory, ros_process, tmp_path
):
    from mcap.exceptions import EndOfFile, McapError
    from mcap.reader import NonSeekingReader, make_reader
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import String

    from gpfrl_bringup.mcap_io import FileContents, read_messages

    base = _name()
    topic = f"{base}/String"
    recorder = _recorder(ros_process, tmp_path, topics=[topic], chunk_size=1024, flush_period=0.1)
    sent = _publish(node_factory("rec_kill"), base, 200, kinds=("String",))[topic]
    (path,) = _files(tmp_path)

    def flushed() -> int:
        with path.open("rb") as stream:
            return sum(1 for _ in read_messages(stream))

    wait_for(lambda: flushed() == len(sent), timeout=10, what="every message in the file")
    recorder.stopped = True
    os.killpg(recorder.pid, signal.SIGKILL)
    recorder.popen.wait(10)

    with path.open("rb") as stream:  # no footer: the indexed reader cannot use the file ...
        with pytest.raises((McapError, ValueError)):
            make_reader(stream).get_summary()
        stream.seek(0)  # ... mcap's linear reader yields every message, then hits the end
        linear = []
        with pytest.raises(EndOfFile):
            for _, _, message in NonSeekingReader(stream).iter_messages(log_time_order=False):
                linear.append(deserialize_message(message.data, String))
        assert linear == sent
        stream.seek(0)
        contents = FileContents()
        got = [deserialize_message(m.data, String) for _, _, m in read_messages(stream, contents)]
    assert got == sent and not contents.complete and contents.header.profile == "ros2"


def test_rolling_by_size_splits_the_recording_without_losing_a_message(
    node_factory, ros_process, tmp_path
):
    from mcap.reader import make_reader

    base = _name()
    topics = [f"{base}/Floats", f"{base}/Range"]
    recorder = _recorder(ros_process, tmp_path, topics=topics, chunk_size=2048, max_file_bytes=8192)
    sent = _publish(node_factory("rec_roll"), base, 300, kinds=("Floats", "Range"))
    assert recorder.stop() == 0
    files = _files(tmp_path)
    assert len(files) >= 3, [p.name for p in files]
    for path in files:
        with path.open("rb") as stream:
            summary = make_reader(stream).get_summary()
        assert summary is not None, f"{path.name} not finished"
        assert {c.topic for c in summary.channels.values()} == set(topics)
    assert _decode(tmp_path) == sent
    assert f"in {len(files)} file(s)" in recorder.output()


def test_replay_reaches_a_subscriber_with_the_same_messages_in_order_and_timing(
    node_factory, ros_process, tmp_path
):
    from std_msgs.msg import String

    base = _name()
    topic = f"{base}/String"
    recorder = _recorder(ros_process, tmp_path, topics=[topic])
    source = node_factory("rec_play_source")
    publisher = source.create_publisher(String, topic, reliable_qos())
    wait_for_subscriber(source, topic)
    gaps = [0.01, 0.03, 0.06] * 6  # an uneven stream, 0.6 s long
    sent = []
    for i, gap in enumerate(gaps):
        sent.append(String(data=f"ir {i}"))
        publisher.publish(sent[-1])
        time.sleep(gap)  # shapes the recorded timing; not waiting for anything
    from rclpy.duration import Duration

    assert publisher.wait_for_all_acked(Duration(seconds=10))
    assert recorder.stop() == 0
    source.destroy_publisher(publisher)

    received: list[tuple[float, str]] = []
    sink = node_factory("rec_play_sink")
    sink.create_subscription(
        String, topic, lambda m: received.append((time.monotonic(), m.data)), reliable_qos()
    )
    rate = 2  # -p rate:=2, an integer for the float parameter, as a user types it
    player = ros_process(
        BIN / "mcap_play",
        *ros_args(input=tmp_path, rate=rate, wait_for_subscribers=1),
        name="play",
    )
    wait_for(lambda: not player.running(), timeout=20, what="the player to finish")
    player.stopped = True
    assert player.returncode == 0, player.output()
    wait_for(lambda: len(received) >= len(sent), timeout=5, what="every replayed message")
    assert [data for _, data in received] == [m.data for m in sent]
    from mcap.reader import make_reader

    with _files(tmp_path)[0].open("rb") as stream:
        log_times = [m.log_time for _, _, m in make_reader(stream).iter_messages()]
    recorded_span = (log_times[-1] - log_times[0]) / 1e9
    played = received[-1][0] - received[0][0]
    expected = recorded_span / rate
    assert abs(played - expected) < 0.2 * expected + 0.03, (played, expected)
    intervals = [b[0] - a[0] for a, b in itertools.pairwise(received)]
    long_ones = sorted(d for d, g in zip(intervals, gaps, strict=False) if g == 0.06)
    short_ones = sorted(d for d, g in zip(intervals, gaps, strict=False) if g == 0.01)
    # the shape of the stream survives, scaled: 30 ms against 5 ms at rate 2 (medians)
    assert long_ones[len(long_ones) // 2] > 3 * short_ones[len(short_ones) // 2]
    assert f"published {len(sent)} messages" in player.output()


def test_drops_are_counted_and_reported(node_factory, ros_process, tmp_path):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    topic = _name()
    recorder = _recorder(ros_process, tmp_path, topics=[topic], queue_depth=1)
    node = node_factory("rec_burst")
    best_effort = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    publisher = node.create_publisher(String, topic, best_effort)
    recorder.wait_for_output(f"subscribed to {topic} [std_msgs/msg/String] (best_effort")
    wait_for_subscriber(node, topic)
    sent = 3000
    for i in range(sent):  # a burst into a queue of one: most are overwritten
        publisher.publish(String(data=f"burst {i}"))
    recorder.wait_for_output(f"messages on {topic} (total ")  # the periodic drop warning
    assert recorder.stop() == 0
    recorded = sum(len(v) for v in _decode(tmp_path).values())
    line = next(x for x in recorder.output().splitlines() if x.startswith(f"  {topic} ["))
    dropped = int(line.rsplit(",", 1)[1].split()[0])
    assert f": {recorded} recorded" in line
    assert dropped > 0 and recorded + dropped <= sent, line


def test_bad_parameters_are_named_and_exit_2(ros_process, tmp_path):
    cases = [
        ("mcap_record", ros_args(output=tmp_path, chunk_size=0), "parameter 'chunk_size'"),
        ("mcap_record", ros_args(output=tmp_path, compression="gzip"), "parameter 'compression'"),
        ("mcap_record", ros_args(output=tmp_path, max_file_bytes="big"), "'max_file_bytes'"),
        ("mcap_play", ros_args(), "parameter 'input': is required"),
        ("mcap_play", ros_args(input=tmp_path / "none"), "parameter 'input': no such file"),
        ("mcap_play", ros_args(input=tmp_path, rate=0.0), "parameter 'rate': must be > 0"),
    ]
    for executable, args, message in cases:
        process = ros_process(BIN / executable, *args, name=executable)
        wait_for(lambda p=process: not p.running(), timeout=10, what=f"{executable} to exit")
        process.stopped = True
        assert process.returncode == 2, process.output()
        assert message in process.output()
