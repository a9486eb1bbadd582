"""Low-level MCAP reading: messages to Arrow through rerun-sdk, metadata through ``mcap``.

Messages are decoded as whole columns with numpy or by rerun-sdk's MCAP reader
(:class:`rerun.chunk.McapReader`, Rust), which turns any protobuf messages into
Arrow struct columns with named fields; both are an order of magnitude faster
than decoding message by message in Python (see ``docs/logging.md``). Topic
and time-window filters are handed to both. Metadata records are read with
the ``mcap`` package from the summary index (complete files) or by a record
scan that skips chunk contents (truncated files).

A file without the closing MCAP magic (a run killed before it finished) is
read in recovery mode up to its last complete chunk, with a
:class:`TruncatedRunWarning`.

Complete files whose messages follow the toolbox's fixed layout are decoded
without rerun-sdk, in one pass that decompresses every chunk once and checks
its CRC (:mod:`toolbox.recording.mcap_columns`). Before rerun-sdk's reader is
used, every chunk is decompressed and checked against its CRC
(:func:`verify_chunks`): rerun-sdk 0.41's reader does not return on a chunk
whose compressed bytes are damaged, so damaged files are rejected up front
with a :class:`~toolbox.errors.LogReadError` naming them. Either check is done
once per file version (path, size, modification time) in a process.

A finished file with damaged chunks is read without them, with a
:class:`DamagedRunWarning` naming what was skipped; one whose summary section
is damaged is read by a linear scan (:mod:`toolbox.recording.mcap_scan`).
"""

from __future__ import annotations

import itertools
import struct
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import zstandard
from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Chunk, McapRecord, Metadata
from mcap.stream_reader import StreamReader, get_chunk_data_stream
from rerun.chunk import McapReader

from toolbox.errors import ConfigError, LogReadError
from toolbox.recording.mcap_columns import ALL_CHUNKS, checked_chunks, read_columns
from toolbox.recording.mcap_scan import file_summary, scan

MAGIC = b"\x89MCAP0\r\n"
_RECORD_LIMIT = 1 << 30
_NS = 1_000_000_000
_MESSAGE_SUFFIX = ":message"


class LogReadWarning(UserWarning):
    """A recorded file was skipped or read only in part."""


class TruncatedRunWarning(LogReadWarning):
    """An MCAP file has no footer (the run was killed); read up to its last chunk."""


class DamagedRunWarning(LogReadWarning):
    """Parts of an MCAP file are damaged; the readable chunks were read, the others skipped."""


def _first_line(exc: BaseException) -> str:
    """First line of an exception message (for one-line errors)."""
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0]


def mcap_state(path: Path) -> bool:
    """Check that ``path`` is an MCAP file; return whether it is complete.

    Returns
    -------
    bool
        True when the file ends with the MCAP magic (it was finished).
    """
    try:
        with path.open("rb") as fh:
            head = fh.read(len(MAGIC))
            size = fh.seek(0, 2)
            fh.seek(max(size - len(MAGIC), 0))
            tail = fh.read(len(MAGIC))
    except FileNotFoundError:
        raise LogReadError(f"{path}: file not found") from None
    except OSError as exc:
        raise LogReadError(f"{path}: cannot read ({exc.strerror})") from None
    if head != MAGIC:
        raise LogReadError(f"{path}: not an MCAP file (bad magic)")
    return size >= 2 * len(MAGIC) and tail == MAGIC


def _iter_records(path: Path, complete: bool) -> Iterator[tuple[int, McapRecord, bool]]:
    """Top-level records (chunks not opened) as ``(index, record, at end of file)``.

    A file without footer may end in an unfinished record; that tail ends the
    iteration quietly. Any other failure is corruption and raises.
    """
    with path.open("rb") as fh:
        size = fh.seek(0, 2)
        fh.seek(0)
        records = StreamReader(fh, emit_chunks=True, record_size_limit=_RECORD_LIMIT).records
        for index in itertools.count():
            try:
                record = next(records)
            except StopIteration:
                return
            except (McapError, struct.error, ValueError) as exc:
                if not complete and fh.tell() >= size:
                    return  # the unfinished tail of a killed run
                raise LogReadError(
                    f"{path}: corrupt MCAP file (record {index}: {_first_line(exc)})"
                ) from None
            yield index, record, fh.tell() >= size


