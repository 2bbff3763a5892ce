"""``mcap_record``: record ROS 2 topics to MCAP files that rosbag2, Foxglove and rosbags open.

    ros2 run gpfrl_bringup mcap_record --ros-args -p output:=runs/rec [-p topics:="[/ir]"]

Every topic (or those of ``topics``) is subscribed to as soon as a publisher appears (the
graph is polled, so late publishers are recorded too), with ``raw=True`` (the CDR bytes as
received) and the publishers' reliability and durability. A file holds the ``ros2`` profile,
one ``ros2msg`` schema per type with its full definition (:mod:`gpfrl_bringup.mcap_schemas`),
one ``cdr`` channel per topic with its ``offered_qos_profiles``, the messages (log time =
receive time, publish time = source time), then statistics and summary. With ``use_sim_time``
the log time is the node's clock at receipt, the simulated time of ``/clock`` (as ``ros2 bag
record --use-sim-time`` does), so that a recording of a simulated graph has one time base; the
publish time stays the middleware's source time (wall clock). The recorder's own timers run on
the steady clock.

Files are ``<output>/<prefix>_<start time>_<index>.mcap``, rolled by size or age, and after
:data:`MAX_CHUNKS_PER_FILE` chunks (so the memory of a week-long recording stays bounded).
Chunks are small and written out at once, and the open chunk is also closed every
``flush_period`` s (from the first message on), so a crash loses at most that; every stop
signal (SIGINT, SIGTERM, SIGHUP, SIGQUIT) finishes the file and exits 0.

A full disk (or any failed write) does not lose the file: beside each file a small reserve
(``.<name>.reserve``) holds the room its ending needs; when a write fails, the reserve is
freed, the file finished (standard readers open it) and the recorder stops with one line
naming the file and the messages in it, exit code 1.

Drops: a gap in a publisher's sequence numbers (the subscription queue overflowed, or the
middleware lost a sample) and the middleware's message-lost events are counted per topic,
warned about as they happen and summed up at exit.
"""

from __future__ import annotations

import contextlib
import difflib
import errno
import os
import sys
import threading
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType, Writer
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import QoSMessageLostInfo, SubscriptionEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from gpfrl_bringup import mcap_io
from gpfrl_bringup.mcap_schemas import (
    MESSAGE_ENCODING,
    PROFILE,
    SCHEMA_ENCODING,
    SchemaError,
    message_class,  # type names resolved in the ament index only; importable from here too
    message_definition,
)
from gpfrl_bringup.topics import matching_qos, selected
from gpfrl_ros import declare, param, run, spin_until

LIBRARY = "gpfrl_bringup mcap_record"
_NO_SEQUENCE = (None, 0, 2**64 - 1)  # what an RMW without publication sequence numbers gives
UNSEEN_GRACE = 2.0  # s after start: requested topics still not on the graph are named

_COMPRESSION = {
    "none": CompressionType.NONE,
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
}


class WriteFailed(OSError):
    """A recording could not be written (``path``, ``messages`` in the file, ``finished``:
    whether it still got its summary and footer)."""

    def __init__(self, path: Path, cause: OSError, messages: int, finished: bool) -> None:
        why = cause.strerror or str(cause)
        state = ("the file finished (standard readers open it)" if finished else
                 "the file ends after its last whole chunk: mcap_recover finishes it")  # fmt: skip
        self.message = f"cannot write {path}: {why}; {messages} messages written, {state}"
        super().__init__(cause.errno or errno.EIO, self.message)
        self.path, self.messages, self.finished = path, messages, finished

    def __str__(self) -> str:
        return self.message


