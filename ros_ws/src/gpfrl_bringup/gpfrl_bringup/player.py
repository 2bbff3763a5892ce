"""``mcap_play``: republish a recording's topics with their original timing.

    ros2 run gpfrl_bringup mcap_play --ros-args -p input:=runs/rec [-p rate:=2.0] [-p loop:=true]

``input`` is one ``.mcap`` file or a folder of them (played in name order, as the recorder
names them). Messages go out in log-time order, spaced as they were recorded divided by
``rate`` (a pause longer than ``max_gap`` s of recording is cut to it, with a warning), as the
recorded bytes (no decoding), each topic with a publisher whose QoS follows the recorded
``offered_qos_profiles``. ``topics`` selects topics by their recorded names (empty: all);
remaps apply to the publishers only (``-r /ir:=/ir_replay``). With ``wait_for_subscribers``
> 0 playback starts once every played topic has that many subscribers (or after
``wait_timeout`` s, with a warning).

Nothing read is trusted blindly: every chunk's CRC is checked before its messages are played
(a corrupt chunk is reported on one line and skipped, the rest plays); a file whose recorder
died (no footer) is played up to its last complete record; a type name is resolved only among
the ament index's message packages (:func:`~gpfrl_bringup.mcap_schemas.message_class`), so a
topic of any other type is refused with a warning. A file that is not MCAP exits 2 (in a
folder it is skipped with a warning). Exits 0 at the end (``loop`` plays again and again),
and at once on SIGINT or SIGTERM.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.records import Channel, Message, Schema
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from gpfrl_bringup import mcap_io
from gpfrl_bringup.mcap_schemas import SchemaError, message_class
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
    max_gap: float = param(
        5.0, "longest pause played (s of recording): a longer gap is cut to it", above=0.0
    )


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


def iter_file(
    path: Path, report: Callable[[str], None]
) -> Iterator[tuple[Channel, Schema | None, Message]]:
    """A file's messages: in log-time order through the summary of a finished file, in file
    (receive) order for an unfinished one; every chunk CRC-checked, a corrupt one skipped and
    ``report``-ed (one line), as is an unfinished file's end."""

    def corrupt(chunk: mcap_io.CorruptChunk) -> None:
        report(chunk.describe(path))

    with path.open("rb") as stream:
        summary, why = mcap_io.read_summary(stream)
        if summary is not None and summary.chunk_indexes:
            yield from mcap_io.iter_indexed(stream, summary, corrupt)
            return
        stream.seek(0)
        contents = mcap_io.FileContents(on_corrupt=corrupt)
        yield from mcap_io.read_messages(stream, contents)
        if not contents.complete:
            report(f"{path} was not finished: played up to byte {contents.end} ({contents.error})")
        elif why and "damaged" in why:
            report(f"{path}: {why}; its chunks were read in file order")
        if contents.unknown_channel:
            report(f"{path}: skipped {contents.unknown_channel} messages whose channel was lost")


def file_channels(path: Path) -> tuple[list[Channel], dict[int, Schema]]:
    """The channels and schemas of a file (raises :class:`mcap_io.NotMcapError`)."""
    with path.open("rb") as stream:
        mcap_io.check_header(stream)
        summary, _ = mcap_io.read_summary(stream)
        if summary is not None:
            return list(summary.channels.values()), summary.schemas
        stream.seek(0)  # unfinished: the channels are in the data section
        contents = mcap_io.FileContents()
        for _ in mcap_io.read_messages(stream, contents):
            pass
        return list(contents.channels.values()), contents.schemas


class McapPlayer(Node):
    """Publishes recorded messages (see the module documentation for the parameters)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("mcap_player", **kwargs)
        self.settings = declare(self, PlayerSettings)
        self.files = recording(self.settings.input)
        self.stop = threading.Event()  # run() hands over its own (_play)
        # Selected by their recorded names: remaps apply to the publishers, not to this list.
        self._wanted = {self.resolve_topic_name(t, only_expand=True) for t in self.settings.topics}
        self._outputs: dict[str, Any] = {}
        self._skipped: set[str] = set()
        self.published = 0
        self._prepare()

    def _prepare(self) -> None:
        """Create the publishers of every selected topic of every file, before playing."""
        readable = []
        recorded: set[str] = set()
        for path in self.files:
            try:
                channels, schemas = file_channels(path)
            except mcap_io.NotMcapError as error:
                if len(self.files) == 1:
                    raise ParameterError(f"parameter 'input': {path}: {error}") from None
                self.get_logger().warning(f"skipping {path}: {error}")
                continue
            readable.append(path)
            for channel in channels:
                recorded.add(channel.topic)
                self._publisher_for(channel, schemas.get(channel.schema_id))
        if not readable:
            raise ParameterError(f"parameter 'input': no MCAP file in {self.settings.input}")
        self.files = readable
        missing = sorted(self._wanted - recorded)
        if missing and self._outputs:
            self.get_logger().warning(f"not in the recording: {', '.join(missing)}")
        if not self._outputs:
            if not self._wanted:
                raise ParameterError("parameter 'input': the recording holds no playable topic")
            if self._wanted & recorded:
                raise ParameterError("parameter 'topics': no selected topic is playable")
            raise ParameterError(
                "parameter 'topics': none of the selected topics is in the recording"
            )
        names = ", ".join(
            name if publisher.topic_name == name else f"{name} -> {publisher.topic_name}"
            for name, publisher in sorted(self._outputs.items())
        )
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
            msg_type = message_class(schema.name)
        except SchemaError as error:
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
        """Play every file once with the recorded timing; returns the messages published.

        Message k is due ``sum(min(gap_i, max_gap) for i <= k) / rate`` s after the first,
        where gap_i is how far its log time passes the latest one before (0 when it does
        not: a file's messages out of order go out at once).
        """
        rate = self.settings.rate
        max_gap = round(self.settings.max_gap * 1e9)
        start_wall: float | None = None
        latest = 0  # the latest log time so far
        elapsed = 0  # ns of recording played so far, long gaps cut to max_gap
        count = 0
        cut = 0
        for path in self.files:
            for channel, _schema, message in iter_file(path, self._report):
                if self.stop.is_set():
                    return count
                publisher = self._outputs.get(channel.topic)
                if publisher is None:
                    continue
                if start_wall is None:
                    start_wall, latest = time.monotonic(), message.log_time
                gap = max(0, message.log_time - latest)
                latest = max(latest, message.log_time)
                if gap > max_gap:
                    cut += 1
                    if cut == 1:
                        self.get_logger().warning(
                            f"a gap of {gap / 1e9:.6g} s in the recording (before a message on "
                            f"{channel.topic}) played as max_gap = {self.settings.max_gap:g} s; "
                            "later ones are counted"
                        )
                    gap = max_gap
                elapsed += gap
                delay = start_wall + elapsed / 1e9 / rate - time.monotonic()
                if delay > 0 and self.stop.wait(delay):
                    return count
                publisher.publish(message.data)
                count += 1
        if cut:
            self.get_logger().warning(
                f"cut {cut} gap(s) longer than max_gap to {max_gap / 1e9:g} s"
            )
        return count

    def _report(self, line: str) -> None:
        self.get_logger().warning(line)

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
