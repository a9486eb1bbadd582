"""A linear scan of an MCAP file: what its summary section would say, from the data section.

Used when the summary section of a finished file is damaged: the records are
walked from the start by their lengths (chunk contents are not trusted
beyond their own CRC), and the result stands in for the summary: the schemas
and channels found in the readable chunks, one chunk index per chunk with the
offsets of the message indexes that follow it, and the metadata records. The
walk ends at the data end record, or where a record's length runs past the
end of the file (what follows cannot be found without trusting damaged bytes).
"""

from __future__ import annotations

import io
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, ChunkIndex, Metadata, Schema
from mcap.summary import Summary

from toolbox.errors import LogReadError
from toolbox.recording.mcap_chunk_read import (
    CorruptChunkError,
    check_crc,
    chunk_head,
    chunk_records,
)

_RECORD = struct.Struct("<BQ")
_MAGIC_SIZE = 8
_RECORD_LIMIT = 1 << 30


@dataclass
class Scan:
    """What a linear scan found.

    Attributes
    ----------
    summary : mcap.summary.Summary
        Schemas, channels and chunk indexes (no statistics, no attachment indexes).
    metadata : list of (str, dict)
        Metadata records in file order.
    stopped_at : int or None
        Byte offset of the record where the walk stopped before the data end
        (None: it reached the data end).
    """

    summary: Summary = field(default_factory=Summary)
    metadata: list[tuple[str, dict[str, str]]] = field(default_factory=list)
    stopped_at: int | None = None


def _records(data: memoryview, start: int) -> Iterator[tuple[int, int, int]]:
    """``(opcode, offset, end)`` of the records from ``start`` while their lengths fit."""
    at = start
    while at + _RECORD.size <= len(data):
        opcode, length = _RECORD.unpack_from(data, at)
        end = at + _RECORD.size + length
        if end > len(data):
            raise ValueError(f"record at byte {at} runs past the end of the file")
        yield opcode, at, end
        at = end


def _body(data: memoryview, at: int, end: int) -> ReadDataStream:
    """The body of the record at ``at`` as an ``mcap`` read stream."""
    return ReadDataStream(io.BytesIO(bytes(data[at + _RECORD.size : end])))


def _chunk_index(data: memoryview, at: int, end: int) -> tuple[ChunkIndex, bytes | None]:
    """The chunk index of the chunk record at ``at``, and its records if they check out."""
    head = chunk_head(data, at)
    index = ChunkIndex(
        message_start_time=head.start_ns,
        message_end_time=head.end_ns,
        chunk_start_offset=at,
        chunk_length=end - at,
        message_index_offsets={},
        message_index_length=0,
        compression=head.compression,
        compressed_size=head.stored,
        uncompressed_size=head.size,
    )
    try:
        raw = chunk_records(data, head)
        check_crc(raw, head.crc)
    except (CorruptChunkError, zstandard.ZstdError):
        return index, None
    return index, raw


def _add_definitions(summary: Summary, raw: bytes) -> None:
    """Add the schema and channel records of a chunk's records to ``summary``."""
    view = memoryview(raw)
    try:
        for opcode, at, end in _records(view, 0):
            if opcode == Opcode.SCHEMA:
                schema = Schema.read(_body(view, at, end))
                summary.schemas[schema.id] = schema
            elif opcode == Opcode.CHANNEL:
                channel = Channel.read(_body(view, at, end))
                summary.channels[channel.id] = channel
    except (ValueError, struct.error, UnicodeDecodeError):
        return  # a bad record inside a chunk that passed its CRC: keep what was found


def scan(data: memoryview) -> Scan:
    """Walk the records of an MCAP file (``data``: its bytes) up to the data end."""
    found = Scan()
    chunks = found.summary.chunk_indexes
    at = _MAGIC_SIZE
    try:
        for opcode, at, end in _records(data, _MAGIC_SIZE):
            if opcode == Opcode.CHUNK:
                index, raw = _chunk_index(data, at, end)
                chunks.append(index)
                if raw is not None:
                    _add_definitions(found.summary, raw)
            elif opcode == Opcode.MESSAGE_INDEX and chunks:
                (channel_id,) = struct.unpack_from("<H", data, at + _RECORD.size)
                chunks[-1].message_index_offsets[channel_id] = at
                chunks[-1].message_index_length += end - at
            elif opcode == Opcode.METADATA:
                record = Metadata.read(_body(data, at, end))
                found.metadata.append((record.name, dict(record.metadata)))
            elif opcode == Opcode.DATA_END:
                return found
    except (ValueError, struct.error, UnicodeDecodeError):
        pass
    found.stopped_at = at
    return found


def read_summary(path: Path) -> Summary:
    """The summary section of a complete file (raises :class:`LogReadError`)."""
    try:
        with path.open("rb") as fh:
            summary = SeekingReader(fh, record_size_limit=_RECORD_LIMIT).get_summary()
    except (McapError, struct.error, ValueError, KeyError) as exc:
        raise LogReadError(f"{path}: corrupt MCAP file (summary: {exc})") from None
    if summary is None:
        raise LogReadError(f"{path}: corrupt MCAP file (no summary section)")
    return summary


def file_summary(path: Path, data: memoryview | None = None) -> tuple[Summary, list[str]]:
    """The summary of a complete file, by a linear scan when its summary section is damaged.

    Returns
    -------
    summary : mcap.summary.Summary
        From the summary section, or from :func:`~toolbox.recording.mcap_scan.scan`.
    damage : list of str
        What was found damaged on the way (empty for an intact summary).
    """
    try:
        return read_summary(path), []
    except LogReadError as exc:
        problem = str(exc).split(": corrupt MCAP file ", 1)[-1]
    found = scan(memoryview(path.read_bytes()) if data is None else data)
    damage = [f"summary section damaged {problem}; read by a linear scan"]
    if found.stopped_at is not None:
        damage.append(f"scan stopped at byte {found.stopped_at} (a record runs past the end)")
    return found.summary, damage