class ReservedFile:
    """A recording's file, written only at :meth:`flush`, with room kept on its disk for the
    ending (summary and footer) in a reserve file beside it.

    The writer's records are kept in memory until :meth:`flush` writes them out (at most a
    chunk); :attr:`durable` is how far the file is known to be written. When a write fails
    (a full disk), :meth:`release` frees the reserve so that the rest and the ending fit.
    """

    def __init__(self, path: Path, reserve: int) -> None:
        self.path = path
        self.reserve_path = path.with_name(f".{path.name}.reserve")
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)  # never overwrite
        self._pending = bytearray()
        self._position = 0
        self.durable = 0
        self.reserved = 0
        self.grow_reserve(reserve)

    def grow_reserve(self, size: int) -> None:
        """Keep at least ``size`` bytes reserved (raises ``OSError`` when the disk has not)."""
        if size <= self.reserved:
            return
        fd = os.open(self.reserve_path, os.O_WRONLY | os.O_CREAT, 0o600)
        try:
            try:
                os.posix_fallocate(fd, 0, size)
            except OSError as error:
                if error.errno not in (errno.EOPNOTSUPP, errno.EINVAL):
                    raise
                os.pwrite(fd, b"\0" * (size - self.reserved), self.reserved)  # no fallocate
        finally:
            os.close(fd)
        self.reserved = size

    def release(self) -> None:
        """Free the reserve (never raises)."""
        if self.reserved:
            self.reserved = 0
            with contextlib.suppress(OSError):
                os.unlink(self.reserve_path)

    # the stream the mcap writer writes to
    def write(self, data: bytes) -> int:
        self._pending += data
        self._position += len(data)
        return len(data)

    def tell(self) -> int:
        return self._position

    def flush(self) -> None:
        """Write out what is pending (raises ``OSError``; what was written stays written)."""
        while self._pending:
            written = os.write(self._fd, self._pending)
            del self._pending[:written]
        self.durable = self._position

    def truncate_to_durable(self) -> None:
        """Cut a record written in part (never raises)."""
        self._pending.clear()
        with contextlib.suppress(OSError):
            os.ftruncate(self._fd, self.durable)

    def close(self) -> None:
        """Sync and close the file, free the reserve (raises ``OSError`` if the sync fails)."""
        try:
            os.fsync(self._fd)
        finally:
            os.close(self._fd)
            self.release()


@dataclass
class TopicStats:
    """One recorded topic: what it is, and what came (and did not come) through."""

    topic: str
    type_name: str
    schema: str
    qos_yaml: str
    publishers: int = 0
    most_publishers: int = 0  # the most publishers seen at once
    received: int = 0
    gaps: int = 0  # messages missing between a publisher's sequence numbers
    lost_events: int = 0  # messages the middleware reported lost
    reported: int = 0  # drops already warned about
    last_sequence: int | None = None

    @property
    def dropped(self) -> int:
        """Messages that did not reach the file. A sample the middleware reports lost also
        leaves a sequence gap, so the two counts overlap: the larger one is the estimate
        (sequence gaps are exact with one publisher; with several only events count, see
        :attr:`at_least`)."""
        return max(self.gaps, self.lost_events)

    @property
    def at_least(self) -> bool:
        """Whether :attr:`dropped` is only a lower bound: the topic had several publishers,
        whose sequence numbers rclpy does not tell apart (its message info names no
        publisher), so their gaps cannot be counted."""
        return self.most_publishers > 1

    def dropped_text(self) -> str:
        return f"at least {self.dropped}" if self.at_least else str(self.dropped)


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


#: Bytes kept free beside a file for its ending, besides two chunks and the chunk indexes:
#: schemas, channels, statistics and metadata (a few KiB each; generous).
RESERVE_BASE = 1 << 20
RESERVE_PER_CHUNK = 128  # bytes of the ending per chunk written (its chunk index), generous
RESERVE_STEP = 256 * 1024  # the reserve grows by at least this much at a time
#: A file rolls after this many chunks: the writer keeps an index entry of about 2 KB per
#: chunk in memory until the file is finished (for its summary), so this bounds the
#: recorder's memory (about 16 MB) however long it runs (a chunk a second: 2.3 hours a file).
MAX_CHUNKS_PER_FILE = 8192


