"""``mcap_play``: republish a recording's topics with their original timing.

    ros2 run gpfrl_bringup mcap_play --ros-args -p input:=runs/rec [-p rate:=2.0] [-p loop:=true]

``input`` is one ``.mcap`` file or a folder of them (played in name order, as the recorder
names them). Messages go out in log-time order, spaced as they were recorded divided by
``rate``, as the recorded bytes (no decoding), each topic with a publisher whose QoS follows
the recorded ``offered_qos_profiles``. ``topics`` selects topics (empty: all); remap them as
usual (``-r /ir:=/ir_replay``). With ``wait_for_subscribers`` > 0 playback starts once every
played topic has that many subscribers (or after ``wait_timeout`` s, with a warning). A file
whose recorder died (no footer) is played up to its last complete chunk. Exits 0 at the end
(``loop`` plays again and again), and at once on SIGINT or SIGTERM.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from gpfrl_bringup import mcap_io
from gpfrl_bringup.mcap_schemas import SchemaError, split_type
from gpfrl_bringup.recorder import message_class
from gpfrl_ros import ParameterError, declare, param, run


@dataclass(frozen=True)
class PlayerSettings:
    """The player's parameters (``input`` is required: checked by the node)."""

    input: str = param("", "a .mcap file, or a folder of them (played by name)")
    rate: float = param(1.0, "speed factor (2: twice as fast)", above=0.0)
    topics: tuple[str, ...] = param((), "topics to play; empty: every recorded topic")
    loop: bool = param(False, "play again from the start at the end")
    queue_depth: int = param(1000, "publisher queue depth", minimum=1)
    wait_for_subscribers: int = param(
        0, "start once every played topic has this many subscribers (0: at once)", minimum=0
    )
    wait_timeout: float = param(10.0, "longest wait for subscribers (s)", minimum=0.0)


def recording(source: str) -> list[Path]:
    """The files of ``input``; raises :class:`ParameterError` naming it."""
    if not source:
        raise ParameterError("parameter 'input': is required (a file or folder)")
    try:
        return mcap_io.recording_files(source)
    except FileNotFoundError as error:
        raise ParameterError(f"parameter 'input': {error}") from None