def _scan_metadata(path: Path) -> list[Metadata]:
    """Metadata records of a file without footer, by a scan that skips chunk contents."""
    return [r for _, r, _ in _iter_records(path, complete=False) if isinstance(r, Metadata)]


def read_metadata(path: Path) -> tuple[list[tuple[str, dict[str, str]]], bool]:
    """All metadata records of an MCAP file, in file order.

    A finished file whose summary section is damaged is read by a linear scan.

    Returns
    -------
    records : list of (str, dict)
        ``(name, key -> value)`` per record.
    complete : bool
        Whether the file has its footer.
    """
    complete = mcap_state(path)
    if not complete:
        return [(r.name, dict(r.metadata)) for r in _scan_metadata(path)], False
    try:
        with path.open("rb") as fh:
            reader = SeekingReader(fh, record_size_limit=_RECORD_LIMIT)
            records = [(r.name, dict(r.metadata)) for r in reader.iter_metadata()]
    except (McapError, struct.error, ValueError):
        return scan(memoryview(path.read_bytes())).metadata, True
    return records, True


def stream_damage(path: Path, complete: bool) -> list[str]:
    """Chunks that do not decompress or match their CRC, found by a record scan.

    The unreadable last chunk of a file without footer is its truncated tail,
    not damage.
    """
    damage = []
    try:
        for index, record, at_end in _iter_records(path, complete):
            if not isinstance(record, Chunk):
                continue
            try:
                get_chunk_data_stream(record, validate_crc=True)
            except (McapError, ValueError, zstandard.ZstdError) as exc:
                if not complete and at_end:
                    break
                damage.append(f"record {index}: {_first_line(exc)}")
    except LogReadError as exc:
        damage.append(str(exc).split(": corrupt MCAP file ", 1)[-1].strip("()"))
    return damage


def verify_chunks(path: Path, complete: bool) -> None:
    """Check that every chunk decompresses and matches its CRC (once per file version).

    Parameters
    ----------
    path : Path
        The MCAP file.
    complete : bool
        Whether the file has its footer; if not, an unreadable last chunk is the
        truncated tail and is accepted.
    """
    checked = checked_chunks(path)
    if ALL_CHUNKS in checked:
        return
    damage = stream_damage(path, complete)
    if damage:
        raise LogReadError(f"{path}: corrupt MCAP file ({damage[0]})")
    checked.add(ALL_CHUNKS)


def _open_reader(
    path: Path, topics: list[str] | None, start_ns: int | None, end_ns: int | None
) -> McapReader:
    """A rerun-sdk MCAP reader with filters pushed down; warns on truncated files."""
    complete = mcap_state(path)
    verify_chunks(path, complete)
    if not complete:
        warnings.warn(
            TruncatedRunWarning(
                f"{path}: MCAP file is truncated (run did not finish); "
                "reading up to its last complete chunk"
            ),
            stacklevel=3,
        )
    include = None if topics is None else [f"^{_regex_escape(t)}$" for t in topics]
    return McapReader(
        path,
        timeline_type="duration_ns",
        decoders=["protobuf"],
        include_topic_regex=include,
        start_time_ns=start_ns,
        end_time_ns=end_ns,
        recover=not complete,
    )


def _regex_escape(text: str) -> str:
    """Escape RE2 metacharacters in a topic name."""
    return "".join(f"\\{c}" if c in r"\.^$|?*+()[]{}" else c for c in text)


