"""``mcap_info``: what a recording holds, as ``ros2 bag info`` tells it, without ROS.

    tools/ros2run gpfrl_bringup mcap_info runs/rec            # a folder of .mcap files
    tools/ros2run gpfrl_bringup mcap_info runs/rec/rec_20260101-120000_0000.mcap

For each file: whether it was finished, its size, writer and profile, the start, end and
duration of its messages (log time), the message count, and per topic the type, the message
count, the recorded QoS (the channel metadata ``offered_qos_profiles``, one entry per
publisher seen) and the recorder's drop count (its metadata record ``gpfrl_recorder``: keys
``dropped_so_far`` and ``dropped_so_far:<topic>``, counted from the start of the recording
until that file was closed). For a folder, the same over the whole recording follows.

A finished file is described from its summary (its CRC checked; nothing else is read). An
unfinished one (a recorder killed) is read to its last complete record and counted, and says
``unfinished: run mcap_recover``. Exit codes: 0, or 2 when the path does not exist or a file is
not an MCAP file.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.reader import make_reader

from gpfrl_bringup import mcap_io

PROGRAM = "mcap_info"
RECORDER_METADATA = "gpfrl_recorder"  # written by mcap_record when it closes a file
DROPPED = "dropped_so_far"  # its total; per topic f"{DROPPED}:{topic}"


@dataclass
class TopicInfo:
    """One topic of a file (or of a recording)."""

    topic: str
    type_name: str
    qos: str
    messages: int = 0
    dropped: int | None = None


@dataclass
class FileInfo:
    """What :func:`describe` found in one file."""

    path: Path
    size: int
    finished: bool = False
    error: str = ""  # not an MCAP file: why
    note: str = ""  # how it was read, where reading stopped
    library: str = ""
    profile: str = ""
    start: int | None = None
    end: int | None = None
    messages: int = 0
    topics: dict[str, TopicInfo] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    corrupt: list[mcap_io.CorruptChunk] = field(default_factory=list)

    @property
    def dropped(self) -> int | None:
        """The recorder's total drop count when it closed this file (None: not recorded)."""
        value = self.metadata.get(RECORDER_METADATA, {}).get(DROPPED)
        return int(value) if value is not None and value.isdigit() else None


def qos_text(metadata: dict[str, str]) -> str:
    """The recorded QoS profiles in words: ``reliable, volatile`` (history and depth when
    known; ``(x2)`` when two publishers offered the same)."""
    profiles = mcap_io.qos_from_yaml(metadata.get("offered_qos_profiles", ""))
    if not profiles:
        return "none recorded"
    words = Counter(_profile_text(p) for p in profiles)
    return "; ".join(f"{text} (x{n})" if n > 1 else text for text, n in words.items())


def _profile_text(profile: dict[str, Any]) -> str:
    words = [str(profile.get("reliability", "?")), str(profile.get("durability", "?"))]
    history = profile.get("history")  # discovery does not carry it: "unknown", depth 0
    if history not in (None, "unknown", "system_default"):
        words.append(f"{history} {profile.get('depth', '?')}")
    return ", ".join(words)


def describe(path: Path) -> FileInfo:
    """One file's figures, from its summary when it has a sound one, else by reading it."""
    info = FileInfo(path, path.stat().st_size)
    with path.open("rb") as stream:
        try:
            header = mcap_io.check_header(stream)
        except mcap_io.NotMcapError as error:
            info.error = str(error)
            return info
        info.library, info.profile = header.library, header.profile
        summary, why = mcap_io.read_summary(stream)
        if summary is not None and summary.statistics is not None:
            info.finished = True
            stats = summary.statistics
            info.messages = stats.message_count
            if stats.message_count:
                info.start, info.end = stats.message_start_time, stats.message_end_time
            for channel in summary.channels.values():
                _topic(info, channel, summary.schemas).messages += stats.channel_message_counts.get(
                    channel.id, 0
                )
            try:
                for record in make_reader(stream).iter_metadata():
                    info.metadata[record.name] = dict(record.metadata)
            except (McapError, EOFError, ValueError) as error:
                info.note = f"metadata unreadable ({error})"
            _drops(info)
            return info
        stream.seek(0)
        contents = mcap_io.FileContents()
        for channel, _, message in mcap_io.read_messages(stream, contents):
            _topic(info, channel, contents.schemas).messages += 1
            info.messages += 1
            info.start = (
                message.log_time if info.start is None else min(info.start, message.log_time)
            )
            info.end = message.log_time if info.end is None else max(info.end, message.log_time)
        for channel in contents.channels.values():
            _topic(info, channel, contents.schemas)
        info.metadata = {record.name: dict(record.metadata) for record in contents.metadata}
        info.corrupt = contents.corrupt
        info.finished = contents.complete
        if contents.complete:
            info.note = f"read through ({why})"
        else:
            info.note = f"read up to byte {contents.end} of {info.size}: {contents.error}"
        if contents.unknown_channel:
            info.note += f"; {contents.unknown_channel} messages of a lost channel not counted"
    _drops(info)
    return info


def _topic(info: FileInfo, channel: Any, schemas: dict[int, Any]) -> TopicInfo:
    topic = info.topics.get(channel.topic)
    if topic is None:
        schema = schemas.get(channel.schema_id)
        topic = TopicInfo(
            channel.topic, schema.name if schema else "(no schema)", qos_text(channel.metadata)
        )
        info.topics[channel.topic] = topic
    return topic


