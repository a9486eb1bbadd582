"""The MCAP side of a run: protobuf channels, zstd chunks, metadata, attachments.

Messages arrive as whole batches (the pieces of :mod:`toolbox.recording.wire`)
and are laid out into chunks with numpy (:mod:`toolbox.recording.mcap_chunks`);
the other records (header, schemas, channels, metadata, attachments, summary,
footer) are written with the ``mcap`` package's record classes. The file is
the one the ``mcap`` package's ``Writer`` makes for the same messages (with
its zstd level, 3; the default here is a faster level, -1): every
sample is one MCAP message, schemas and channels go into the chunk that is
open when they are registered, every chunk is followed by its message indexes,
and the summary repeats schemas and channels and holds the statistics and the
chunk, attachment and metadata indexes.

Durability: every completed chunk is handed to the operating system right away
(the file object is flushed after each write), and the chunk in progress is
closed at least every ``flush_interval`` seconds. A process killed with
``kill -9`` therefore loses at most the last, unfinished chunk; the readers in
:mod:`toolbox.recording.mcap_read` recover everything before it. The writer
holds an exclusive ``flock`` on the file while it is open: a reader that can
take the lock knows no live process writes the file (:func:`writer_alive`),
whatever process ids have been reused since.
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import BinaryIO, Concatenate, ParamSpec, TypeVar

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    ChunkIndex,
    McapRecord,
    Metadata,
    MetadataIndex,
    Schema,
)
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import LIBRARY_IDENTIFIER, MCAP0_MAGIC

from toolbox import APP_ID, __version__
from toolbox.errors import ToolboxError
from toolbox.recording.mcap_chunks import ZSTD_LEVEL, OpenChunk, message_records, split_points
from toolbox.recording.mcap_summary import Summary, header_record
from toolbox.recording.schema import TopicSchema
from toolbox.recording.wire import Piece

P = ParamSpec("P")
R = TypeVar("R")

#: Default uncompressed chunk size in bytes (about 10,000 messages of 8 doubles).
DEFAULT_CHUNK_SIZE = 1024 * 1024
#: Default longest time, in seconds, a chunk stays open while messages arrive.
DEFAULT_FLUSH_INTERVAL = 1.0


def record_bytes(record: McapRecord) -> bytes:
    """One record serialised with the ``mcap`` package."""
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


def open_new(path: Path) -> BinaryIO:
    """Create ``path`` for writing (an existing file is an error)."""
    return path.open("xb")


#: Descriptors of the MCAP files this process is writing (and holds locked).
_LOCKED_FDS: set[int] = set()


def _close_in_child() -> None:
    """In a forked child: close the inherited descriptors of the files being written,
    so that a child (the Rerun writer, a plot) never keeps a dead writer's lock alive."""
    for fd in _LOCKED_FDS:
        with contextlib.suppress(OSError):
            os.close(fd)
    _LOCKED_FDS.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_close_in_child)


