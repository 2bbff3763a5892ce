"""``mcap_record``: record ROS 2 topics to MCAP files that rosbag2, Foxglove and rosbags open.

    ros2 run gpfrl_bringup mcap_record --ros-args -p output:=runs/rec [-p topics:="[/ir]"]

Every topic (or those of ``topics``) is subscribed to as soon as a publisher appears (the
graph is polled, so late publishers are recorded too), with ``raw=True`` (the CDR bytes as
received) and the publishers' reliability and durability. A file holds the ``ros2`` profile,
one ``ros2msg`` schema per type with its full definition (:mod:`gpfrl_bringup.mcap_schemas`),
one ``cdr`` channel per topic with its ``offered_qos_profiles``, the messages (log time =
receive time, publish time = source time), then statistics and summary.

Files are ``<output>/<prefix>_<start time>_<index>.mcap``, rolled by size or age. Chunks are
small and written out at once, and the open chunk is also closed every ``flush_period`` s,
so a crash loses at most that; SIGINT and SIGTERM finish the file and exit 0.

Drops: a gap in a publisher's sequence numbers (the subscription queue overflowed, or the
middleware lost a sample) and the middleware's message-lost events are counted per topic,
warned about as they happen and summed up at exit.
"""

from __future__ import annotations

import sys
import threading
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType, Writer
from rclpy.event_handler import QoSMessageLostInfo, SubscriptionEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from gpfrl_bringup import mcap_io
from gpfrl_bringup.mcap_schemas import (
    MESSAGE_ENCODING,
    PROFILE,
    SCHEMA_ENCODING,
    SchemaError,
    message_class,  # type names resolved in the ament index only; importable from here too
    message_definition,
)
from gpfrl_ros import declare, param, run, spin_until

LIBRARY = "gpfrl_bringup mcap_record"
_NO_SEQUENCE = (None, 0, 2**64 - 1)  # what an RMW without publication sequence numbers gives

_COMPRESSION = {
    "none": CompressionType.NONE,
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
}


@dataclass
class TopicStats:
    """One recorded topic: what it is, and what came (and did not come) through."""

    topic: str
    type_name: str
    schema: str
    qos_yaml: str
    publishers: int = 0
    received: int = 0
    gaps: int = 0  # messages missing between a publisher's sequence numbers
    lost_events: int = 0  # messages the middleware reported lost
    reported: int = 0  # drops already warned about
    last_sequence: int | None = None

    @property
    def dropped(self) -> int:
        """Messages that did not reach the file. A sample the middleware reports lost also
        leaves a sequence gap, so the two counts overlap: the larger one is the estimate
        (sequence gaps are exact with one publisher; with several only events count)."""
        return max(self.gaps, self.lost_events)


def _topic_names(names: tuple[str, ...]) -> str | None:
    bad = [n for n in names if not n or " " in n]
    return f"bad topic name {bad[0]!r}" if bad else None


@dataclass(frozen=True)
class RecorderSettings:
    """The recorder's parameters."""

    output: str = param(
        "runs/rec",
        "folder the .mcap files go to",
        check=lambda v: None if v.strip() else "must name a folder",
    )
    prefix: str = param(
        "rec",
        "file name prefix: <prefix>_<time>_<index>.mcap",
        check=lambda v: None if v and "/" not in v else "must be a file name",
    )
    topics: tuple[str, ...] = param((), "topics to record; empty: every topic", check=_topic_names)
    exclude: tuple[str, ...] = param((), "topics never to record", check=_topic_names)
    include_hidden: bool = param(False, "also record hidden topics (/_...)")
    max_file_bytes: int = param(
        0, "start a new file past this size (bytes; 0: no limit)", minimum=0
    )
    max_file_seconds: float = param(
        0.0, "start a new file after this long (s; 0: no limit)", minimum=0.0
    )
    chunk_size: int = param(
        64 * 1024, "chunk size (bytes): at most this much is lost on a crash", minimum=1
    )
    flush_period: float = param(
        1.0, "close the open chunk this often (s; 0: only when full)", minimum=0.0
    )
    compression: str = param("none", "chunk compression", choices=tuple(_COMPRESSION))
    queue_depth: int = param(1000, "subscription queue depth per topic", minimum=1)
    discovery_period: float = param(0.2, "how often to look for new topics (s)", minimum=0.01)