def _time(ns: int | None) -> str:
    if ns is None:
        return "-"
    try:
        when = datetime.fromtimestamp(ns // 10**9, UTC)
    except (OverflowError, OSError, ValueError):
        return f"({ns} ns)"
    return f"{when:%Y-%m-%d %H:%M:%S}.{ns % 10**9:09d} UTC ({ns} ns)"


def _span(start: int | None, end: int | None) -> str:
    return "-" if start is None or end is None else f"{(end - start) / 1e9:.3f} s"


def _size(size: int) -> str:
    for unit in ("bytes", "KiB", "MiB", "GiB"):
        if size < 1024 or unit == "GiB":
            return f"{size} {unit}" if unit == "bytes" else f"{size:.1f} {unit}"
        size /= 1024
    return ""


def _topic_lines(topics: dict[str, TopicInfo]) -> list[str]:
    lines = []
    for name in sorted(topics):
        topic = topics[name]
        dropped = "" if topic.dropped is None else f" | dropped {topic.dropped}"
        lines.append(
            f"    {name} | {topic.type_name} | {topic.messages} msgs{dropped} | QoS: {topic.qos}"
        )
    return lines


def _drops(info: FileInfo) -> None:
    """Per-topic drop counts of the recorder's record (a topic it lists none for had none)."""
    record = info.metadata.get(RECORDER_METADATA)
    if record is None:
        return
    for name, topic in info.topics.items():
        value = record.get(f"{DROPPED}:{name}", "0")
        topic.dropped = int(value) if value.isdigit() else None


def report(info: FileInfo) -> list[str]:
    """The lines printed for one file."""
    if info.error:
        return [f"{info.path}: {info.error}"]
    state = "finished" if info.finished else "unfinished: run mcap_recover"
    dropped = info.dropped
    lines = [
        f"{info.path}: {state}, {_size(info.size)}, profile {info.profile or '-'}, "
        f"written by {info.library or '-'}",
        f"  start:    {_time(info.start)}",
        f"  end:      {_time(info.end)}",
        f"  duration: {_span(info.start, info.end)}",
        f"  messages: {info.messages}",
        "  dropped:  "
        + (
            f"{dropped} (the recorder's count so far, metadata {RECORDER_METADATA}.{DROPPED})"
            if dropped is not None
            else f"not recorded (no {RECORDER_METADATA} metadata record)"
        ),
    ]
    if info.note:
        lines.append(f"  note:     {info.note}")
    lines += [f"  {chunk.describe(info.path.name)}" for chunk in info.corrupt]
    for name, values in sorted(info.metadata.items()):
        shown = {k: v for k, v in values.items() if not k.startswith(DROPPED)}
        if shown:  # the recorder's drop counts are shown above and per topic
            pairs = ", ".join(f"{k}={v}" for k, v in shown.items())
            lines.append(f"  metadata {name}: {pairs}")
    lines.append(f"  topics:   {len(info.topics)}")
    return lines + _topic_lines(info.topics)


def total(files: list[FileInfo]) -> list[str]:
    """The lines for a whole recording (several files)."""
    good = [f for f in files if not f.error]
    topics: dict[str, TopicInfo] = {}
    for info in good:
        for name, topic in info.topics.items():
            mine = topics.setdefault(name, TopicInfo(name, topic.type_name, topic.qos))
            mine.messages += topic.messages
    starts = [f.start for f in good if f.start is not None]
    ends = [f.end for f in good if f.end is not None]
    start, end = (min(starts), max(ends)) if starts else (None, None)
    counted = [f for f in good if f.dropped is not None]
    if counted:
        last = counted[-1]  # counts are cumulative: the last closed file has them all
        for name, topic in topics.items():
            topic.dropped = last.topics[name].dropped if name in last.topics else None
        later = good[good.index(last) + 1 :]
        dropped = f"{last.dropped} (the recorder's count when it closed {last.path.name})"
        if later:
            dropped = f"at least {dropped}; later files hold no count"
    else:
        dropped = f"not recorded (no {RECORDER_METADATA} metadata record)"
    unfinished = [f.path.name for f in good if not f.finished]
    lines = [
        f"recording: {len(files)} files, {_size(sum(f.size for f in files))}",
        f"  start:    {_time(start)}",
        f"  end:      {_time(end)}",
        f"  duration: {_span(start, end)}",
        f"  messages: {sum(f.messages for f in good)}",
        f"  dropped:  {dropped}",
    ]
    if unfinished:
        lines.append(f"  unfinished: {', '.join(unfinished)}: run mcap_recover")
    lines.append(f"  topics:   {len(topics)}")
    return lines + _topic_lines(topics)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``mcap_info PATH [PATH ...]``."""
    parser = argparse.ArgumentParser(
        prog=PROGRAM, description="Topics, types, counts, times, QoS and drops of recordings."
    )
    parser.add_argument("paths", type=Path, nargs="+", help="a .mcap file or a folder of them")
    options = parser.parse_args(args)
    code = 0
    for path in options.paths:
        try:
            files = mcap_io.recording_files(path)
        except FileNotFoundError as error:
            print(f"{PROGRAM}: {error}", file=sys.stderr, flush=True)
            code = 2
            continue
        infos = [describe(p) for p in files]
        for info in infos:
            print("\n".join(report(info)))
        if len(infos) > 1:
            print("\n".join(total(infos)))
        if any(i.error for i in infos):
            code = 2
    sys.stdout.flush()
    return code


if __name__ == "__main__":
    sys.exit(main())