def writer_alive(path: Path) -> bool:
    """Whether a live process holds the writer's lock on the MCAP file ``path``."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return False
    finally:
        os.close(fd)
    return False


def _disk_write(
    method: Callable[Concatenate[McapRunWriter, P], R],
) -> Callable[Concatenate[McapRunWriter, P], R]:
    """A writer method whose failed writes (e.g. a full disk) become one-line errors.

    The first ``OSError`` abandons the file (:meth:`McapRunWriter._abandon`);
    every later call raises the same :class:`~toolbox.errors.ToolboxError`.
    """

    @functools.wraps(method)
    def wrapper(self: McapRunWriter, *args: P.args, **kwargs: P.kwargs) -> R:
        if self.failed is not None:
            raise ToolboxError(self.failed)
        try:
            return method(self, *args, **kwargs)
        except OSError as exc:
            self._abandon(f"cannot write {self.path}: {exc.strerror or exc}")
            raise ToolboxError(self.failed) from None

    return wrapper


class McapRunWriter:
    """Write one run's MCAP file.

    Parameters
    ----------
    path : Path
        File to create; an existing file is an error (never overwritten).
    chunk_size : int
        Uncompressed bytes after which a chunk is compressed and written.
    flush_interval : float
        Seconds after which the open chunk is closed at the next write.
    compression_level : int
        zstd level of the chunks (3 is the ``mcap`` package's level).
    """

    def __init__(
        self,
        path: Path,
        *,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        flush_interval: float = DEFAULT_FLUSH_INTERVAL,
        compression_level: int = ZSTD_LEVEL,
    ) -> None:
        try:
            self._fh = open_new(path)
        except OSError as exc:
            raise ToolboxError(f"cannot create {path}: {exc.strerror}") from None
        # Held until the file is closed (or the process dies): tells readers the writer lives.
        fcntl.flock(self._fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        _LOCKED_FDS.add(self._fh.fileno())
        self.path = path
        self._chunk_size = chunk_size
        self._compressor = zstandard.ZstdCompressor(level=compression_level)
        self._chunk = OpenChunk()
        self._summary = Summary()
        self._flush_interval = flush_interval
        self._last_flush = time.monotonic()
        self._channels: dict[str, int] = {}
        self._sequence: dict[str, int] = {}
        self.closed = False
        #: Why writing stopped (one line), once an operating-system write failed.
        self.failed: str | None = None
        self._start(f"{APP_ID}/{__version__} {LIBRARY_IDENTIFIER}")

    @_disk_write
    def _start(self, library: str) -> None:
        """Write the magic and the header record."""
        self._fh.write(MCAP0_MAGIC + record_bytes(header_record(library)))
        self._fh.flush()

    def _abandon(self, problem: str) -> None:
        """Stop writing after a failed write: close the file as it is (the tail may be cut).

        Nothing more is appended, so the file reads back like the file of a
        killed run: everything up to the last complete chunk.
        """
        self.failed, self.closed = problem, True
        _LOCKED_FDS.discard(self._fh.fileno())
        with contextlib.suppress(OSError):  # the buffered tail could not be written either
            self._fh.close()

    @_disk_write
    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """Write a metadata record (string keys and values) straight to disk."""
        offset, length = self._append(Metadata(name=name, metadata=dict(data)))
        self._summary.metadata.append(MetadataIndex(offset=offset, length=length, name=name))
        self._fh.flush()

    @_disk_write
    def add_attachment(self, name: str, media_type: str, data: bytes, time_ns: int) -> None:
        """Write an attachment record (e.g. the config file) straight to disk."""
        record = Attachment(
            create_time=time_ns, log_time=time_ns, name=name, media_type=media_type, data=data
        )
        offset, length = self._append(record)
        self._summary.attachments.append(
            AttachmentIndex(
                offset=offset,
                length=length,
                create_time=time_ns,
                log_time=time_ns,
                data_size=len(data),
                name=name,
                media_type=media_type,
            )
        )
        self._fh.flush()

    def register(self, schema: TopicSchema, units: Mapping[str, str]) -> None:
        """Register the schema and channel of ``schema.topic``.

        ``units`` (field -> unit) become channel metadata keys ``unit.<field>``.
        """
        schema_id = len(self._summary.schemas) + 1
        record = Schema(
            id=schema_id,
            name=schema.full_name,
            encoding=SchemaEncoding.Protobuf,
            data=schema.schema_data,
        )
        self._summary.schemas.append(record)
        self._add_to_chunk(record)
        channel_id = len(self._summary.channels) + 1
        channel = Channel(
            id=channel_id,
            topic=schema.topic,
            message_encoding=MessageEncoding.Protobuf,
            schema_id=schema_id,
            metadata={f"unit.{field}": unit for field, unit in units.items() if unit},
        )
        self._summary.channels.append(channel)
        self._add_to_chunk(channel)
        self._channels[schema.topic] = channel_id
        self._sequence[schema.topic] = 0

    @_disk_write
    def write(self, topic: str, t_ns: np.ndarray, payload: Sequence[Piece]) -> None:
        """Append one message per sample to the channel of ``topic``.

        Parameters
        ----------
        topic : str
            A topic registered with :meth:`register`.
        t_ns : ndarray of int64, shape (N,)
            Log and publish time of each message, in nanoseconds.
        payload : sequence of Piece
            The serialised messages, as pieces of N rows.
        """
        channel_id = self._channels[topic]
        pieces, sizes = message_records(channel_id, self._sequence[topic], t_ns, payload)
        self._summary.count_messages(channel_id, t_ns)
        for rows, close in split_points(sizes, self._chunk.size, self._chunk_size):
            self._chunk.add_messages(channel_id, pieces, sizes, t_ns, rows)
            if close:
                self._close_chunk()
        self._sequence[topic] += t_ns.size
        self._flush()

    @_disk_write
    def finish(self) -> None:
        """Write the last chunk, the summary section and the footer, and close."""
        if self.closed:
            return
        self.closed = True
        try:
            self._close_chunk()
            self._fh.write(self._summary.closing_bytes(self._fh.tell()) + MCAP0_MAGIC)
        finally:
            _LOCKED_FDS.discard(self._fh.fileno())
            self._fh.close()

    def _append(self, record: McapRecord) -> tuple[int, int]:
        """Write a record outside any chunk; return its offset and length in bytes."""
        data = record_bytes(record)
        offset = self._fh.tell()
        self._fh.write(data)
        return offset, len(data)

    def _add_to_chunk(self, record: Schema | Channel) -> None:
        """Put a schema or channel record into the open chunk."""
        self._chunk.add_record(record_bytes(record))
        if self._chunk.size > self._chunk_size:
            self._close_chunk()

    def _close_chunk(self) -> None:
        """Compress and write the open chunk and its message indexes (if it has messages)."""
        chunk = self._chunk
        if chunk.messages == 0:
            return
        record = chunk.chunk(self._compressor)
        start, length = self._append(record)
        index_start = self._fh.tell()
        offsets = {}
        for channel_id, data in chunk.index_records():
            offsets[channel_id] = self._fh.tell()
            self._fh.write(data)
        self._summary.chunks.append(
            ChunkIndex(
                message_start_time=record.message_start_time,
                message_end_time=record.message_end_time,
                chunk_start_offset=start,
                chunk_length=length,
                message_index_offsets=offsets,
                message_index_length=self._fh.tell() - index_start,
                compression=record.compression,
                compressed_size=len(record.data),
                uncompressed_size=record.uncompressed_size,
            )
        )
        self._chunk = OpenChunk()

    def _flush(self) -> None:
        """Hand finished chunks to the OS; close the open chunk when it is old."""
        now = time.monotonic()
        if now - self._last_flush >= self._flush_interval:
            self._close_chunk()
            self._last_flush = now
        self._fh.flush()
