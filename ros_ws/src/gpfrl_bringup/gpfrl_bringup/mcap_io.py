"""What the recorder and the player share: QoS metadata, recording files, tolerant reading.

- :func:`qos_to_yaml` / :func:`qos_from_yaml`: a channel's ``offered_qos_profiles`` metadata, a
  YAML list of QoS profiles spelled as rosbag2 (Jazzy) writes it (``history: keep_last``,
  ``reliability: reliable``, durations as ``{sec, nsec}``).
- :func:`recording_files`: a recording given as one ``.mcap`` file or a folder of them.
- :func:`check_header`: is it an MCAP file at all (:class:`NotMcapError` otherwise).
- :func:`read_messages`: every message of a file in file order, also of a file whose writer
  died (no summary, no footer, a torn last record): reading stops at the last complete
  record; a chunk whose CRC does not match is skipped whole and reported (:class:`CorruptChunk`).
- :func:`read_summary` / :func:`iter_indexed`: a finished file's summary, used only when its
  CRC matches, and its messages in log-time order, every chunk CRC-checked.

No node here, and no rclpy (the QoS helpers take rclpy objects but import nothing).
"""

from __future__ import annotations

import heapq
import io
import struct
import zlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

import yaml
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import (
    Attachment,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Message,
    MessageIndex,
    Metadata,
    Schema,
    Statistics,
)
from mcap.stream_reader import CRCValidationError, breakup_chunk
from mcap.summary import Summary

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


# --- reading: nothing trusted that a CRC or a length does not vouch for ----------------------

MAGIC = b"\x89MCAP0\r\n"
_FOOTER_BYTES = 1 + 8 + 8 + 8 + 4  # opcode, length, summary_start, summary_offset_start, crc
RECORD_LIMIT = 1 << 31  # a longer record (or chunk) is taken for corruption, never allocated

_RECORD_TYPES: dict[int, Any] = {
    Opcode.ATTACHMENT: Attachment,
    Opcode.CHANNEL: Channel,
    Opcode.CHUNK: Chunk,
    Opcode.DATA_END: DataEnd,
    Opcode.FOOTER: Footer,
    Opcode.HEADER: Header,
    Opcode.MESSAGE_INDEX: MessageIndex,
    Opcode.METADATA: Metadata,
    Opcode.SCHEMA: Schema,
    Opcode.STATISTICS: Statistics,
}
#: What a torn or damaged record raises while it is parsed.
_PARSE_ERRORS = (McapError, EOFError, struct.error, ValueError, UnicodeDecodeError, OverflowError)


class NotMcapError(ValueError):
    """A file that is not an MCAP file at all (too short, no magic, no header record)."""


@dataclass
class CorruptChunk:
    """A chunk that was skipped: its CRC does not match, or it cannot be parsed."""

    offset: int  # of the chunk record in the file
    reason: str
    messages: int | None = None  # from the chunk's message indexes; None: not known

    def describe(self, path: Path | str) -> str:
        """One line: file, chunk offset, messages skipped, why."""
        count = "an unknown number of" if self.messages is None else str(self.messages)
        return (
            f"{path}: corrupt chunk at byte {self.offset} skipped ({count} messages): {self.reason}"
        )


@dataclass
class FileContents:
    """What :func:`read_messages` found besides the messages (filled in while iterating)."""

    header: Header | None = None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: list[Metadata] = field(default_factory=list)
    attachments: list[Attachment] = field(default_factory=list)
    statistics: Statistics | None = None
    complete: bool = False  # the footer was reached: the writer finished the file
    error: str = ""  # why reading stopped early, for a file that was not finished
    end: int = 0  # bytes read up to the end of the last complete record
    compression: str = ""  # of the last chunk read
    corrupt: list[CorruptChunk] = field(default_factory=list)
    unknown_channel: int = 0  # messages skipped: their channel record was lost
    on_corrupt: Callable[[CorruptChunk], None] | None = None  # told once a skip is counted


def check_header(stream: BinaryIO) -> Header:
    """The header of an MCAP stream (read from its start); raises :class:`NotMcapError`."""
    stream.seek(0)
    head = stream.read(len(MAGIC) + 9)
    if len(head) < len(MAGIC):
        raise NotMcapError(f"not an MCAP file: {len(head)} bytes, shorter than the MCAP magic")
    if head[: len(MAGIC)] != MAGIC:
        raise NotMcapError("not an MCAP file: it does not start with the MCAP magic")
    if len(head) < len(MAGIC) + 9:
        raise NotMcapError(
            f"an MCAP file without a header: {len(head)} bytes, the magic and nothing else"
        )
    opcode, length = struct.unpack("<BQ", head[len(MAGIC) :])
    body = stream.read(length) if opcode == Opcode.HEADER and length <= RECORD_LIMIT else b""
    if opcode != Opcode.HEADER or len(body) < length:
        raise NotMcapError("an MCAP file without a complete header record")
    try:
        return Header.read(ReadDataStream(io.BytesIO(body)))
    except _PARSE_ERRORS as error:
        raise NotMcapError(f"an MCAP file with an unreadable header ({error})") from None


