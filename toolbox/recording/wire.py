"""Protobuf wire format of whole columns with numpy (no message objects).

The messages of a topic have a fixed layout (see :mod:`toolbox.recording.schema`):
``timestamp`` (field 1, a ``google.protobuf.Timestamp`` whose ``seconds`` and
``nanos`` are varints left out when zero), ``scenario`` (field 2, left out when
empty) and the signal fields from number 3, every one present (proto3
``optional``). Protobuf serialises fields in field-number order, so each
message is a row of byte *pieces*: a tag, a length, a varint, 8 bytes of a
double. :func:`message_pieces` builds those pieces for a batch at once and
:func:`join_rows` lays them out message after message. The bytes are those
that ``SerializeToString()`` produces (``tests/test_recording_wire.py``).

String fields have no fixed width here; a batch with one is encoded by the
protobuf library instead (:func:`message_pieces` returns None).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

#: Protobuf wire types.
VARINT, FIXED64, LENGTH_DELIMITED = 0, 1, 2
_NS = 1_000_000_000
_SHIFTS = np.arange(10, dtype=np.uint64) * np.uint64(7)
#: Largest value of a varint of 1, 2, ... 9 bytes.
_VARINT_LIMITS = (np.uint64(1) << _SHIFTS[1:]) - np.uint64(1)
#: numpy kind -> wire type of the signal fields that have a fixed layout.
WIRE_TYPES = {"f": FIXED64, "i": VARINT, "u": VARINT, "b": VARINT}


@dataclass(frozen=True)
class Piece:
    """One column of per-row bytes: row ``i`` is ``data[i, :lengths[i]]``.

    Attributes
    ----------
    data : ndarray of uint8, shape (N, W)
        Bytes of each row, padded to the width W.
    lengths : ndarray of int64, shape (N,), or None
        Used bytes of each row; None when every row uses all W bytes.
    values : ndarray, shape (N,), or None
        The same bytes as one little-endian number per row (W = its item size),
        when the piece was made from one; copied faster than W single bytes.
    """

    data: np.ndarray
    lengths: np.ndarray | None = None
    values: np.ndarray | None = None

    @classmethod
    def of_numbers(cls, values: np.ndarray, dtype: str) -> Piece:
        """Fixed-width little-endian bytes of each value (e.g. ``dtype="<f8"``)."""
        raw = np.ascontiguousarray(values, dtype=dtype)
        return cls(raw.view(np.uint8).reshape(raw.size, raw.itemsize), values=raw)

    def row_lengths(self) -> np.ndarray:
        """Used bytes of each row, shape (N,)."""
        if self.lengths is None:
            return np.full(self.data.shape[0], self.data.shape[1], dtype=np.int64)
        return self.lengths


def varint(value: int) -> bytes:
    """Base-128 varint of a non-negative integer below 2**64."""
    out = bytearray()
    while True:
        byte, value = value & 0x7F, value >> 7
        out.append(byte | (0x80 if value else 0))
        if not value:
            return bytes(out)


def tag(number: int, wire_type: int) -> bytes:
    """Key of a field: varint of ``number << 3 | wire_type``."""
    return varint(number << 3 | wire_type)


def constant(data: bytes, n: int) -> Piece:
    """The same bytes in each of ``n`` rows."""
    row = np.frombuffer(data, dtype=np.uint8)
    return Piece(np.broadcast_to(row, (n, row.size)))


def varints(values: np.ndarray) -> Piece:
    """Varints of 64-bit integers (negative int64 as their two's complement, 10 bytes)."""
    if values.dtype.kind == "u":
        bits = values.astype(np.uint64)
    else:
        bits = values.astype(np.int64).view(np.uint64)
    lengths = 1 + np.searchsorted(_VARINT_LIMITS, bits, side="left")
    width = int(lengths.max(initial=1))
    groups = (bits[:, None] >> _SHIFTS[:width]) & np.uint64(0x7F)
    more = np.arange(width) < (lengths[:, None] - 1)
    data = (groups | (more.astype(np.uint64) << np.uint64(7))).astype(np.uint8)
    return Piece(data, lengths.astype(np.int64))


def prefixed(key: bytes, body: Piece, present: np.ndarray | None = None) -> list[Piece]:
    """``key`` followed by ``body`` in each row; rows where ``present`` is False are empty."""
    n = body.data.shape[0]
    if present is None:
        return [constant(key, n), body]
    head = np.broadcast_to(np.frombuffer(key, dtype=np.uint8), (n, len(key)))
    return [
        Piece(head, np.where(present, len(key), 0)),
        Piece(body.data, np.where(present, body.row_lengths(), 0)),
    ]


def field_pieces(number: int, kind: str, values: np.ndarray) -> list[Piece]:
    """A signal field of every row: key and value (``kind`` from :data:`WIRE_TYPES`)."""
    key = tag(number, WIRE_TYPES[kind])
    if kind == "f":
        return prefixed(key, Piece.of_numbers(values, "<f8"))
    if kind == "b":
        return prefixed(key, Piece(values.astype(np.uint8).reshape(-1, 1)))
    return prefixed(key, varints(values))


def timestamp_pieces(t_ns: np.ndarray) -> list[Piece]:
    """Field 1, ``google.protobuf.Timestamp {seconds, nanos}``, always present."""
    seconds, nanos = np.divmod(t_ns.astype(np.int64, copy=False), _NS)
    sec = prefixed(tag(1, VARINT), varints(seconds), seconds != 0)
    nsec = prefixed(tag(2, VARINT), varints(nanos), nanos != 0)
    size = total_lengths([*sec, *nsec]).astype(np.uint8).reshape(-1, 1)
    return [constant(tag(1, LENGTH_DELIMITED), t_ns.size), Piece(size), *sec, *nsec]


def message_pieces(
    fields: Sequence[tuple[str, str]],
    scenario: str,
    t_ns: np.ndarray,
    columns: Mapping[str, np.ndarray],
) -> list[Piece] | None:
    """The pieces of one message per sample, or None when a field is a string.

    Parameters
    ----------
    fields : sequence of (str, str)
        Signal field names and numpy kinds, numbered from 3.
    scenario : str
        The ``scenario`` field of every message.
    t_ns : ndarray of int64, shape (N,)
        Sample times in nanoseconds.
    columns : mapping of str to ndarray, each shape (N,)
        The values of each field.
    """
    if any(kind not in WIRE_TYPES for _name, kind in fields):
        return None
    pieces = timestamp_pieces(t_ns)
    text = scenario.encode("utf-8")
    if text:
        pieces.append(constant(tag(2, LENGTH_DELIMITED) + varint(len(text)) + text, t_ns.size))
    for index, (name, kind) in enumerate(fields):
        pieces.extend(field_pieces(index + 3, kind, np.asarray(columns[name])))
    return pieces


def from_messages(messages: Sequence[bytes]) -> Piece:
    """Serialised messages as one piece (for batches encoded by the protobuf library)."""
    lengths = np.fromiter(map(len, messages), dtype=np.int64, count=len(messages))
    data = np.zeros((len(messages), int(lengths.max(initial=0))), dtype=np.uint8)
    data[np.arange(data.shape[1]) < lengths[:, None]] = np.frombuffer(
        b"".join(messages), dtype=np.uint8
    )
    return Piece(data, lengths)


def total_lengths(pieces: Sequence[Piece]) -> np.ndarray:
    """Bytes of each row over all pieces, shape (N,)."""
    total = np.full(pieces[0].data.shape[0], 0, dtype=np.int64)
    total += sum(p.data.shape[1] for p in pieces if p.lengths is None)
    for piece in pieces:
        if piece.lengths is not None:
            total += piece.lengths
    return total


def _row_dtype(pieces: Sequence[Piece]) -> tuple[np.dtype, np.ndarray]:
    """A packed record type with one field per piece, and the pieces' byte offsets."""
    widths = [p.data.shape[1] for p in pieces]
    edges = np.cumsum([0, *widths])
    formats = [
        p.values.dtype if p.values is not None else np.dtype((np.uint8, (w,)))
        for p, w in zip(pieces, widths, strict=True)
    ]
    names = [f"p{k}" for k in range(len(pieces))]
    offsets, size = edges[:-1].tolist(), int(edges[-1])
    row = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": size})
    return row, edges


def _template(pieces: Sequence[Piece], edges: np.ndarray) -> tuple[np.ndarray, list[int]]:
    """The bytes shared by every row (constant pieces), and the other pieces' indices."""
    template = np.zeros(int(edges[-1]), dtype=np.uint8)
    varying = []
    for k, piece in enumerate(pieces):
        if piece.data.strides[0] == 0 and piece.lengths is None:
            template[edges[k] : edges[k + 1]] = piece.data[0]
        else:
            varying.append(k)
    return template, varying


def _used(pieces: Sequence[Piece], edges: np.ndarray, rows: slice, n: int) -> np.ndarray | None:
    """Which bytes of each padded row are used, shape (n, W); None when all are."""
    mask = None
    for k, piece in enumerate(pieces):
        if piece.lengths is not None:
            if mask is None:
                mask = np.ones((n, int(edges[-1])), dtype=bool)
            width = edges[k + 1] - edges[k]
            mask[:, edges[k] : edges[k + 1]] = np.arange(width) < piece.lengths[rows, None]
    return mask


def join_rows(pieces: Sequence[Piece], start: int = 0, stop: int | None = None) -> np.ndarray:
    """Rows ``start:stop`` laid out one after the other, each row its pieces in order.

    The rows are first written padded, as packed records with one field per
    piece (numbers copied as numbers), then the unused padding is dropped.

    Returns
    -------
    ndarray of uint8
        The concatenated bytes (row ``start`` first).
    """
    rows = slice(start, stop)
    n = len(range(*rows.indices(pieces[0].data.shape[0])))
    dtype, edges = _row_dtype(pieces)
    template, varying = _template(pieces, edges)
    matrix = np.empty((n, dtype.itemsize), dtype=np.uint8)
    matrix[:] = template
    records = matrix.view(dtype).reshape(n)
    for k in varying:
        piece = pieces[k]
        records[f"p{k}"] = (piece.data if piece.values is None else piece.values)[rows]
    mask = _used(pieces, edges, rows, n)
    return matrix.reshape(-1) if mask is None else matrix[mask]
