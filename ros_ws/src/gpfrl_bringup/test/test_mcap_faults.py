"""mcap_play, mcap_recover and mcap_info on bad and damaged recordings, as processes: files
that are not MCAP, a corrupt chunk, a huge log-time gap, type names that are not message
types, remapped topics, a recorder killed with SIGKILL, a truncated last chunk.

Recordings are written with the ``mcap`` writer as the recorder writes them (profile ``ros2``,
full ``ros2msg`` schemas, ``cdr`` channels) or by ``mcap_record`` itself; damage is done to the
bytes of the file. Every replayed message is received by a subscriber and decoded."""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import time
import uuid
from pathlib import Path
from typing import Any

import pytest
import yaml

from tests.rosfixtures import INSTALL, reliable_qos, ros_args, wait_for, wait_for_subscriber

BIN = INSTALL / "gpfrl_bringup" / "lib" / "gpfrl_bringup"
STRING = "std_msgs/msg/String"
ZEN = "Beautiful is better than ugly"  # what `import this` prints
MAGIC = b"\x89MCAP0\r\n"  # the first (and last) 8 bytes of every MCAP file


def _name() -> str:
    return f"/fault_test_{uuid.uuid4().hex[:8]}"


def _write(
    path: Path,
    topics: dict[str, str],
    messages: list[tuple[str, int, Any]],
    chunk_size: int = 1024,
) -> None:
    """An MCAP file as the recorder writes one: ``topics`` maps topic -> schema name (a
    schema of an uninstalled type gets an empty definition), ``messages`` are (topic,
    log time, message or raw bytes)."""
    from mcap.writer import CompressionType, Writer
    from rclpy.serialization import serialize_message

    from gpfrl_bringup.mcap_schemas import SchemaError, message_definition

    qos = yaml.safe_dump([{"reliability": "reliable", "durability": "volatile"}])
    with path.open("wb") as stream:
        writer = Writer(stream, chunk_size=chunk_size, compression=CompressionType.NONE)
        writer.start(profile="ros2", library="test")
        channels = {}
        for topic, type_name in topics.items():
            try:
                text = message_definition(type_name)
            except SchemaError:
                text = ""
            schema = writer.register_schema(type_name, "ros2msg", text.encode())
            channels[topic] = writer.register_channel(
                topic, "cdr", schema, {"offered_qos_profiles": qos}
            )
        for topic, log_time, msg in messages:
            data = msg if isinstance(msg, bytes) else bytes(serialize_message(msg))
            writer.add_message(channels[topic], log_time, data, log_time)
        writer.finish()


def _strings(topic: str, count: int, start: int = 10**18, step: int = 10**6) -> list:
    from std_msgs.msg import String

    return [(topic, start + i * step, String(data=f"reading {i:04d}")) for i in range(count)]


def _sink(node_factory, topic: str) -> list[str]:
    """A subscriber on ``topic``: the ``data`` of every String it receives, in order."""
    from std_msgs.msg import String

    received: list[str] = []
    node = node_factory(f"fault_sink_{uuid.uuid4().hex[:6]}")
    node.create_subscription(String, topic, lambda m: received.append(m.data), reliable_qos())
    return received


def _play(ros_process, timeout: float = 20.0, **params: Any):
    """Run mcap_play to its end; returns the finished process."""
    player = ros_process(BIN / "mcap_play", *ros_args(**params), name="play")
    wait_for(lambda: not player.running(), timeout=timeout, what="the player to finish")
    player.stopped = True
    return player


def _tool(name: str, *args: str | Path) -> subprocess.CompletedProcess:
    """Run a command-line tool of the package (no ROS graph needed) to its end."""
    return subprocess.run(
        [str(BIN / name), *map(str, args)], capture_output=True, text=True, timeout=60
    )


# --- mcap_play -----------------------------------------------------------------------------


def _chunk_indexes(path: Path) -> list[Any]:
    """The finished file's chunk indexes, in file order."""
    from mcap.reader import make_reader

    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    return sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)


def test_a_file_that_is_only_the_magic_is_refused_with_exit_2(ros_process, tmp_path):
    for size in (6, 8):
        path = tmp_path / f"magic_{size}.mcap"
        path.write_bytes(MAGIC[:size])
        player = _play(ros_process, input=path)
        out = player.output()
        assert player.returncode == 2, out
        assert "Traceback" not in out
        assert f"mcap_play: parameter 'input': {path}: " in out
        assert ("without a header" if size == 8 else "not an MCAP file") in out
        for tool in ("mcap_info", "mcap_recover"):
            args = (path,) if tool == "mcap_info" else (path, tmp_path / "out.mcap")
            result = _tool(tool, *args)
            assert result.returncode == 2, result
            assert str(path) in result.stdout + result.stderr and "Traceback" not in result.stderr
        assert not (tmp_path / "out.mcap").exists()


