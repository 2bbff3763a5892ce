"""mcap_record under faults a user meets: a full disk, a closed terminal (SIGHUP), a kill in
the first second, requested topics that never appear, several publishers on one topic. Each
recording is read back with the ``mcap`` library's readers."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import time
import uuid
from pathlib import Path
from typing import Any

import pytest

from tests.rosfixtures import INSTALL, reliable_qos, wait_for, wait_for_subscriber

RECORD = INSTALL / "gpfrl_bringup" / "lib" / "gpfrl_bringup" / "mcap_record"


def _topic() -> str:
    return f"/rec_fault_{uuid.uuid4().hex[:8]}"


def _summary(path: Path) -> Any:
    """The file's summary through the indexed reader (what rosbag2 and Foxglove need)."""
    from mcap.reader import make_reader

    with path.open("rb") as stream:
        return make_reader(stream).get_summary()


def _strings(path: Path) -> list[str]:
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import String

    with path.open("rb") as stream:
        reader = make_reader(stream)
        return [deserialize_message(m.data, String).data
                for _, _, m in reader.iter_messages(log_time_order=False)]  # fmt: skip


def _can_mount() -> bool:
    probe = subprocess.run(["unshare", "-m", "sh", "-c", "mount -t tmpfs none /mnt"],
                           capture_output=True)  # fmt: skip
    return probe.returncode == 0


@pytest.mark.skipif(not _can_mount(), reason="needs a mount namespace (root): a small tmpfs")
def test_a_full_disk_finishes_the_file_and_exits_1(ros_process, node_factory, tmp_path) -> None:
    """The recorder writes onto a 3 MiB filesystem until it is full: one line names the file
    and the messages in it, the file is finished (the indexed reader opens it and every
    message in it is one that was sent, in order), exit code 1, no traceback."""
    topic = _topic()
    disk, kept = tmp_path / "disk", tmp_path / "kept"
    disk.mkdir()
    kept.mkdir()
    # The tmpfs lives in the recorder's own mount namespace: the file is copied out after.
    script = ('mount -t tmpfs -o size=3m tmpfs "$1" || exit 9; shift; out="$1"; shift; "$@"; '
              'rc=$?; cp "$0"/*.mcap "$out"/; ls -a "$0" > "$out"/listing; exit $rc')  # fmt: skip
    recorder = ros_process(
        "unshare", "-m", "sh", "-c", script, disk, disk, kept, RECORD, "--ros-args",
        "-p", f"output:={disk}", "-p", f"topics:=[{topic}]", "-p", "chunk_size:=8192",
        name="record",
    )  # fmt: skip
    recorder.wait_for_output("recording ")
    from std_msgs.msg import String

    node = node_factory("rec_fill")
    publisher = node.create_publisher(String, topic, reliable_qos())
    wait_for_subscriber(node, topic)
    sent = [f"{i:06d} " + "x" * 1000 for i in range(6000)]  # 6 MB: twice the disk
    for i, text in enumerate(sent):
        publisher.publish(String(data=text))
        if i % 10 == 0:
            time.sleep(0.005)  # (a sensor's pace, so that the queue keeps up)
            if recorder.returncode is not None:
                break
    wait_for(lambda: recorder.returncode is not None, 30.0, what="the recorder to stop")
    recorder.stopped = True
    output = recorder.output()
    assert recorder.returncode == 1, output
    assert "Traceback" not in output
    (line,) = [x for x in output.splitlines() if "cannot write" in x]
    match = re.search(r"cannot write (\S+\.mcap): No space left on device; (\d+) messages "
                      r"written, the file finished", line)  # fmt: skip
    assert match, line
    (path,) = kept.glob("*.mcap")
    assert Path(match.group(1)).name == path.name
    summary = _summary(path)
    assert summary is not None and summary.statistics is not None
    written = int(match.group(2))
    assert summary.statistics.message_count == written > 1000
    assert _strings(path) == sent[:written]  # the first ones, in order, none lost
    assert ".reserve" not in (kept / "listing").read_text()  # the room kept was given back


@pytest.mark.parametrize("signum", [signal.SIGHUP, signal.SIGQUIT])
def test_a_closed_terminal_finishes_the_file(ros_process, node_factory, tmp_path, signum) -> None:
    topic = _topic()
    recorder = ros_process(RECORD, "--ros-args", "-p", f"output:={tmp_path}",
                           "-p", f"topics:=[{topic}]", name="record")  # fmt: skip
    recorder.wait_for_output("recording ")
    from rclpy.duration import Duration
    from std_msgs.msg import String

    node = node_factory("rec_hup")
    publisher = node.create_publisher(String, topic, reliable_qos())
    wait_for_subscriber(node, topic)
    for i in range(40):
        publisher.publish(String(data=f"m{i}"))
    assert publisher.wait_for_all_acked(Duration(seconds=10))
    os.killpg(recorder.pid, signum)
    recorder.stopped = True
    assert recorder.popen.wait(10) == 0, recorder.output()
    (path,) = tmp_path.glob("*.mcap")
    summary = _summary(path)
    assert summary is not None and summary.statistics.message_count == 40
    assert _strings(path) == [f"m{i}" for i in range(40)]