class RollingWriter:
    """MCAP files written one after the other, each complete in itself.

    Every file holds the schema and channel of every topic known when it was opened (and of
    those added later). A file rolls once it holds ``max_bytes`` (it grows a chunk at a time,
    so it may pass the limit by one chunk), is ``max_seconds`` old or holds
    :data:`MAX_CHUNKS_PER_FILE` chunks (the bound on the memory its index takes). A write that fails
    (:class:`ReservedFile`) finishes the file in the reserved room and raises
    :class:`WriteFailed`; nothing is written after it.
    """

    def __init__(self, settings: RecorderSettings, stamp: str) -> None:
        self.settings = settings
        self.stamp = stamp
        self.index = -1
        self.paths: list[Path] = []
        self.failed: WriteFailed | None = None
        self._topics: dict[str, TopicStats] = {}
        self._channel_ids: dict[str, int] = {}
        self._schema_ids: dict[str, int] = {}
        self._messages = 0
        self._durable_messages = 0  # messages in the part of the file known to be written
        self._chunks = 0
        self._writer: Writer | None = None
        self._stream: ReservedFile | None = None
        self._opened = 0.0
        self._position = 0
        Path(settings.output).mkdir(parents=True, exist_ok=True)
        self._open()

    @property
    def path(self) -> Path:
        return self.paths[-1]

    def _reserve_needed(self) -> int:
        channels = max(1, len(self._topics))
        schemas = sum(len(s.schema) + len(s.qos_yaml) + 256 for s in self._topics.values())
        return (RESERVE_BASE + 2 * self.settings.chunk_size + schemas
                + self._chunks * (RESERVE_PER_CHUNK + 16 * channels))  # fmt: skip

    def _open(self) -> None:
        self.index += 1
        name = f"{self.settings.prefix}_{self.stamp}_{self.index:04d}.mcap"
        path = Path(self.settings.output) / name
        self._chunks = self._messages = self._durable_messages = 0
        try:
            self._stream = ReservedFile(path, self._reserve_needed())
        except OSError as error:
            with contextlib.suppress(OSError):
                if path.stat().st_size == 0:
                    path.unlink()  # nothing in it: not left behind as a recording
            raise OSError(error.errno, f"cannot start {path}: {error.strerror or error}") from None
        self.paths.append(path)
        self._writer = Writer(
            self._stream,
            chunk_size=self.settings.chunk_size,
            compression=_COMPRESSION[self.settings.compression],
        )
        self._writer.start(profile=PROFILE, library=LIBRARY)
        self._channel_ids.clear()
        self._schema_ids.clear()
        self._opened = time.monotonic()
        for stats in self._topics.values():
            self._register(stats)
        self._commit()  # header, schemas and channels on disk at once

    def _commit(self) -> None:
        """Write out what the writer produced; a failed write finishes the file and raises
        :class:`WriteFailed`."""
        assert self._stream is not None
        try:
            self._stream.flush()
            self._durable_messages = self._messages
            needed = self._reserve_needed()
            if needed > self._stream.reserved:
                self._stream.grow_reserve(needed + RESERVE_STEP)
        except OSError as error:
            self._fail(error)
        self._position = self._stream.tell()

    def _fail(self, error: OSError) -> None:
        """Finish the file in its reserved room after ``error``; raise :class:`WriteFailed`."""
        stream, path = self._stream, self.path
        assert stream is not None
        stream.release()
        finished = False
        try:
            stream.flush()  # the rest of what failed
            self._end_file()
            finished = True
        except OSError:
            stream.truncate_to_durable()  # the file ends after its last whole record
            with contextlib.suppress(OSError):
                stream.close()
        self._writer = self._stream = None
        messages = self._messages if finished else self._durable_messages
        self.failed = WriteFailed(path, error, messages, finished)
        raise self.failed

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
        if self._writer is not None:
            self._register(stats)

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int) -> None:
        """Add a message; writes a full chunk through to the file at once (raises
        :class:`WriteFailed`; after a failure nothing more is written)."""
        if self._writer is None:
            return
        self._maybe_roll()
        assert self._writer is not None and self._stream is not None
        self._writer.add_message(
            self._channel_ids[topic],
            log_time,
            data,
            publish_time,
            sequence=self._messages & 0xFFFFFFFF,
        )
        self._messages += 1
        if self._stream.tell() != self._position:  # a chunk went out: write it through
            self._chunks += 1
            self._commit()

    def flush(self) -> None:
        """Close the open chunk and write everything out (called every ``flush_period`` s)."""
        if self._writer is not None:
            self._maybe_roll()
            assert self._writer is not None
            if self._messages > self._durable_messages:
                self._chunks += 1
            # the chunk into the stream; a failed write stays pending, and _commit writes it
            # or finishes the file
            with contextlib.suppress(OSError):
                self._writer.flush()
            self._commit()

    def _maybe_roll(self) -> None:
        limit_bytes, limit_seconds = self.settings.max_file_bytes, self.settings.max_file_seconds
        if self._messages == 0 or self._stream is None:
            return
        full = limit_bytes > 0 and self._stream.tell() >= limit_bytes
        old = limit_seconds > 0 and time.monotonic() - self._opened >= limit_seconds
        if full or old or self._chunks >= MAX_CHUNKS_PER_FILE:
            try:
                self._end_file()
            except OSError as error:
                self._fail(error)
            self._open()

    def _end_file(self) -> None:
        """The metadata, summary and footer; the file written out, synced and closed (raises
        ``OSError``)."""
        assert self._writer is not None and self._stream is not None
        dropped = {s.topic: s.dropped for s in self._topics.values() if s.dropped}
        several = sorted(s.topic for s in self._topics.values() if s.publishers > 1)
        self._writer.add_metadata(
            "gpfrl_recorder",
            {
                "messages_in_file": str(self._messages),
                "dropped_so_far": str(sum(dropped.values())),
                **{f"dropped_so_far:{t}": str(n) for t, n in dropped.items()},
                # with several publishers a topic's drops are a lower bound (lost events only)
                **({"dropped_at_least": ",".join(several)} if several else {}),
            },
        )
        self._writer.finish()
        self._stream.flush()
        self._stream.close()
        self._writer = self._stream = None

    def close(self) -> None:
        """Finish the current file: statistics, summary, footer (raises
        :class:`WriteFailed`)."""
        if self._writer is None:
            return
        try:
            self._end_file()
        except OSError as error:
            self._fail(error)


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
        self.failure: WriteFailed | None = None
        self.stop_event: threading.Event | None = None  # set by the body: stops the recording
        self._flushed_at = time.monotonic()
        self.get_logger().info(
            f"recording {'every topic' if not self._wanted else sorted(self._wanted)} "
            f"to {self.files.path}"
        )
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.settings.discovery_period, self._discover, clock=steady)
        if self.settings.flush_period > 0:
            self.create_timer(self.settings.flush_period, self._flush, clock=steady)
        self._discover()
        self._grace = self.create_timer(UNSEEN_GRACE, self._warn_unseen, clock=steady)

    def unseen(self) -> list[str]:
        """Requested topics (``topics``) never seen with a publisher."""
        return sorted(self._wanted - set(self.stats) - self._skipped)

    def _warn_unseen(self, final: bool = False) -> None:
        """Say which requested topics never appeared, with similar names on the graph."""
        self._grace.cancel()
        unseen = self.unseen()
        if not unseen:
            return
        graph = [name for name, _ in self.get_topic_names_and_types()]
        hints = []
        for topic in unseen:
            last = topic.rstrip("/").rsplit("/", 1)[-1]
            close = [name for name in graph  # under it, or the same last name elsewhere
                     if name.startswith(topic.rstrip("/") + "/") or last in name.split("/")]
            close += [n for n in difflib.get_close_matches(topic, graph, n=3, cutoff=0.6)
                      if n not in close]  # fmt: skip
            close = close[:3]
            hints.append(f"{topic}" + (f" (on the graph: {', '.join(close)})" if close else ""))
        when = "were never seen" if final else f"are not on the graph after {UNSEEN_GRACE:g} s"
        self.get_logger().warning(f"requested topics {when}: {'; '.join(hints)}"
                                  + ("" if final else " (recorded if they appear)"))  # fmt: skip

    # --- topics ----------------------------------------------------------------------------

    def _selected(self, topic: str) -> bool:
        return selected(topic, self._wanted, self._excluded, self.settings.include_hidden)

    def _discover(self) -> None:
        """Subscribe to every selected topic that has a publisher and is not recorded yet."""
        for topic, types in self.get_topic_names_and_types():
            stats = self.stats.get(topic)
            if stats is not None:
                stats.publishers = self.count_publishers(topic)
                stats.most_publishers = max(stats.most_publishers, stats.publishers)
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
        qos = matching_qos(offered, self.settings.queue_depth)
        stats = TopicStats(topic, type_name, schema, mcap_io.qos_to_yaml(offered), len(offered),
                           len(offered))  # fmt: skip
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
        if self.failure is not None:
            return  # the file is finished: nothing more is written
        received = info.get("received_timestamp") or time.time_ns()
        log_time = self.get_clock().now().nanoseconds if self.sim_time else received
        publish_time = info.get("source_timestamp") or received
        sequence = info.get("publication_sequence_number")
        if sequence not in _NO_SEQUENCE:
            last = stats.last_sequence
            # Sequence numbers are per publisher: gaps only mean drops with one publisher.
            if last is not None and sequence > last + 1 and stats.publishers == 1:
                stats.gaps += sequence - last - 1
            stats.last_sequence = sequence
        try:
            self.files.write(stats.topic, bytes(data), log_time, publish_time)
        except WriteFailed as failed:
            self._write_failed(failed)
            return
        stats.received += 1
        period = self.settings.flush_period
        if period > 0 and time.monotonic() - self._flushed_at >= period:
            self._flush()  # on a busy graph too: the timer may come late behind the messages

    def _write_failed(self, failed: WriteFailed) -> None:
        """One line naming the file and what it holds; the recording stops (exit code 1)."""
        if self.failure is None:
            self.failure = failed
            self.get_logger().error(str(failed))
        if self.stop_event is not None:
            self.stop_event.set()

    def _flush(self) -> None:
        self._flushed_at = time.monotonic()
        if self.failure is not None:
            return
        try:
            self.files.flush()
        except WriteFailed as failed:
            self._write_failed(failed)
            return
        for stats in self.stats.values():
            if stats.dropped > stats.reported:
                self.get_logger().warning(
                    f"dropped {stats.dropped - stats.reported} messages on {stats.topic} "
                    f"(total {stats.dropped_text()} dropped, {stats.received} recorded)"
                )
                stats.reported = stats.dropped

    # --- end -------------------------------------------------------------------------------

    def summary(self) -> str:
        """One line per topic: recorded and dropped messages."""
        dropped = sum(s.dropped for s in self.stats.values())
        at_least = "at least " if any(s.at_least for s in self.stats.values()) else ""
        lines = [
            f"recorded {sum(s.received for s in self.stats.values())} messages on "
            f"{len(self.stats)} topics, dropped {at_least}{dropped}, "
            f"in {len(self.files.paths)} file(s): {', '.join(str(p) for p in self.files.paths)}"
        ]
        for s in sorted(self.stats.values(), key=lambda s: s.topic):
            lines.append(f"  {s.topic} [{s.type_name}]: {s.received} recorded, "
                         f"{s.dropped_text()} dropped"
                         + (" (several publishers: only the middleware's lost-message events "
                            "count)" if s.at_least else ""))  # fmt: skip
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

    def close(self) -> int:
        """Finish the current file and report; safe to call twice. 1 when a write failed."""
        if self._finished:
            return 1 if self.failure else 0
        self._finished = True
        if self.failure is None:
            try:
                self.files.close()
            except WriteFailed as failed:
                self._write_failed(failed)
        self.get_logger().info(self.summary())
        self._warn_unseen(final=True)
        return 1 if self.failure else 0


def _record(recorder: McapRecorder, stop: threading.Event) -> int:
    """Record until a stop signal, then what the subscriptions still hold."""
    recorder.stop_event = stop  # a failed write stops the recording
    executor = SingleThreadedExecutor()
    executor.add_node(recorder)
    try:
        spin_until(recorder, stop, executor)
        recorder.drain(executor)  # on the same executor: what its subscriptions still hold
    finally:
        executor.shutdown()
    return 0


def main(args: list[str] | None = None) -> int:
    """Entry point of ``mcap_record``: record until a stop signal, finish the file, exit 0 (1
    when a write failed, 2 for a bad parameter)."""
    return run("mcap_record", McapRecorder, args, body=_record)


if __name__ == "__main__":
    sys.exit(main())