def test_in_a_folder_a_file_that_is_not_mcap_is_skipped_and_the_rest_plays(
    node_factory, ros_process, tmp_path
):
    topic = _name()
    _write(tmp_path / "rec_0000.mcap", {topic: STRING}, _strings(topic, 20))
    (tmp_path / "rec_0001.mcap").write_bytes(MAGIC)  # a recorder killed as it opened a file
    received = _sink(node_factory, topic)
    player = _play(ros_process, input=tmp_path, wait_for_subscribers=1)
    assert player.returncode == 0, player.output()
    assert f"skipping {tmp_path / 'rec_0001.mcap'}: " in player.output()
    wait_for(lambda: len(received) >= 20, what="every message of the good file")
    assert received == [f"reading {i:04d}" for i in range(20)]


def test_a_corrupt_chunk_is_reported_and_skipped_and_never_replayed(
    node_factory, ros_process, tmp_path
):

    topic = _name()
    path = tmp_path / "rec.mcap"
    sent = _strings(topic, 300)
    _write(path, {topic: STRING}, sent)
    chunks = _chunk_indexes(path)
    assert len(chunks) > 5
    bad = chunks[len(chunks) // 2]
    data = bytearray(path.read_bytes())
    letter = data.index(b"reading", bad.chunk_start_offset) + 2
    assert letter < bad.chunk_start_offset + bad.chunk_length
    data[letter] ^= 0x20  # one letter of a message's text: "reading" becomes "reAding"
    path.write_bytes(data)
    lost = [m.data for _, t, m in sent if bad.message_start_time <= t <= bad.message_end_time]
    assert 0 < len(lost) < len(sent)

    received = _sink(node_factory, topic)
    player = _play(ros_process, input=path, wait_for_subscribers=1)
    assert player.returncode == 0, player.output()
    expected = [m.data for _, _, m in sent if m.data not in lost]
    wait_for(lambda: len(received) >= len(expected), what="every message of the sound chunks")
    time.sleep(0.2)  # nothing else may come
    assert received == expected  # in order, the corrupt chunk's messages never replayed
    line = f"{path}: corrupt chunk at byte {bad.chunk_start_offset} skipped ({len(lost)} messages)"
    assert line in player.output()
    assert f"published {len(expected)} messages" in player.output()

    info = _tool("mcap_info", path)  # the summary is sound: info trusts its counts
    assert info.returncode == 0 and "finished" in info.stdout
    recovered = tmp_path / "fixed.mcap"
    result = _tool("mcap_recover", path, recovered)
    assert result.returncode == 0, result
    assert f"recovered {len(expected)} messages" in result.stdout
    assert f"corrupt chunk at byte {bad.chunk_start_offset} skipped ({len(lost)} messages)" in (
        result.stdout
    )


def test_a_huge_log_time_gap_is_cut_to_max_gap(node_factory, ros_process, tmp_path):
    topic = _name()
    path = tmp_path / "gap.mcap"
    before = _strings(topic, 3)
    after = _strings(topic, 3, start=before[-1][1] + 2**63)  # a clock jump of 2^63 ns
    after = [(t, s, type(m)(data=f"after {i}")) for i, (t, s, m) in enumerate(after)]
    _write(path, {topic: STRING}, before + after)
    received = _sink(node_factory, topic)
    started = time.monotonic()
    player = _play(ros_process, timeout=15, input=path, wait_for_subscribers=1, max_gap=0.5)
    assert player.returncode == 0, player.output()
    assert time.monotonic() - started < 10
    assert "played as max_gap = 0.5 s" in player.output()
    wait_for(lambda: len(received) >= 6, what="the messages after the gap")
    assert received == [m.data for _, _, m in before + after]

    for value in ("0.0", "-1.0", ".inf"):
        bad = _play(ros_process, input=path, max_gap=value)
        assert bad.returncode == 2 and "parameter 'max_gap'" in bad.output(), bad.output()


def test_a_type_name_from_the_file_is_never_imported(node_factory, ros_process, tmp_path):
    good, evil = _name(), _name()
    path = tmp_path / "types.mcap"
    messages = [*_strings(good, 5), (evil, 10**18 + 7, b"\x00\x01\x00\x00")]
    _write(path, {good: STRING, evil: "this/msg/Foo"}, messages)
    received = _sink(node_factory, good)
    player = _play(ros_process, input=path, wait_for_subscribers=1)
    out = player.output()
    assert player.returncode == 0, out
    assert ZEN not in out  # the module `this` was not imported
    assert f"not playing {evil}: this/msg/Foo: package 'this' is not in the ament index" in out
    wait_for(lambda: len(received) >= 5, what="the good topic")

    only_evil = tmp_path / "evil.mcap"
    _write(only_evil, {evil: "this/msg/Foo"}, [(evil, 10**18, b"\x00\x01\x00\x00")])
    refused = _play(ros_process, input=only_evil)
    assert refused.returncode == 2 and ZEN not in refused.output(), refused.output()
    assert "the recording holds no playable topic" in refused.output()


def test_selected_topics_are_the_recorded_names_and_remaps_rename_the_output(
    node_factory, ros_process, tmp_path
):
    topic = _name()
    path = tmp_path / "ir.mcap"
    sent = _strings(topic, 20)
    _write(path, {topic: STRING, f"{topic}_other": STRING}, sent + _strings(f"{topic}_other", 5))
    received = _sink(node_factory, f"{topic}_replay")
    original = _sink(node_factory, topic)
    player = ros_process(
        BIN / "mcap_play",
        *ros_args(input=path, topics=[topic], wait_for_subscribers=1),
        "-r",
        f"{topic}:={topic}_replay",
        name="play",
    )
    wait_for(lambda: not player.running(), timeout=20, what="the player to finish")
    player.stopped = True
    assert player.returncode == 0, player.output()
    assert f"{topic} -> {topic}_replay" in player.output()
    wait_for(lambda: len(received) >= 20, what="the remapped topic")
    assert received == [m.data for _, _, m in sent] and original == []


# --- mcap_recover and mcap_info ------------------------------------------------------------


def test_recover_a_sigkilled_recording_and_describe_it(node_factory, ros_process, tmp_path):
    from mcap.exceptions import McapError
    from mcap.reader import NonSeekingReader, make_reader
    from rclpy.duration import Duration
    from rosbags.highlevel import AnyReader
    from sensor_msgs.msg import Range
    from std_msgs.msg import String

    from gpfrl_bringup.mcap_io import read_messages

    base = _name()
    topics = {f"{base}/String": String, f"{base}/Range": Range}
    folder = tmp_path / "rec"
    recorder = ros_process(
        BIN / "mcap_record",
        *ros_args(output=folder, topics=list(topics), chunk_size=1024, flush_period=0.1),
        name="record",
    )
    recorder.wait_for_output("recording ")
    node = node_factory("fault_kill_source")
    publishers = {t: node.create_publisher(k, t, reliable_qos()) for t, k in topics.items()}
    for topic in topics:
        wait_for_subscriber(node, topic)
    for i in range(150):
        publishers[f"{base}/String"].publish(String(data=f"s {i}"))
        publishers[f"{base}/Range"].publish(Range(range=i / 8.0, max_range=20.0))
        time.sleep(0.002)
    for publisher in publishers.values():
        assert publisher.wait_for_all_acked(Duration(seconds=10))
    (killed,) = sorted(folder.glob("*.mcap"))

    def streamed() -> list[tuple[str, int, bytes]]:
        with killed.open("rb") as stream:
            return [(c.topic, m.log_time, m.data) for c, _, m in read_messages(stream)]

    wait_for(lambda: len(streamed()) == 300, timeout=10, what="every message on disk")
    recorder.stopped = True
    os.killpg(recorder.pid, signal.SIGKILL)
    recorder.popen.wait(10)
    with killed.open("rb") as stream:  # what mcap's own streaming reader sees
        seen = []
        with pytest.raises(McapError):  # at the missing footer, after every message
            for _, channel, message in NonSeekingReader(stream).iter_messages(log_time_order=False):
                seen.append((channel.topic, message.log_time, message.data))
    assert len(seen) == 300
    digest = hashlib.sha256(killed.read_bytes()).hexdigest()

    before = _tool("mcap_info", folder)
    assert before.returncode == 0, before
    assert "unfinished: run mcap_recover" in before.stdout and "messages: 300" in before.stdout

    fixed = tmp_path / "fixed.mcap"
    result = _tool("mcap_recover", killed, fixed)
    assert result.returncode == 0, result
    span = (max(t for _, t, _ in seen) - min(t for _, t, _ in seen)) / 1e9
    assert f"recovered 300 messages, {span:.3f} s, on 2 channel(s)" in result.stdout
    assert "the recorder's reserve" in result.stdout  # (its room for the ending, left behind)
    assert hashlib.sha256(killed.read_bytes()).hexdigest() == digest  # the input untouched
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []

    with fixed.open("rb") as stream:  # mcap's indexed reader
        reader = make_reader(stream, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == 300
        assert len(summary.chunk_indexes) > 0
        got = [(c.topic, m.log_time, m.data) for _, c, m in reader.iter_messages()]
        for channel in summary.channels.values():
            (qos,) = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            assert qos["reliability"] == "reliable"
        assert {s.name for s in summary.schemas.values()} == {STRING, "sensor_msgs/msg/Range"}
        notes = {m.name: m.metadata for m in reader.iter_metadata()}
    assert sorted(got) == sorted(seen)  # every message the streaming reader saw, unchanged
    assert notes["gpfrl_recover"]["messages"] == "300"

    with AnyReader([fixed]) as bag:  # rosbags: types from the file's schemas alone
        decoded = [(c.topic, bag.deserialize(raw, c.msgtype)) for c, _, raw in bag.messages()]
    strings = [m.data for t, m in decoded if t.endswith("/String")]
    assert strings == [f"s {i}" for i in range(150)]
    assert [m.range for t, m in decoded if t.endswith("/Range")] == [i / 8.0 for i in range(150)]

    info = _tool("mcap_info", fixed)
    assert info.returncode == 0, info
    out = info.stdout
    assert f"{fixed}: finished" in out and "messages: 300" in out
    assert f"duration: {span:.3f} s" in out
    for topic, kind in ((f"{base}/String", STRING), (f"{base}/Range", "sensor_msgs/msg/Range")):
        assert f"{topic} | {kind} | 150 msgs | QoS: reliable, volatile\n" in out

    again = _tool("mcap_recover", killed, fixed)
    assert again.returncode == 2 and "exists" in again.stderr
    itself = _tool("mcap_recover", killed, killed, "--force")
    assert itself.returncode == 2 and "never overwritten" in itself.stderr
    nowhere = _tool("mcap_recover", killed, tmp_path / "missing" / "out.mcap")
    assert nowhere.returncode == 1 and "nothing written" in nowhere.stderr
    assert hashlib.sha256(killed.read_bytes()).hexdigest() == digest


def test_recover_a_truncated_last_chunk_keeps_everything_before_it(tmp_path):
    from mcap.reader import make_reader

    topic = _name()
    whole = tmp_path / "whole.mcap"
    sent = _strings(topic, 200)
    _write(whole, {topic: STRING}, sent)
    chunks = _chunk_indexes(whole)
    last = chunks[-1]
    torn = tmp_path / "torn.mcap"
    torn.write_bytes(whole.read_bytes()[: last.chunk_start_offset + last.chunk_length // 2])
    kept = [m.data for _, t, m in sent if t < last.message_start_time]

    fixed = tmp_path / "fixed.mcap"
    result = _tool("mcap_recover", torn, fixed)
    assert result.returncode == 0, result
    assert f"recovered {len(kept)} messages" in result.stdout
    assert f"read up to byte {last.chunk_start_offset} of {torn.stat().st_size}" in result.stdout
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import String

    with fixed.open("rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        assert reader.get_summary().statistics.message_count == len(kept)
        got = [deserialize_message(m.data, String).data for _, _, m in reader.iter_messages()]
    assert got == kept


def test_info_on_a_rolled_recording_prints_figures_and_the_recorder_s_drop_count(
    node_factory, ros_process, tmp_path
):
    from rclpy.duration import Duration
    from std_msgs.msg import String

    topic = _name()
    recorder = ros_process(
        BIN / "mcap_record",
        *ros_args(output=tmp_path, topics=[topic], chunk_size=512, max_file_bytes=4096),
        name="record",
    )
    recorder.wait_for_output("recording ")
    node = node_factory("fault_info_source")
    publisher = node.create_publisher(String, topic, reliable_qos())
    wait_for_subscriber(node, topic)
    for i in range(400):
        publisher.publish(String(data=f"message {i} " + "x" * 40))
    assert publisher.wait_for_all_acked(Duration(seconds=10))
    assert recorder.stop() == 0
    files = sorted(tmp_path.glob("*.mcap"))
    assert len(files) >= 3

    info = _tool("mcap_info", tmp_path)
    assert info.returncode == 0, info
    out = info.stdout
    assert out.count(": finished, ") == len(files)
    assert f"recording: {len(files)} files" in out
    total = out.split("recording: ", 1)[1]
    assert "messages: 400" in total
    assert f"{topic} | {STRING} | 400 msgs | dropped 0 | QoS: reliable, volatile" in total
    assert f"dropped:  0 (the recorder's count when it closed {files[-1].name})" in total
