"""Reading one MCAP chunk record: its header, its decompressed records, its CRC.

The one place where the toolbox parses a chunk record itself, for the linear
scan (:mod:`toolbox.recording.mcap_scan`) and the column reader
(:mod:`toolbox.recording.mcap_columns`). A chunk record is ``opcode (1) |
record length (8) | message start time (8) | message end time (8) |
uncompressed size (8) | uncompressed CRC-32 (4) | compression (4 + n) |
compressed size (8) | records``, little endian. The compressions read are
those the writer uses (``zstd``) and none (``""``); the ``mcap`` package's
reader (:func:`mcap.reader.make_reader`) is the oracle in the tests.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass

import zstandard
from mcap.opcode import Opcode

#: ``opcode, record length, start ns, end ns, uncompressed size, CRC, name length``.
CHUNK_HEAD = struct.Struct("<BQQQQII")
_STORED = struct.Struct("<Q")


class CorruptChunkError(Exception):
    """A chunk or its message index does not read back as written."""


@dataclass(frozen=True)
class ChunkHead:
    """The header fields of a chunk record.

    Attributes
    ----------
    offset : int
        Byte offset of the record (its opcode) in the file.
    opcode : int
        The record's opcode (:data:`mcap.opcode.Opcode.CHUNK` for a chunk).
    start_ns, end_ns : int
        Log times of the first and last message in the chunk.
    size : int
        Size of the uncompressed records.
    crc : int
        CRC-32 of the uncompressed records (0: none).
    compression : str
        ``"zstd"`` or ``""`` (undecodable bytes replaced).
    stored : int
        Size of the compressed records.
    body : int
        Byte offset of the compressed records in the file.
    """

    offset: int
    opcode: int
    start_ns: int
    end_ns: int
    size: int
    crc: int
    compression: str
    stored: int
    body: int


def chunk_head(data: memoryview, at: int) -> ChunkHead:
    """The header of the chunk record at byte ``at`` of ``data`` (raises ``struct.error``).

    Parameters
    ----------
    data : memoryview
        The file's bytes.
    at : int
        Offset of the record's opcode.

    Returns
    -------
    ChunkHead
        Its fields, as stored (not checked).
    """
    opcode, _length, start_ns, end_ns, size, crc, name_len = CHUNK_HEAD.unpack_from(data, at)
    name_at = at + CHUNK_HEAD.size
    compression = bytes(data[name_at : name_at + name_len]).decode("utf-8", "replace")
    (stored,) = _STORED.unpack_from(data, name_at + name_len)
    body = name_at + name_len + _STORED.size
    return ChunkHead(at, opcode, start_ns, end_ns, size, crc, compression, stored, body)


def check_crc(data: bytes, expected: int) -> None:
    """Raise :class:`CorruptChunkError` unless ``data`` has the CRC-32 ``expected`` (0: none)."""
    if expected and zlib.crc32(data) != expected:
        raise CorruptChunkError("chunk CRC mismatch")


def chunk_records(data: memoryview, head: ChunkHead) -> bytes:
    """The decompressed records of the chunk ``head`` (CRC not checked).

    Parameters
    ----------
    data : memoryview
        The file's bytes.
    head : ChunkHead
        The chunk's header (:func:`chunk_head`).

    Returns
    -------
    bytes
        ``head.size`` bytes of records.

    Raises
    ------
    CorruptChunkError
        For another compression or a size other than the header's.
    zstandard.ZstdError
        For compressed bytes that do not decompress.
    """
    stored = data[head.body : head.body + head.stored]
    if head.compression == "zstd":
        raw = zstandard.ZstdDecompressor().decompress(stored, max_output_size=head.size)
    elif head.compression == "":
        raw = bytes(stored)
    else:
        raise CorruptChunkError(f"unsupported chunk compression {head.compression!r}")
    if len(raw) != head.size:
        raise CorruptChunkError("chunk size mismatch")
    return raw


def is_chunk_of(head: ChunkHead, uncompressed_size: int) -> bool:
    """Whether ``head`` is a chunk record of the size its chunk index gives."""
    return head.opcode == Opcode.CHUNK and head.size == uncompressed_size