def _parse(opcode: int, body: bytes) -> Any:
    kind = _RECORD_TYPES.get(opcode)
    if kind is None:
        return None  # message-free records we do not need (indexes, offsets), unknown opcodes
    return kind.read(ReadDataStream(io.BytesIO(body)))


def chunk_records(chunk: Chunk) -> list[Any]:
    """The records of a chunk, its CRC checked first; raises ``ValueError`` or ``McapError``
    for a chunk that fails the check or cannot be decompressed or parsed. (A writer may leave
    the CRC out, as 0: such a chunk cannot be checked and is read as it is.)"""
    if chunk.uncompressed_size > RECORD_LIMIT:
        raise ValueError(f"implausible uncompressed size {chunk.uncompressed_size}")
    try:
        return breakup_chunk(chunk, validate_crc=True)
    except CRCValidationError as error:
        raise ValueError(f"CRC mismatch ({error})") from None
    except _PARSE_ERRORS:
        raise
    except Exception as error:  # a decompressor's own errors (zstd, lz4) on damaged data
        raise ValueError(f"cannot decompress ({type(error).__name__}: {error})") from None


def read_messages(
    stream: BinaryIO, contents: FileContents | None = None
) -> Iterator[tuple[Channel, Schema | None, Message]]:
    """Every message of an MCAP stream in file order, with its channel and schema.

    Reads record by record, trusting nothing a length or CRC does not vouch for:

    - a chunk whose CRC does not match (or that has none, or cannot be parsed) is skipped as a
      whole, before any of its messages is yielded, and listed in ``contents.corrupt`` with
      the number of messages its message indexes give; reading goes on after it;
    - a file that was not finished (a recorder killed, a full disk) is read up to its last
      complete record: then ``contents.complete`` stays False and ``contents.error`` says
      where and why reading stopped (a torn last chunk is lost as a whole);
    - a message whose channel record was lost (in a skipped chunk) is counted in
      ``contents.unknown_channel``, not yielded.

    Reading order is write order, which for the recorder is receive (log time) order.
    """
    contents = contents if contents is not None else FileContents()
    try:
        contents.header = check_header(stream)
    except NotMcapError as error:
        contents.error = str(error)
        return
    offset = stream.tell()
    contents.end = offset
    pending: CorruptChunk | None = None  # a skipped chunk whose message indexes may follow

    def settle() -> None:
        nonlocal pending
        if pending is not None and contents.on_corrupt is not None:
            contents.on_corrupt(pending)
        pending = None

    try:
        while True:
            head = stream.read(9)
            if len(head) < 9:
                contents.error = (
                    f"the file ends at byte {offset} without a footer"
                    if not head
                    else f"a torn record at byte {offset}"
                )
                return
            opcode, length = struct.unpack("<BQ", head)
            if length > RECORD_LIMIT:
                contents.error = f"an implausible record length {length} at byte {offset}"
                return
            body = stream.read(length)
            if len(body) < length:
                name = _opcode_name(opcode)
                contents.error = (
                    f"a torn {name} record at byte {offset} ({len(body)} of {length} bytes)"
                )
                return
            where, offset = offset, offset + 9 + length
            if opcode != Opcode.MESSAGE_INDEX:
                settle()
            if opcode == Opcode.MESSAGE:
                try:
                    records = [Message.read(ReadDataStream(io.BytesIO(body)), length)]
                except _PARSE_ERRORS as error:
                    contents.error = f"an unreadable message record at byte {where} ({error})"
                    return
            elif opcode == Opcode.CHUNK:
                try:
                    chunk = Chunk.read(ReadDataStream(io.BytesIO(body)))
                    contents.compression = chunk.compression
                    records = chunk_records(chunk)
                except _PARSE_ERRORS as error:
                    pending = CorruptChunk(where, str(error) or type(error).__name__)
                    contents.corrupt.append(pending)
                    contents.end = offset
                    continue
            else:
                try:
                    record = _parse(opcode, body)
                except _PARSE_ERRORS as error:
                    contents.error = (
                        f"an unreadable {_opcode_name(opcode)} record at byte {where} ({error})"
                    )
                    return
                if isinstance(record, MessageIndex) and pending is not None:
                    pending.messages = (pending.messages or 0) + len(record.records)
                records = [record]
            contents.end = offset
            for record in records:
                if isinstance(record, Message):
                    channel = contents.channels.get(record.channel_id)
                    if channel is None:
                        contents.unknown_channel += 1
                        continue
                    yield channel, contents.schemas.get(channel.schema_id), record
                elif isinstance(record, Schema):
                    contents.schemas[record.id] = record
                elif isinstance(record, Channel):
                    contents.channels[record.id] = record
                elif isinstance(record, Metadata):
                    contents.metadata.append(record)
                elif isinstance(record, Attachment):
                    contents.attachments.append(record)
                elif isinstance(record, Statistics):
                    contents.statistics = record
                elif isinstance(record, Footer):
                    contents.complete = stream.read(len(MAGIC)) == MAGIC
                    if not contents.complete:
                        contents.error = "the footer is not followed by the MCAP magic"
                    return
    finally:
        settle()


