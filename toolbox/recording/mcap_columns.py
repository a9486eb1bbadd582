"""Reading a complete MCAP file's messages as whole columns, in one pass.

The summary section gives the channels, their schemas and the chunk indexes.
The first read of a file decompresses every chunk and checks its CRC; later
reads (same file version, same process) only decompress the chunks that hold
a requested channel in the time window (chunk records are read by
:mod:`toolbox.recording.mcap_chunk_read`, as in the linear scan). A chunk's
message index gives where every message record starts, and the messages of a
channel are decoded with numpy
(:func:`toolbox.recording.wire_decode.decode_messages`). A channel whose
schema or messages do not follow the fixed layout, and every channel of a file
without chunk and message indexes, is left to the general decoder
(:func:`read_columns` names it in ``rest``). A damaged chunk is skipped and
reported, the others are read; a damaged summary section is replaced by a
linear scan of the data section (:mod:`toolbox.recording.mcap_scan`).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import zstandard
from mcap.opcode import Opcode
from mcap.records import ChunkIndex
from mcap.summary import Summary

from toolbox.recording.mcap_chunk_read import CorruptChunkError as CorruptChunkError
from toolbox.recording.mcap_chunk_read import check_crc as check_crc  # looked up here
from toolbox.recording.mcap_chunk_read import chunk_head, chunk_records, is_chunk_of
from toolbox.recording.mcap_scan import file_summary
from toolbox.recording.mcap_scan import read_summary as read_summary  # re-exported
from toolbox.recording.wire_decode import Buffer, decode_messages, layout_fields

#: Marks, in :func:`checked_chunks`, a file whose every chunk has been checked.
ALL_CHUNKS = -1
_CHECKED: dict[tuple[str, int, int, int], set[int]] = {}
#: Offsets of the fields of a message record (from its opcode byte).
_CHANNEL_AT, _LOG_TIME_AT, _DATA_AT = 9, 15, 31


@dataclass
class _Topic:
    """Columns of one channel, gathered chunk by chunk."""

    fields: tuple[tuple[str, str], ...]
    scenarios: list[str] = field(default_factory=list)
    parts: list[dict[str, np.ndarray]] = field(default_factory=list)
    mismatch: bool = False

    def add(self, names: list[str], columns: dict[str, np.ndarray]) -> None:
        """Append decoded columns (scenario codes relative to ``names``)."""
        for name in names:
            if name not in self.scenarios:
                self.scenarios.append(name)
        remap = np.array([self.scenarios.index(n) for n in names], dtype=np.int64)
        columns["scenario"] = remap[columns["scenario"]]
        self.parts.append(columns)

    def frame(self) -> pd.DataFrame:
        """All parts as one frame: ``timestamp``, ``scenario`` (str) and the fields."""
        names = pa.array(self.scenarios, type=pa.string())
        scenario = [
            pa.DictionaryArray.from_arrays(p["scenario"].astype(np.int32), names).cast(pa.string())
            for p in self.parts
        ]
        columns = {"timestamp": pa.chunked_array([p["timestamp"] for p in self.parts])}
        columns["scenario"] = pa.chunked_array(scenario, type=pa.string())
        for name, _kind in self.fields:
            columns[name] = pa.chunked_array([p[name] for p in self.parts])
        return pa.table(columns).to_pandas()


def checked_chunks(path: Path) -> set[int]:
    """Offsets of the chunks of ``path`` whose CRC was checked in this process.

    The set belongs to the file's current version (size, modification time,
    inode); add to it when checking more. It holds :data:`ALL_CHUNKS` once
    every chunk has been checked.
    """
    stat = path.stat()
    key = (str(path.resolve()), stat.st_size, stat.st_mtime_ns, stat.st_ino)
    return _CHECKED.setdefault(key, set())


def forget_checked() -> None:
    """Forget which chunks were checked (the next read of any file checks them again)."""
    _CHECKED.clear()


def _chunk_note(index: ChunkIndex, number: int, total: int, exc: BaseException) -> str:
    """One line on a skipped chunk: which, where, why and which log times it held."""
    start, end = index.message_start_time / 1e9, index.message_end_time / 1e9
    return (
        f"chunk {number} of {total} (byte {index.chunk_start_offset}) skipped: "
        f"{exc or type(exc).__name__}; it held log times {start:g} to {end:g} s"
    )


def _chunk_bytes(data: memoryview, index: ChunkIndex, checked: set[int]) -> Buffer:
    """Decompressed records of the chunk at ``index``, CRC checked unless in ``checked``."""
    head = chunk_head(data, index.chunk_start_offset)
    if not is_chunk_of(head, index.uncompressed_size):
        raise CorruptChunkError("chunk header does not match its index")
    raw = chunk_records(data, head)
    if ALL_CHUNKS not in checked and head.offset not in checked:
        check_crc(raw, head.crc)
        checked.add(head.offset)
    return Buffer(raw)


def _message_index(data: memoryview, at: int, channel_id: int) -> np.ndarray:
    """The ``(log time, offset)`` pairs of a message index record, shape (M, 2)."""
    opcode, length, channel, size = struct.unpack_from("<BQHI", data, at)
    if opcode != Opcode.MESSAGE_INDEX or channel != channel_id or length != 6 + size:
        raise CorruptChunkError("bad message index")
    return np.frombuffer(data, dtype="<u8", count=size // 8, offset=at + 15).reshape(-1, 2)


def _messages(chunk: Buffer, pairs: np.ndarray, channel_id: int) -> tuple[np.ndarray, np.ndarray]:
    """Start and end of the data of each indexed message record in ``chunk``."""
    offsets = pairs[:, 1].astype(np.int64)
    if offsets.size and (offsets.min() < 0 or offsets.max() + _DATA_AT > chunk.size):
        raise CorruptChunkError("message index points outside its chunk")
    lengths = chunk.word(offsets + 1).astype(np.int64)
    ends = offsets + 9 + lengths
    bad = (chunk.byte(offsets) != Opcode.MESSAGE) | (
        chunk.short(offsets + _CHANNEL_AT) != channel_id
    )
    bad |= (chunk.word(offsets + _LOG_TIME_AT) != pairs[:, 0]) | (lengths < _DATA_AT - 9)
    if bad.any() or (ends > chunk.size).any():
        raise CorruptChunkError("message record does not match its index")
    return offsets + _DATA_AT, ends


def _needed(index: ChunkIndex, channels: set[int], window: tuple[int | None, int | None]) -> bool:
    """Whether a chunk holds a wanted channel and overlaps ``[start, end)``."""
    start, end = window
    if not channels & set(index.message_index_offsets):
        return False
    if start is not None and index.message_end_time < start:
        return False
    return end is None or index.message_start_time < end


def read_columns(
    path: Path,
    topics: list[str] | None,
    window: tuple[int | None, int | None],
    checked: set[int],
    damage: list[str] | None = None,
) -> tuple[dict[str, pd.DataFrame], list[str]]:
    """Decode the fixed-layout channels of a complete file into frames.

    A chunk that does not read back (CRC, compression or index damage) is
    skipped and the others are read; a damaged summary section is replaced by
    a linear scan (:func:`file_summary`). What was skipped is appended to
    ``damage``.

    Parameters
    ----------
    path : Path
        A complete MCAP file (with its summary section).
    topics : list of str, optional
        Topics to read (all when None).
    window : (int or None, int or None)
        Keep messages with ``start <= log_time < end`` (ns).
    checked : set of int
        Offsets of chunks whose CRC needs no check (see :func:`checked_chunks`);
        the chunks checked here are added.
    damage : list of str, optional
        Receives one line per damaged part of the file.

    Returns
    -------
    frames : dict of str to pandas.DataFrame
        Topic -> ``timestamp``, ``scenario`` and the fields, in file order.
    rest : list of str
        Requested topics this reader left to the general decoder.
    """
    data = memoryview(path.read_bytes())
    summary, notes = file_summary(path, data)
    wanted, rest = _wanted(summary, topics)
    if wanted:
        notes += _read_chunks(data, summary, wanted, window, checked)
    if damage is not None:
        damage.extend(notes)
    frames = {}
    for topic, gathered in wanted.values():
        if gathered.mismatch:
            rest.append(topic)
        elif gathered.parts:
            frames[topic] = gathered.frame()
    return frames, rest


def chunk_damage(path: Path, checked: set[int]) -> list[str]:
    """Damage of a complete file: its summary section and every chunk not yet checked."""
    data = memoryview(path.read_bytes())
    summary, notes = file_summary(path, data)
    return notes + _read_chunks(data, summary, {}, (None, None), checked)


def _wanted(
    summary: Summary, topics: list[str] | None
) -> tuple[dict[int, tuple[str, _Topic]], list[str]]:
    """Channel id -> (topic, gathered columns) for the fixed-layout channels; the rest."""
    wanted, rest = {}, []
    indexed = bool(summary.chunk_indexes) and all(
        index.message_index_offsets for index in summary.chunk_indexes
    )
    for channel in summary.channels.values():
        if topics is not None and channel.topic not in topics:
            continue
        schema = summary.schemas.get(channel.schema_id)
        fields = layout_fields(schema.name, schema.data) if schema else None
        if not indexed or fields is None or channel.message_encoding != "protobuf":
            rest.append(channel.topic)
        else:
            wanted[channel.id] = (channel.topic, _Topic(fields))
    return wanted, rest


def _read_chunks(
    data: memoryview,
    summary: Summary,
    wanted: dict[int, tuple[str, _Topic]],
    window: tuple[int | None, int | None],
    checked: set[int],
) -> list[str]:
    """Decode the wanted channels chunk by chunk; one line per skipped chunk."""
    skipped = []
    for number, index in enumerate(summary.chunk_indexes, 1):
        needed = _needed(index, set(wanted), window)
        if not needed and (ALL_CHUNKS in checked or index.chunk_start_offset in checked):
            continue
        marks = {cid: len(topic.parts) for cid, (_, topic) in wanted.items()}
        try:
            chunk = _chunk_bytes(data, index, checked)
            for channel_id, at in index.message_index_offsets.items():
                if needed and channel_id in wanted:
                    pairs = _message_index(data, at, channel_id)
                    _decode(chunk, pairs, channel_id, wanted[channel_id][1], window)
        except (CorruptChunkError, struct.error, ValueError, zstandard.ZstdError) as exc:
            for cid, mark in marks.items():
                del wanted[cid][1].parts[mark:]  # nothing of a skipped chunk is kept
            skipped.append(_chunk_note(index, number, len(summary.chunk_indexes), exc))
    if not skipped:
        checked.add(ALL_CHUNKS)
    return skipped


def _decode(
    chunk: Buffer,
    pairs: np.ndarray,
    channel_id: int,
    topic: _Topic,
    window: tuple[int | None, int | None],
) -> None:
    """Decode one channel's messages of one chunk into ``topic`` (or mark a mismatch)."""
    if topic.mismatch:
        return
    start, end = window
    keep = np.ones(len(pairs), dtype=bool)
    if start is not None:
        keep &= pairs[:, 0] >= start
    if end is not None:
        keep &= pairs[:, 0] < end
    pairs = pairs[keep]
    if not pairs.size:
        return
    begin, stop = _messages(chunk, pairs, channel_id)
    decoded = decode_messages(chunk, begin, stop, topic.fields)
    if decoded is None:
        topic.mismatch, topic.parts = True, []
    else:
        topic.add(*decoded)