def _struct_table(structs: pa.StructArray) -> pa.Table:
    """Decoded messages -> table with ``timestamp`` (int64 ns), ``scenario`` and fields."""
    names = [structs.type.field(i).name for i in range(structs.type.num_fields)]
    columns = dict(zip(names, structs.flatten(), strict=True))
    stamp = columns.pop("timestamp")
    seconds = stamp.field("seconds").to_numpy(zero_copy_only=False).astype(np.int64)
    nanos = stamp.field("nanos").to_numpy(zero_copy_only=False).astype(np.int64)
    return pa.table({"timestamp": pa.array(seconds * _NS + nanos), **columns})


def _read_general(
    path: Path, topics: list[str] | None, start_ns: int | None, end_ns: int | None
) -> dict[str, pd.DataFrame]:
    """Decode with rerun-sdk's MCAP reader (any protobuf schema; truncated files)."""
    try:
        chunks = _open_reader(path, topics, start_ns, end_ns).stream().to_chunks()
    except LogReadError:
        raise
    except (ValueError, OSError) as exc:
        raise LogReadError(f"{path}: cannot read MCAP file ({_first_line(exc)})") from None
    parts: dict[str, list[pa.Array]] = {}
    for chunk in chunks:
        batch = chunk.to_record_batch()
        for index, field in enumerate(batch.schema):
            if field.name.endswith(_MESSAGE_SUFFIX) and pa.types.is_list(field.type):
                parts.setdefault(chunk.entity_path, []).append(pc.list_flatten(batch.column(index)))
    return {
        topic: _struct_table(pa.concat_arrays(arrays)).to_pandas()
        for topic, arrays in parts.items()
    }


def read_topics(
    path: Path,
    topics: list[str] | None = None,
    start_ns: int | None = None,
    end_ns: int | None = None,
) -> dict[str, pd.DataFrame]:
    """Decode the messages of an MCAP file into one frame per topic.

    Complete files are read in one pass with numpy where the messages follow
    the toolbox's fixed layout (:func:`~toolbox.recording.mcap_columns.read_columns`);
    other topics, and truncated files, go through rerun-sdk's reader.

    Parameters
    ----------
    path : Path
        The MCAP file.
    topics : list of str, optional
        Topics to decode (all when None).
    start_ns, end_ns : int, optional
        Keep messages with ``start_ns <= log_time < end_ns``.

    Returns
    -------
    dict of str to pandas.DataFrame
        Topic -> frame with columns ``timestamp`` (int64 ns), ``scenario`` and the
        topic's fields (rows in file order, or time-sorted per chunk).
    """
    if not mcap_state(path):
        return _read_general(path, topics, start_ns, end_ns)
    damage: list[str] = []
    frames, rest = read_columns(path, topics, (start_ns, end_ns), checked_chunks(path), damage)
    if damage:
        note = f"{path}: damaged MCAP file; {'; '.join(damage)}"
        warnings.warn(DamagedRunWarning(note), stacklevel=3)
    if rest:
        frames.update(_read_general(path, rest, start_ns, end_ns))
    return frames


def recorded_topics(path: Path) -> set[str]:
    """Topics with at least one channel in an MCAP file (empty when unreadable)."""
    try:
        complete = mcap_state(path)
        if complete:
            return {channel.topic for channel in file_summary(path)[0].channels.values()}
        verify_chunks(path, complete)
        info = McapReader(path, decoders=["protobuf"], recover=not complete).info()
    except (LogReadError, ValueError, OSError):
        return set()
    return {channel.topic for channel in info.channels}


def require_topic(paths: list[Path], *topics: str) -> None:
    """Raise a one-line :class:`ConfigError` unless some file records each of
    ``topics`` (a topic name that matches nothing recorded is a bad argument, not a
    bad file); the files' topics are read once, the first unrecorded one is named."""
    if not topics:
        return
    known = set().union(*(recorded_topics(p) for p in paths)) if paths else set()
    for topic in topics:
        if topic not in known:
            listed = ", ".join(sorted(known)) or "none"
            raise ConfigError(f"no topic {topic} in the selected runs (recorded: {listed})")
