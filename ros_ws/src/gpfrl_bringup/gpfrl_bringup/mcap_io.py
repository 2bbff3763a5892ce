"""What the recorder and the player share: QoS metadata, recording files, tolerant reading.

- :func:`qos_to_yaml` / :func:`qos_from_yaml`: a channel's ``offered_qos_profiles`` metadata, a
  YAML list of QoS profiles spelled as rosbag2 (Jazzy) writes it (``history: keep_last``,
  ``reliability: reliable``, durations as ``{sec, nsec}``).
- :func:`recording_files`: a recording given as one ``.mcap`` file or a folder of them.
- :func:`read_messages`: every message of a file in file order, also of a file whose writer
  died (no summary, no footer, a torn last record): reading stops at the last complete chunk.

No node here; only the QoS helpers import rclpy.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Header, Message, Schema
from mcap.stream_reader import StreamReader

INFINITE_NS = 2**63 - 1  # RMW_DURATION_INFINITE as nanoseconds
_DURATIONS = ("deadline", "lifespan", "liveliness_lease_duration")


# --- QoS metadata --------------------------------------------------------------------------


def _duration_ns(value: Any) -> int:
    ns = getattr(value, "nanoseconds", None)
    if ns is None:  # rclpy Duration has .nanoseconds; accept plain numbers too
        ns = int(value)
    return min(int(ns), INFINITE_NS)


def qos_to_dict(profile: Any) -> dict[str, Any]:
    """One rclpy ``QoSProfile`` as the mapping rosbag2 writes (Jazzy spelling)."""

    def duration(value: Any) -> dict[str, int]:
        ns = _duration_ns(value)
        if ns <= 0 or ns >= INFINITE_NS:  # 0 (unspecified) and infinite: "no limit"
            ns = INFINITE_NS
        return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}

    return {
        "history": profile.history.name.lower(),
        "depth": int(profile.depth),
        "reliability": profile.reliability.name.lower(),
        "durability": profile.durability.name.lower(),
        "deadline": duration(profile.deadline),
        "lifespan": duration(profile.lifespan),
        "liveliness": profile.liveliness.name.lower(),
        "liveliness_lease_duration": duration(profile.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions),
    }


def qos_to_yaml(profiles: Sequence[Any]) -> str:
    """The ``offered_qos_profiles`` metadata string for the publishers' QoS profiles."""
    return yaml.safe_dump([qos_to_dict(p) for p in profiles], sort_keys=False)


def qos_from_yaml(text: str) -> list[dict[str, Any]]:
    """The QoS mappings of an ``offered_qos_profiles`` string (empty on bad or no metadata)."""
    try:
        value = yaml.safe_load(text) if text else []
    except yaml.YAMLError:
        return []
    return [p for p in value if isinstance(p, dict)] if isinstance(value, list) else []


# --- recording files -----------------------------------------------------------------------


def recording_files(path: str | Path) -> list[Path]:
    """The ``.mcap`` files of a recording: the file itself, or a folder's files by name.

    Raises ``FileNotFoundError`` naming the path when there is none.
    """
    path = Path(path)
    if path.is_file():
        return [path]
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix == ".mcap" and p.is_file())
        if files:
            return files
        raise FileNotFoundError(f"no .mcap file in folder {path}")
    raise FileNotFoundError(f"no such file or folder: {path}")


@dataclass
class FileContents:
    """What :func:`read_messages` found besides the messages (filled in while iterating)."""

    header: Header | None = None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    complete: bool = False  # the footer was reached: the writer finished the file
    error: str = ""  # why reading stopped early, for a file that was not finished


def read_messages(
    stream: BinaryIO, contents: FileContents | None = None
) -> Iterator[tuple[Channel, Schema | None, Message]]:
    """Every message of an MCAP stream in file order, with its channel and schema.

    Tolerates a file that was not finished (a recorder killed, a full disk): the messages up to
    the last complete record are yielded, then ``contents.complete`` stays False and
    ``contents.error`` says where it stopped. Reading order is write order, which for the
    recorder is receive (log time) order.
    """
    contents = contents if contents is not None else FileContents()
    # With CRCs checked a torn chunk fails as a whole, before any of its messages is yielded.
    records = StreamReader(stream, validate_crcs=True, record_size_limit=1 << 31).records
    try:
        for record in records:
            if isinstance(record, Header):
                contents.header = record
            elif isinstance(record, Schema):
                contents.schemas[record.id] = record
            elif isinstance(record, Channel):
                contents.channels[record.id] = record
            elif isinstance(record, Message):
                channel = contents.channels.get(record.channel_id)
                if channel is None:
                    raise McapError(f"message on unknown channel {record.channel_id}")
                yield channel, contents.schemas.get(channel.schema_id), record
        contents.complete = True
    except (McapError, EOFError, struct.error, ValueError) as error:
        # mcap's EndOfFile is an McapError; a torn record shows as a short read or bad CRC.
        contents.error = f"{type(error).__name__}: {error}".rstrip(": ")