def _opcode_name(opcode: int) -> str:
    try:
        return Opcode(opcode).name.lower()
    except ValueError:
        return f"unknown (opcode {opcode:#04x})"


def read_summary(stream: BinaryIO) -> tuple[Summary | None, str]:
    """The summary of a finished file, and why there is none otherwise.

    The summary is used only when the footer is in place and the summary's CRC (stored in the
    footer) matches: then ``(summary, "")``. Otherwise ``(None, why)``: the file was not
    finished, or its summary is damaged; the file is then read linearly.
    """
    size = stream.seek(0, io.SEEK_END)
    if size < 2 * len(MAGIC) + _FOOTER_BYTES:
        return None, "no footer (the file is too short)"
    stream.seek(size - len(MAGIC) - _FOOTER_BYTES)
    tail = stream.read(_FOOTER_BYTES + len(MAGIC))
    if tail[-len(MAGIC) :] != MAGIC or tail[0] != Opcode.FOOTER:
        return None, "no footer: the writer did not finish the file"
    summary_start, _, crc = struct.unpack("<QQI", tail[9:_FOOTER_BYTES])
    if summary_start == 0:
        return None, "finished without a summary"
    crc_end = size - len(MAGIC) - 4
    if not len(MAGIC) <= summary_start <= crc_end:
        return None, f"the footer points outside the file (summary at byte {summary_start})"
    if crc != 0:
        stream.seek(summary_start)
        if zlib.crc32(stream.read(crc_end - summary_start)) != crc:
            return None, "the summary's CRC does not match: it is damaged"
    try:
        stream.seek(0)
        summary = make_reader(stream).get_summary()
    except (*_PARSE_ERRORS, OSError) as error:
        return None, f"unreadable summary ({error})"
    return (summary, "") if summary is not None else (None, "finished without a summary")


def chunk_message_count(stream: BinaryIO, index: ChunkIndex) -> int | None:
    """The messages a chunk holds, from its message index records (None: none readable)."""
    if not index.message_index_length or index.message_index_length > RECORD_LIMIT:
        return None
    stream.seek(index.chunk_start_offset + index.chunk_length)
    data = stream.read(index.message_index_length)
    count, position = 0, 0
    try:
        while position + 9 <= len(data):
            opcode, length = struct.unpack_from("<BQ", data, position)
            body = data[position + 9 : position + 9 + length]
            position += 9 + length
            if opcode != Opcode.MESSAGE_INDEX or len(body) < length:
                return None
            count += len(MessageIndex.read(ReadDataStream(io.BytesIO(body))).records)
    except _PARSE_ERRORS:
        return None
    return count


def _indexed_chunk(stream: BinaryIO, index: ChunkIndex) -> list[Any]:
    if index.chunk_length > RECORD_LIMIT + 9:
        raise ValueError(f"implausible chunk length {index.chunk_length}")
    stream.seek(index.chunk_start_offset)
    data = stream.read(index.chunk_length)
    if len(data) < index.chunk_length or len(data) < 9 or data[0] != Opcode.CHUNK:
        raise ValueError("no chunk record where the chunk index points")
    return chunk_records(Chunk.read(ReadDataStream(io.BytesIO(data[9:]))))


def iter_indexed(
    stream: BinaryIO, summary: Summary, on_corrupt: Callable[[CorruptChunk], None]
) -> Iterator[tuple[Channel, Schema | None, Message]]:
    """A finished file's messages in log-time order through its chunk indexes.

    Every chunk's CRC is checked before any of its messages is yielded; a chunk that fails is
    skipped whole and handed to ``on_corrupt`` (with its message count from the message
    indexes). Chunks are read in order of their first log time and merged, so that at most
    the chunks overlapping in time are held in memory.
    """
    chunks = sorted(
        summary.chunk_indexes, key=lambda c: (c.message_start_time, c.chunk_start_offset)
    )
    pending: list[tuple[int, int, int, Message]] = []  # (log time, chunk, index, message)
    next_chunk = 0
    while next_chunk < len(chunks) or pending:
        while next_chunk < len(chunks) and (
            not pending or chunks[next_chunk].message_start_time <= pending[0][0]
        ):
            index = chunks[next_chunk]
            try:
                records = _indexed_chunk(stream, index)
            except _PARSE_ERRORS as error:
                count = chunk_message_count(stream, index)
                reason = str(error) or type(error).__name__
                on_corrupt(CorruptChunk(index.chunk_start_offset, reason, count))
                records = []
            for position, record in enumerate(records):
                if isinstance(record, Message):
                    heapq.heappush(pending, (record.log_time, next_chunk, position, record))
            next_chunk += 1
        if not pending:
            continue
        _, _, _, message = heapq.heappop(pending)
        channel = summary.channels.get(message.channel_id)
        if channel is not None:
            yield channel, summary.schemas.get(channel.schema_id), message