def test_a_kill_in_the_first_second_keeps_what_came(ros_process, node_factory, tmp_path) -> None:
    """The first messages reach the file within flush_period (0.5 s here) of their arrival,
    so a battery cut a second after the start keeps them."""
    from gpfrl_bringup.mcap_io import read_messages

    topic = _topic()
    recorder = ros_process(RECORD, "--ros-args", "-p", f"output:={tmp_path}",
                           "-p", f"topics:=[{topic}]", "-p", "flush_period:=0.5",
                           name="record")  # fmt: skip
    recorder.wait_for_output("recording ")
    from std_msgs.msg import String

    node = node_factory("rec_early")
    publisher = node.create_publisher(String, topic, reliable_qos())
    wait_for_subscriber(node, topic)
    recorder.wait_for_output(f"subscribed to {topic}")
    first = time.monotonic()
    publisher.publish(String(data="first"))
    (path,) = tmp_path.glob("*.mcap")

    def on_disk() -> int:
        with path.open("rb") as stream:
            return sum(1 for _ in read_messages(stream))

    wait_for(lambda: on_disk() == 1, 5.0, 0.02, what="the first message in the file")
    delay = time.monotonic() - first
    os.killpg(recorder.pid, signal.SIGKILL)
    recorder.stopped = True
    recorder.popen.wait(10)
    print(f"the first message reached the file {delay:.2f} s after it was published")
    assert delay <= 0.5 + 0.3  # the flush period, and the margin of a loaded machine
    assert on_disk() == 1


def test_requested_topics_that_never_appear_are_named(ros_process, node_factory, tmp_path):
    """topics:=[/ir, /cmd] on a graph that has /ir/proximity: said after 2 s (with the similar
    name on the graph) and again at the end."""
    from std_msgs.msg import String

    node = node_factory("rec_names")
    node.create_publisher(String, "/ir/proximity", 10)
    recorder = ros_process(RECORD, "--ros-args", "-p", f"output:={tmp_path}",
                           "-p", "topics:=[/ir, /cmd]", name="record")  # fmt: skip
    recorder.wait_for_output("are not on the graph after 2 s", timeout=10.0)
    assert "/ir (on the graph: /ir/proximity)" in recorder.output()
    assert recorder.stop() == 0
    final = [x for x in recorder.output().splitlines() if "were never seen" in x]
    assert final and "/cmd" in final[0] and "/ir" in final[0]


def test_drops_with_several_publishers_are_said_to_be_a_lower_bound(
    ros_process, node_factory, tmp_path
) -> None:
    """Two publishers on one topic: rclpy does not say which one a message came from, so
    sequence gaps cannot be counted; the recorder says 'at least' instead of a count that
    looks exact (it said '0 dropped' while a third of the messages were lost)."""
    from std_msgs.msg import String

    topic = _topic()
    recorder = ros_process(RECORD, "--ros-args", "-p", f"output:={tmp_path}",
                           "-p", f"topics:=[{topic}]", name="record")  # fmt: skip
    recorder.wait_for_output("recording ")
    node = node_factory("rec_two")
    publishers = [node.create_publisher(String, topic, reliable_qos()) for _ in range(2)]
    wait_for_subscriber(node, topic)
    time.sleep(0.5)  # the recorder's discovery sees both
    for i in range(20):
        for k, publisher in enumerate(publishers):
            publisher.publish(String(data=f"{k}:{i}"))
    time.sleep(0.5)
    assert recorder.stop() == 0
    (line,) = [x for x in recorder.output().splitlines() if x.startswith(f"  {topic} [")]
    assert "at least 0 dropped (several publishers" in line, line


def test_files_roll_after_max_chunks_so_memory_stays_bounded(tmp_path, monkeypatch) -> None:
    """The writer keeps an index entry per chunk until its file is finished: a file rolls
    after MAX_CHUNKS_PER_FILE chunks (benchmarks/recorder_memory.py measures the memory), and
    no message is lost at a roll."""
    from gpfrl_bringup import recorder
    from gpfrl_bringup.mcap_schemas import message_definition

    monkeypatch.setattr(recorder, "MAX_CHUNKS_PER_FILE", 5)
    kind = "std_msgs/msg/String"
    files = recorder.RollingWriter(recorder.RecorderSettings(output=str(tmp_path)), "t")
    files.add_topic(recorder.TopicStats("/s", kind, message_definition(kind), "[]", 1, 1))
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    for i in range(12):
        files.write("/s", serialize_message(String(data=f"m{i}")), i + 1, i + 1)
        files.flush()  # one chunk each
    files.close()
    assert len(files.paths) == 3
    counts = [_summary(path).statistics.message_count for path in files.paths]
    assert counts == [5, 5, 2]
    assert [s for path in files.paths for s in _strings(path)] == [f"m{i}" for i in range(12)]
    assert not list(tmp_path.glob(".*.reserve"))  # each file's reserve freed when it closed