def recorded_qos(channel: Channel, depth: int) -> QoSProfile:
    """The publisher QoS for a recorded channel: reliable and transient-local where every
    recorded publisher was (as rosbag2 plays), keep-last ``depth``."""
    offered = mcap_io.qos_from_yaml(channel.metadata.get("offered_qos_profiles", ""))
    reliable = bool(offered) and all(p.get("reliability") == "reliable" for p in offered)
    latched = bool(offered) and all(p.get("durability") == "transient_local" for p in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE
        if reliable or not offered
        else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def iter_file(path: Path) -> Iterator[tuple[Channel, Schema | None, Message]]:
    """A file's messages in log-time order; an unfinished file in file (receive) order."""
    with path.open("rb") as stream:
        try:
            reader = make_reader(stream)
            summary = reader.get_summary()
        except (McapError, EOFError, ValueError):
            summary = None
        if summary is not None:
            for schema, channel, message in reader.iter_messages(log_time_order=True):
                yield channel, schema, message
            return
        stream.seek(0)
        contents = mcap_io.FileContents()
        yield from mcap_io.read_messages(stream, contents)
        if not contents.complete:
            print(
                f"mcap_play: {path} was not finished; played up to its last complete chunk "
                f"({contents.error})",
                file=sys.stderr,
                flush=True,
            )


class McapPlayer(Node):
    """Publishes recorded messages (see the module documentation for the parameters)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("mcap_player", **kwargs)
        self.settings = declare(self, PlayerSettings)
        self.files = recording(self.settings.input)
        self.stop = threading.Event()  # run() hands over its own (_play)
        self._wanted = {self.resolve_topic_name(t) for t in self.settings.topics}
        self._outputs: dict[str, Any] = {}
        self._skipped: set[str] = set()
        self.published = 0
        self._prepare()

    def _prepare(self) -> None:
        """Create the publishers of every selected topic of every file, before playing."""
        for path in self.files:
            with path.open("rb") as stream:
                contents = mcap_io.FileContents()
                try:
                    summary = make_reader(stream).get_summary()
                except (McapError, EOFError, ValueError):
                    summary = None
                if summary is not None:
                    channels, schemas = summary.channels.values(), summary.schemas
                else:  # unfinished: the channels are in the data section
                    stream.seek(0)
                    for _ in mcap_io.read_messages(stream, contents):
                        pass
                    channels, schemas = contents.channels.values(), contents.schemas
                for channel in channels:
                    self._publisher_for(channel, schemas.get(channel.schema_id))
        if not self._outputs:
            raise ParameterError(
                "parameter 'topics': none of the selected topics is in the recording"
                if self._wanted
                else "parameter 'input': the recording holds no playable topic"
            )
        names = ", ".join(sorted(self._outputs))
        self.get_logger().info(
            f"playing {len(self.files)} file(s) at rate {self.settings.rate:g}: {names}"
        )

    def _publisher_for(self, channel: Channel, schema: Schema | None) -> Any:
        topic = channel.topic
        if topic in self._outputs or topic in self._skipped:
            return self._outputs.get(topic)
        if self._wanted and topic not in self._wanted:
            self._skipped.add(topic)
            return None
        try:
            if schema is None:
                raise SchemaError("the channel has no schema")
            package, name = split_type(schema.name)
            msg_type = message_class(f"{package}/msg/{name}")
        except (SchemaError, ImportError, AttributeError) as error:
            self._skipped.add(topic)
            self.get_logger().warning(f"not playing {topic}: {error}")
            return None
        qos = recorded_qos(channel, self.settings.queue_depth)
        publisher = self.create_publisher(msg_type, topic, qos)
        self._outputs[topic] = publisher
        return publisher

    def wait_for_subscribers(self) -> bool:
        """Wait until every publisher has ``wait_for_subscribers`` subscribers (or timeout)."""
        wanted = self.settings.wait_for_subscribers
        deadline = time.monotonic() + self.settings.wait_timeout
        while wanted and not self.stop.is_set():
            missing = [t for t, p in self._outputs.items() if p.get_subscription_count() < wanted]
            if not missing:
                return True
            if time.monotonic() >= deadline:
                self.get_logger().warning(
                    f"starting without {wanted} subscriber(s) on {', '.join(sorted(missing))}"
                )
                return False
            self.stop.wait(0.01)
        return True

    def play_once(self) -> int:
        """Play every file once with the recorded timing; returns the messages published."""
        rate = self.settings.rate
        start_wall: float | None = None
        start_log = 0
        count = 0
        for path in self.files:
            for channel, _schema, message in iter_file(path):
                if self.stop.is_set():
                    return count
                publisher = self._outputs.get(channel.topic)
                if publisher is None:
                    continue
                if start_wall is None:
                    start_wall, start_log = time.monotonic(), message.log_time
                due = start_wall + (message.log_time - start_log) / 1e9 / rate
                delay = due - time.monotonic()
                if delay > 0 and self.stop.wait(delay):
                    return count
                publisher.publish(message.data)
                count += 1
        return count

    def play(self) -> int:
        """Play (and loop, if asked) until the end or ``stop``; returns the messages published."""
        self.wait_for_subscribers()
        while not self.stop.is_set():
            count = self.play_once()
            self.published += count
            if not self.settings.loop or count == 0:
                break
        for topic, publisher in self._outputs.items():  # reliable: let the tail arrive
            reliable = publisher.qos_profile.reliability == ReliabilityPolicy.RELIABLE
            if reliable and not publisher.wait_for_all_acked(Duration(seconds=2.0)):
                self.get_logger().warning(f"not every message on {topic} was acknowledged")
        self.get_logger().info(f"published {self.published} messages")
        return self.published


def _play(player: McapPlayer, stop: threading.Event) -> int:
    player.stop = stop
    player.play()
    return 0


def main(args: list[str] | None = None) -> int:
    """Entry point of ``mcap_play``: play the recording, exit 0 at its end or on a signal."""
    return run("mcap_play", McapPlayer, args, body=_play)


if __name__ == "__main__":
    sys.exit(main())
