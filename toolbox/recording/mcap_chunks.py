"""MCAP chunks built from whole columns: message records and message indexes with numpy.

An MCAP message record is ``opcode (1) | record length (8) | channel id (2) |
sequence (4) | log time (8) | publish time (8) | data``, little endian. The
records of a batch are laid out with :func:`toolbox.recording.wire.join_rows`
(the record header as pieces before the protobuf pieces), so no Python object
is made per message. The bytes, the chunk boundaries and the message indexes
are those the ``mcap`` package's writer makes for the same messages
(``tests/test_recording_mcap_writer.py``).
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import zstandard
from mcap.opcode import Opcode
from mcap.records import Chunk

from toolbox.recording.wire import Piece, constant, join_rows, total_lengths

#: Bytes of a message record before its data.
MESSAGE_HEADER = 1 + 8 + 2 + 4 + 8 + 8
#: zstd level of the chunks: a fast level, about 2.5 times faster than the
#: ``mcap`` package's level 3 for about 7 % larger chunks (see ``docs/logging.md``).
ZSTD_LEVEL = -1


def message_records(
    channel_id: int, sequence: int, t_ns: np.ndarray, payload: Sequence[Piece]
) -> tuple[list[Piece], np.ndarray]:
    """Pieces of the message records of a batch, and each record's size in bytes.

    Parameters
    ----------
    channel_id : int
        Channel of every message.
    sequence : int
        Sequence number of the first message (wraps at 2**32).
    t_ns : ndarray of int64, shape (N,)
        Log and publish time of each message, in nanoseconds.
    payload : sequence of Piece
        The serialised messages (pieces of N rows).
    """
    n = t_ns.size
    data_lengths = total_lengths(payload)
    sequences = (np.arange(n, dtype=np.uint64) + np.uint64(sequence)) & np.uint64(0xFFFFFFFF)
    times = Piece.of_numbers(t_ns, "<u8")
    header = [
        constant(bytes([Opcode.MESSAGE]), n),
        Piece.of_numbers(data_lengths + (MESSAGE_HEADER - 9), "<u8"),
        constant(channel_id.to_bytes(2, "little"), n),
        Piece.of_numbers(sequences, "<u4"),
        times,
        times,
    ]
    return [*header, *payload], data_lengths + MESSAGE_HEADER


def message_index(channel_id: int, log_times: np.ndarray, offsets: np.ndarray) -> bytes:
    """A message index record: ``(log time, offset in the chunk)`` per message."""
    pairs = np.column_stack([log_times, offsets]).astype("<u8")
    body = 16 * len(pairs)
    head = bytes([Opcode.MESSAGE_INDEX]) + (2 + 4 + body).to_bytes(8, "little")
    return head + channel_id.to_bytes(2, "little") + body.to_bytes(4, "little") + pairs.tobytes()


@dataclass
class OpenChunk:
    """The records of the chunk being filled, and its message index entries."""

    parts: list[bytes | np.ndarray] = field(default_factory=list)
    size: int = 0
    messages: int = 0
    start_ns: int = 0
    end_ns: int = 0
    index: dict[int, list[tuple[np.ndarray, np.ndarray]]] = field(default_factory=dict)

    def add_record(self, record: bytes) -> None:
        """Append a schema or channel record."""
        self.parts.append(record)
        self.size += len(record)

    def add_messages(
        self,
        channel_id: int,
        pieces: Sequence[Piece],
        sizes: np.ndarray,
        t_ns: np.ndarray,
        rows: slice,
    ) -> None:
        """Append the message records ``rows`` of a batch (see :func:`message_records`)."""
        times = t_ns[rows]
        ends = np.cumsum(sizes[rows])
        self.index.setdefault(channel_id, []).append((times, self.size + ends - sizes[rows]))
        self.parts.append(join_rows(pieces, rows.start, rows.stop))
        low, high = int(times.min()), int(times.max())
        self.start_ns = low if self.messages == 0 else min(self.start_ns, low)
        self.end_ns = max(self.end_ns, high)
        self.messages += times.size
        self.size += int(ends[-1])

    def chunk(self, compressor: zstandard.ZstdCompressor) -> Chunk:
        """The chunk record (zstd-compressed, with the CRC of its uncompressed records)."""
        data = b"".join(bytes(p) for p in self.parts)
        return Chunk(
            compression="zstd",
            data=compressor.compress(data),
            message_start_time=self.start_ns,
            message_end_time=self.end_ns,
            uncompressed_crc=zlib.crc32(data),
            uncompressed_size=len(data),
        )

    def index_records(self) -> list[tuple[int, bytes]]:
        """``(channel id, message index record)`` per channel, in order of first message."""
        out = []
        for channel_id, entries in self.index.items():
            times = np.concatenate([t for t, _ in entries])
            offsets = np.concatenate([o for _, o in entries])
            out.append((channel_id, message_index(channel_id, times, offsets)))
        return out


def split_points(sizes: np.ndarray, used: int, limit: int) -> list[tuple[slice, bool]]:
    """Cut a batch into chunk-sized row ranges, like the ``mcap`` writer.

    A chunk is closed right after the message that takes it past ``limit`` bytes.

    Parameters
    ----------
    sizes : ndarray of int64, shape (N,)
        Record sizes of the batch.
    used : int
        Bytes already in the open chunk.
    limit : int
        The chunk size.

    Returns
    -------
    list of (slice, bool)
        Row ranges in order, and whether the chunk is to be closed after each.
    """
    ends = np.cumsum(sizes)
    out, start, base = [], 0, 0
    while start < sizes.size:
        stop = int(np.searchsorted(ends, limit - used + base, side="right")) + 1
        close = stop <= sizes.size
        stop = min(stop, sizes.size)
        out.append((slice(start, stop), close))
        base, start, used = int(ends[stop - 1]), stop, 0
    return out
