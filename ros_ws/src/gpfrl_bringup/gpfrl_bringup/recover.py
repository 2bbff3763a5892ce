"""``mcap_recover``: rewrite what can be read of an MCAP file into a finished one.

    tools/ros2run gpfrl_bringup mcap_recover runs/rec/rec_20260101-120000_0000.mcap fixed.mcap

A recorder killed by SIGKILL (or a power cut, or a full disk) leaves a file without summary and
footer, which only streaming readers open. This reads the input record by record
(:func:`gpfrl_bringup.mcap_io.read_messages`: every chunk CRC-checked, a corrupt chunk skipped,
reading stopped at the last complete record, so a torn last chunk is lost as a whole) and
writes every readable message, in file order, with its schemas, channels, metadata and
attachments, into a new file that the writer finishes (statistics, chunk and message indexes,
summary, footer), plus a metadata record ``gpfrl_recover`` saying what was recovered.

The input is never written to: the output must be another file (or a folder, which then gets
the input's name), and an existing output is replaced only with ``--force``. The output is
written to a temporary file next to it and renamed into place once complete.

Exit codes: 0 recovered (even 0 messages: the report says so), 1 the output cannot be written,
2 bad input (missing, not an MCAP file, the output is the input or exists).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType, Writer

from gpfrl_bringup import mcap_io

PROGRAM = "mcap_recover"
LIBRARY = "gpfrl_bringup mcap_recover"
_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4}


class BadInput(Exception):
    """Input the tool refuses (exit 2)."""


def output_path(source: Path, target: Path, force: bool) -> Path:
    """Where to write: ``target``, or ``target/<source name>`` for a folder; raises
    :class:`BadInput` for the input itself or (without ``force``) an existing file."""
    if target.is_dir():
        target = target / source.name
    if target.exists() and os.path.samefile(source, target):
        raise BadInput(f"{target} is the input: the input is never overwritten")
    if target.exists() and not force:
        raise BadInput(f"{target} exists (--force replaces it)")
    if target.exists() and not target.is_file():
        raise BadInput(f"{target} is not a file")
    return target


@contextlib.contextmanager
def atomic_output(target: Path, force: bool) -> Any:
    """A binary stream on a temporary file beside ``target``, moved to ``target`` (and synced)
    when the block ends without an exception, removed otherwise."""
    temporary = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    stream = temporary.open("xb")
    try:
        yield stream
        stream.flush()
        os.fsync(stream.fileno())
        stream.close()
        if force:
            os.replace(temporary, target)
        else:  # no-clobber: a link fails if the target appeared meanwhile
            os.link(temporary, target)
            temporary.unlink()
        with contextlib.suppress(OSError):  # the rename itself on disk
            directory = os.open(target.parent, os.O_RDONLY)
            try:
                os.fsync(directory)
            finally:
                os.close(directory)
    finally:
        stream.close()
        with contextlib.suppress(FileNotFoundError):
            temporary.unlink()


class Copy:
    """The output writer, started at the first message (to take the input's compression)."""

    def __init__(self, stream: Any, contents: mcap_io.FileContents) -> None:
        self.stream = stream
        self.contents = contents
        self.writer: Writer | None = None
        self.schema_ids: dict[int, int] = {}
        self.channel_ids: dict[int, int] = {}
        self.messages = 0
        self.first: int | None = None
        self.last: int | None = None

    def _start(self) -> Writer:
        if self.writer is None:
            header = self.contents.header
            compression = _COMPRESSION.get(self.contents.compression, CompressionType.NONE)
            self.writer = Writer(self.stream, compression=compression)
            library = (
                f"{LIBRARY} (from: {header.library})" if header and header.library else LIBRARY
            )
            self.writer.start(profile=header.profile if header else "", library=library)
        return self.writer

    def channel(self, channel: Any) -> int:
        """The output id of an input channel (its schema registered first)."""
        writer = self._start()
        if channel.id not in self.channel_ids:
            schema_id = 0
            schema = self.contents.schemas.get(channel.schema_id)
            if schema is not None:
                if schema.id not in self.schema_ids:
                    self.schema_ids[schema.id] = writer.register_schema(
                        schema.name, schema.encoding, schema.data
                    )
                schema_id = self.schema_ids[schema.id]
            self.channel_ids[channel.id] = writer.register_channel(
                channel.topic, channel.message_encoding, schema_id, dict(channel.metadata)
            )
        return self.channel_ids[channel.id]

    def message(self, channel: Any, message: Any) -> None:
        channel_id = self.channel(channel)
        assert self.writer is not None
        self.writer.add_message(
            channel_id, message.log_time, message.data, message.publish_time, message.sequence
        )
        self.messages += 1
        self.first = message.log_time if self.first is None else min(self.first, message.log_time)
        self.last = message.log_time if self.last is None else max(self.last, message.log_time)

    def finish(self, notes: dict[str, str]) -> None:
        """Channels without messages, metadata, attachments, the report record; finish."""
        writer = self._start()
        for channel in self.contents.channels.values():
            self.channel(channel)
        for record in self.contents.metadata:
            writer.add_metadata(record.name, dict(record.metadata))
        for attachment in self.contents.attachments:
            writer.add_attachment(
                attachment.create_time,
                attachment.log_time,
                attachment.name,
                attachment.media_type,
                attachment.data,
            )
        writer.add_metadata("gpfrl_recover", notes)
        writer.finish()

    @property
    def seconds(self) -> float:
        return 0.0 if self.first is None or self.last is None else (self.last - self.first) / 1e9


def recover(source: Path, target: Path, force: bool = False) -> str:
    """Write the readable part of ``source`` to ``target``; returns the report (a line, and
    one more for each thing lost).

    Raises :class:`BadInput` for input refused, ``OSError`` when the output cannot be written.
    """
    if not source.is_file():
        raise BadInput(
            f"{source}: no such file" if not source.exists() else f"{source}: not a file"
        )
    target = output_path(source, target, force)
    try:
        stream = source.open("rb")
    except OSError as error:
        raise BadInput(f"{source}: {error}") from None
    with stream:
        try:
            mcap_io.check_header(stream)
        except mcap_io.NotMcapError as error:
            raise BadInput(f"{source}: {error}") from None
        _, why = mcap_io.read_summary(stream)
        stream.seek(0)
        size = stream.seek(0, os.SEEK_END)
        stream.seek(0)
        contents = mcap_io.FileContents()
        with atomic_output(target, force) as out:
            copy = Copy(out, contents)
            for channel, _schema, message in mcap_io.read_messages(stream, contents):
                copy.message(channel, message)
            skipped = sum(c.messages or 0 for c in contents.corrupt)
            notes = {
                "source": source.name,
                "source_bytes": str(size),
                "read_bytes": str(contents.end),
                "source_finished": str(contents.complete).lower(),
                "stopped": contents.error,
                "messages": str(copy.messages),
                "seconds": f"{copy.seconds:.9f}",
                "corrupt_chunks": str(len(contents.corrupt)),
                "messages_in_corrupt_chunks": str(skipped),
                "messages_without_channel": str(contents.unknown_channel),
            }
            copy.finish(notes)
    lines = [
        f"{PROGRAM}: recovered {copy.messages} messages, {copy.seconds:.3f} s, on "
        f"{len(copy.channel_ids)} channel(s) from {source} into {target}"
    ]
    if contents.complete:
        lines.append(f"  the input was finished already ({why or 'summary in place'})")
    else:
        lines.append(f"  the input was read up to byte {contents.end} of {size}: {contents.error}")
    lines += [f"  {chunk.describe(source)}" for chunk in contents.corrupt]
    if contents.unknown_channel:
        lines.append(f"  {contents.unknown_channel} messages skipped: their channel was lost")
    reserve = source.with_name(f".{source.name}.reserve")  # mcap_record's room for the ending
    if not contents.complete and reserve.is_file():
        lines.append(f"  the recorder's reserve {reserve} ({reserve.stat().st_size} bytes) is "
                     "still beside it: remove it once no recorder writes the file")  # fmt: skip
    return "\n".join(lines)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``mcap_recover INPUT OUTPUT [--force]``."""
    parser = argparse.ArgumentParser(
        prog=PROGRAM,
        description="Rewrite the readable messages of an MCAP file (e.g. one a killed "
        "recorder left) into a finished file: schemas, channels, metadata, summary.",
    )
    parser.add_argument("input", type=Path, help="the damaged or unfinished .mcap file")
    parser.add_argument("output", type=Path, help="the file to write (or a folder for it)")
    parser.add_argument("--force", action="store_true", help="replace an existing output")
    options = parser.parse_args(args)
    try:
        print(recover(options.input, options.output, options.force), flush=True)
    except BadInput as error:
        print(f"{PROGRAM}: {error}", file=sys.stderr, flush=True)
        return 2
    except OSError as error:  # the input was readable: this is writing (or a read failing)
        print(
            f"{PROGRAM}: failed, nothing written to {options.output}: {error}",
            file=sys.stderr,
            flush=True,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