class RollingWriter:
    """MCAP files written one after the other, each complete in itself.

    Every file holds the schema and channel of every topic known when it was opened (and of
    those added later). A file rolls once it holds ``max_bytes`` (it grows a chunk at a time,
    so it may pass the limit by one chunk) or is ``max_seconds`` old.
    """

    def __init__(self, settings: RecorderSettings, stamp: str) -> None:
        self.settings = settings
        self.stamp = stamp
        self.index = -1
        self.paths: list[Path] = []
        self._topics: dict[str, TopicStats] = {}
        self._channel_ids: dict[str, int] = {}
        self._schema_ids: dict[str, int] = {}
        self._messages = 0
        self._writer: Writer | None = None
        self._stream: Any = None
        self._opened = 0.0
        self._position = 0
        Path(settings.output).mkdir(parents=True, exist_ok=True)
        self._open()

    @property
    def path(self) -> Path:
        return self.paths[-1]

    def _open(self) -> None:
        self.index += 1
        name = f"{self.settings.prefix}_{self.stamp}_{self.index:04d}.mcap"
        path = Path(self.settings.output) / name
        self._stream = path.open("xb")  # never overwrite a recording
        self.paths.append(path)
        self._writer = Writer(
            self._stream,
            chunk_size=self.settings.chunk_size,
            compression=_COMPRESSION[self.settings.compression],
        )
        self._writer.start(profile=PROFILE, library=LIBRARY)
        self._channel_ids.clear()
        self._schema_ids.clear()
        self._messages = 0
        self._opened = time.monotonic()
        for stats in self._topics.values():
            self._register(stats)
        self._writer.flush()  # header, schemas and channels on disk at once
        self._position = self._stream.tell()

    def _register(self, stats: TopicStats) -> None:
        assert self._writer is not None
        schema_id = self._schema_ids.get(stats.type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(
                stats.type_name, SCHEMA_ENCODING, stats.schema.encode()
            )
            self._schema_ids[stats.type_name] = schema_id
        self._channel_ids[stats.topic] = self._writer.register_channel(
            stats.topic, MESSAGE_ENCODING, schema_id, {"offered_qos_profiles": stats.qos_yaml}
        )

    def add_topic(self, stats: TopicStats) -> None:
        """Give ``stats.topic`` a channel in this file and every later one."""
        self._topics[stats.topic] = stats
        self._register(stats)

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int) -> None:
        """Add a message; writes a full chunk through to the file at once."""
        assert self._writer is not None
        self._maybe_roll()
        self._writer.add_message(
            self._channel_ids[topic],
            log_time,
            data,
            publish_time,
            sequence=self._messages & 0xFFFFFFFF,
        )
        self._messages += 1
        position = self._stream.tell()
        if position != self._position:  # a chunk went out: push it past Python's buffer
            self._stream.flush()
            self._position = position

    def flush(self) -> None:
        """Close the open chunk and write everything out (called every ``flush_period`` s)."""
        if self._writer is not None:
            self._maybe_roll()
            self._writer.flush()
            self._position = self._stream.tell()

    def _maybe_roll(self) -> None:
        limit_bytes, limit_seconds = self.settings.max_file_bytes, self.settings.max_file_seconds
        if self._messages == 0:
            return
        full = limit_bytes > 0 and self._stream.tell() >= limit_bytes
        old = limit_seconds > 0 and time.monotonic() - self._opened >= limit_seconds
        if full or old:
            self._finish()
            self._open()

    def _finish(self) -> None:
        if self._writer is None:
            return
        dropped = {s.topic: s.dropped for s in self._topics.values() if s.dropped}
        self._writer.add_metadata(
            "gpfrl_recorder",
            {
                "messages_in_file": str(self._messages),
                "dropped_so_far": str(sum(dropped.values())),
                **{f"dropped_so_far:{t}": str(n) for t, n in dropped.items()},
            },
        )
        self._writer.finish()
        self._stream.close()
        self._writer = None

    def close(self) -> None:
        """Finish the current file: statistics, summary, footer."""
        self._finish()


class McapRecorder(Node):
    """Records topics to MCAP (see the module documentation for the parameters' meaning)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("mcap_recorder", **kwargs)
        self.settings = declare(self, RecorderSettings)
        self._wanted = {self.resolve_topic_name(t) for t in self.settings.topics}
        self._excluded = {self.resolve_topic_name(t) for t in self.settings.exclude}
        self.stats: dict[str, TopicStats] = {}
        self._skipped: set[str] = set()  # topics reported as not recordable
        stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
        self.files = RollingWriter(self.settings, stamp)
        self._finished = False
        self.get_logger().info(
            f"recording {'every topic' if not self._wanted else sorted(self._wanted)} "
            f"to {self.files.path}"
        )
        self.create_timer(self.settings.discovery_period, self._discover)
        if self.settings.flush_period > 0:
            self.create_timer(self.settings.flush_period, self._flush)
        self._discover()

    # --- topics ----------------------------------------------------------------------------

    def _selected(self, topic: str) -> bool:
        if topic in self._excluded:
            return False
        if self._wanted:
            return topic in self._wanted
        hidden = any(part.startswith("_") for part in topic.split("/"))
        return self.settings.include_hidden or not hidden

    def _discover(self) -> None:
        """Subscribe to every selected topic that has a publisher and is not recorded yet."""
        for topic, types in self.get_topic_names_and_types():
            stats = self.stats.get(topic)
            if stats is not None:
                stats.publishers = self.count_publishers(topic)
                continue
            if topic in self._skipped or not self._selected(topic):
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue  # only subscribers so far: no QoS to match, wait for a publisher
            if len(types) != 1:
                self._skip(topic, f"it has several types {types}")
                continue
            self._subscribe(topic, types[0], publishers)

    def _skip(self, topic: str, why: str) -> None:
        self._skipped.add(topic)
        self.get_logger().warning(f"not recording {topic}: {why}")

    def _subscribe(self, topic: str, type_name: str, publishers: list[Any]) -> None:
        try:
            msg_type = message_class(type_name)
            schema = message_definition(type_name)
        except (ImportError, AttributeError, ValueError, SchemaError) as error:
            self._skip(topic, f"type {type_name} is not available here ({error})")
            return
        offered = [p.qos_profile for p in publishers]
        reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
        latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=self.settings.queue_depth,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        )
        stats = TopicStats(topic, type_name, schema, mcap_io.qos_to_yaml(offered), len(offered))
        self.stats[topic] = stats
        self.files.add_topic(stats)

        def on_message(data: bytes, info: dict[str, Any]) -> None:
            self._record(stats, data, info)

        def on_lost(info: QoSMessageLostInfo) -> None:
            stats.lost_events += info.total_count_change

        self.create_subscription(
            msg_type,
            topic,
            on_message,
            qos,
            raw=True,
            event_callbacks=SubscriptionEventCallbacks(message_lost=on_lost),
        )
        self.get_logger().info(
            f"subscribed to {topic} [{type_name}] ({qos.reliability.name.lower()}, "
            f"{qos.durability.name.lower()}, depth {qos.depth})"
        )

    # --- messages --------------------------------------------------------------------------

    def _record(self, stats: TopicStats, data: bytes, info: dict[str, Any]) -> None:
        log_time = info.get("received_timestamp") or time.time_ns()
        publish_time = info.get("source_timestamp") or log_time
        sequence = info.get("publication_sequence_number")
        if sequence not in _NO_SEQUENCE:
            last = stats.last_sequence
            # Sequence numbers are per publisher: gaps only mean drops with one publisher.
            if last is not None and sequence > last + 1 and stats.publishers == 1:
                stats.gaps += sequence - last - 1
            stats.last_sequence = sequence
        stats.received += 1
        self.files.write(stats.topic, bytes(data), log_time, publish_time)

    def _flush(self) -> None:
        self.files.flush()
        for stats in self.stats.values():
            if stats.dropped > stats.reported:
                self.get_logger().warning(
                    f"dropped {stats.dropped - stats.reported} messages on {stats.topic} "
                    f"(total {stats.dropped} dropped, {stats.received} recorded)"
                )
                stats.reported = stats.dropped

    # --- end -------------------------------------------------------------------------------

    def summary(self) -> str:
        """One line per topic: recorded and dropped messages."""
        lines = [
            f"recorded {sum(s.received for s in self.stats.values())} messages on "
            f"{len(self.stats)} topics, dropped {sum(s.dropped for s in self.stats.values())}, "
            f"in {len(self.files.paths)} file(s): {', '.join(str(p) for p in self.files.paths)}"
        ]
        for s in sorted(self.stats.values(), key=lambda s: s.topic):
            lines.append(f"  {s.topic} [{s.type_name}]: {s.received} recorded, {s.dropped} dropped")
        return "\n".join(lines)

    def received(self) -> int:
        """Messages recorded so far, over every topic."""
        return sum(s.received for s in self.stats.values())

    def drain(self, executor: Any, budget: float = 1.0) -> None:
        """Record what the subscriptions hold already (at most ``budget`` s), before closing."""
        deadline = time.monotonic() + budget
        idle = 0
        while idle < 3 and time.monotonic() < deadline:
            before = self.received()
            executor.spin_once(timeout_sec=0.01)
            idle = idle + 1 if self.received() == before else 0

    def close(self) -> None:
        """Finish the current file and report; safe to call twice."""
        if self._finished:
            return
        self._finished = True
        self.files.close()
        self.get_logger().info(self.summary())


def _record(recorder: McapRecorder, stop: threading.Event) -> int:
    """Record until a stop signal, then what the subscriptions still hold."""
    executor = SingleThreadedExecutor()
    executor.add_node(recorder)
    try:
        spin_until(recorder, stop, executor)
        recorder.drain(executor)  # on the same executor: what its subscriptions still hold
    finally:
        executor.shutdown()
    return 0


def main(args: list[str] | None = None) -> int:
    """Entry point of ``mcap_record``: record until a stop signal, finish the file, exit 0."""
    return run("mcap_record", McapRecorder, args, body=_record)


if __name__ == "__main__":
    sys.exit(main())
