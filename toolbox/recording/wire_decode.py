"""Decoding whole columns of protobuf messages of the fixed layout with numpy.

The inverse of :mod:`toolbox.recording.wire`: given the bytes of many messages
(their start and end offsets in one buffer), read field after field for all of
them at once. A message that does not follow the layout exactly (a missing or
extra field, a field out of order, a wire type that differs) makes
:func:`decode_messages` return None, and the caller decodes with a general
protobuf decoder instead.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from google.protobuf import descriptor_pb2
from google.protobuf.message import DecodeError

from toolbox.recording.wire import LENGTH_DELIMITED, VARINT, WIRE_TYPES, tag

_FDP = descriptor_pb2.FieldDescriptorProto
_TYPE_KINDS = {
    _FDP.TYPE_DOUBLE: "f",
    _FDP.TYPE_INT64: "i",
    _FDP.TYPE_UINT64: "u",
    _FDP.TYPE_BOOL: "b",
}
_NS = 1_000_000_000


class _LayoutMismatchError(Exception):
    """Some message does not follow the fixed layout."""


def layout_fields(schema_name: str, schema_data: bytes) -> tuple[tuple[str, str], ...] | None:
    """The ``(name, kind)`` signal fields of a schema of the fixed layout, else None.

    Parameters
    ----------
    schema_name : str
        Full message name, e.g. ``auv_sosmc.ControllerState``.
    schema_data : bytes
        Serialised ``FileDescriptorSet``.
    """
    try:
        files = descriptor_pb2.FileDescriptorSet.FromString(schema_data).file
    except DecodeError:
        return None
    package, _, name = schema_name.rpartition(".")
    found = [m for f in files if f.package == package for m in f.message_type if m.name == name]
    if len(found) != 1:
        return None
    fields = sorted(found[0].field, key=lambda f: f.number)
    head = [(f.number, f.name, f.type) for f in fields[:2]]
    if head != [(1, "timestamp", _FDP.TYPE_MESSAGE), (2, "scenario", _FDP.TYPE_STRING)]:
        return None
    if fields[0].type_name != ".google.protobuf.Timestamp" or len(fields) < 3:
        return None
    signals = fields[2:]
    numbered = all(f.number == k + 3 for k, f in enumerate(signals))
    if not numbered or not all(f.proto3_optional and f.type in _TYPE_KINDS for f in signals):
        return None
    return tuple((f.name, _TYPE_KINDS[f.type]) for f in signals)


class Buffer:
    """Bytes with views for reading little-endian words at any byte offset.

    Parameters
    ----------
    data : bytes
        The bytes (e.g. a decompressed chunk); reads past the end give zeros.
    """

    def __init__(self, data: bytes) -> None:
        padded = data + bytes(16)
        self.size = len(data)
        self.u8 = np.frombuffer(padded, dtype=np.uint8)
        self.u16 = np.ndarray((len(padded) - 1,), dtype="<u2", buffer=padded, strides=(1,))
        self.u64 = np.ndarray((len(padded) - 7,), dtype="<u8", buffer=padded, strides=(1,))

    def clip(self, pos: np.ndarray) -> np.ndarray:
        """Non-negative positions kept inside the buffer (a bad one reads some byte)."""
        return np.minimum(pos, self.size)

    def byte(self, pos: np.ndarray) -> np.ndarray:
        """The byte at each position."""
        return self.u8.take(pos, mode="clip")

    def word(self, pos: np.ndarray) -> np.ndarray:
        """The 8 bytes from each position as a little-endian uint64."""
        return self.u64[self.clip(pos)]

    def short(self, pos: np.ndarray) -> np.ndarray:
        """The 2 bytes from each position as a little-endian uint16."""
        return self.u16[self.clip(pos)]


def _expect(buf: Buffer, pos: np.ndarray, key: bytes) -> np.ndarray:
    """Check that ``key`` starts at every ``pos``; return the positions after it."""
    for k, byte in enumerate(key):
        if (buf.byte(pos + k) != byte).any():
            raise _LayoutMismatchError
    return pos + len(key)


def _has(buf: Buffer, pos: np.ndarray, end: np.ndarray, byte: int) -> np.ndarray:
    """Rows whose next byte (before ``end``) is ``byte`` (an optional field's key)."""
    return (pos < end) & (buf.byte(pos) == byte)


_STOPS = np.uint64(0x8080808080808080)
_GROUPS = [np.uint64(0x7F << (8 * k)) for k in range(8)]


def _varints(
    buf: Buffer, pos: np.ndarray, present: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The varints (up to 8 bytes) starting at ``pos``: values (uint64) and byte lengths.

    Rows where ``present`` is False read as 0 (length 1).
    """
    word = buf.word(pos)
    if present is not None:
        word = np.where(present, word, np.uint64(0))
    stops = ~word & _STOPS
    if not stops.all():
        raise _LayoutMismatchError  # a varint of 9 or 10 bytes
    lowest = stops & (~stops + np.uint64(1))  # the first byte without continuation bit
    lengths = (np.frexp(lowest.astype(np.float64))[1].astype(np.int64)) // 8
    word = word & (lowest | (lowest - np.uint64(1)))
    values = np.zeros(pos.size, dtype=np.uint64)
    for k, group in enumerate(_GROUPS):
        values |= (word & group) >> np.uint64(k)
    return values, lengths


def _optional_varint(
    buf: Buffer, pos: np.ndarray, end: np.ndarray, byte: int
) -> tuple[np.ndarray, np.ndarray]:
    """An implicit-presence varint field: values (0 when absent) and positions after it."""
    present = _has(buf, pos, end, byte)
    values, lengths = _varints(buf, pos + 1, present)
    return values, np.where(present, pos + 1 + lengths, pos)


def _timestamps(buf: Buffer, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Field 1 (``google.protobuf.Timestamp``) as int64 ns, and the positions after it."""
    pos = _expect(buf, pos, tag(1, LENGTH_DELIMITED))
    size = buf.byte(pos).astype(np.int64)
    if (size >= 0x80).any():
        raise _LayoutMismatchError
    end = pos + 1 + size
    seconds, pos = _optional_varint(buf, pos + 1, end, tag(1, VARINT)[0])
    nanos, pos = _optional_varint(buf, pos, end, tag(2, VARINT)[0])
    if not np.array_equal(pos, end):
        raise _LayoutMismatchError
    return seconds.view(np.int64) * _NS + nanos.view(np.int64), end


def _same_as_previous(buf: Buffer, start: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Rows whose text ``buf[start:start + size]`` equals the previous row's."""
    same = np.zeros(start.size, dtype=bool)
    same[1:] = sizes[1:] == sizes[:-1]
    width = int(sizes.max(initial=0))
    for left in range(0, width, 8):
        words = buf.word(start + left)
        keep = np.minimum(np.maximum(sizes - left, 0), 8) * 8  # bits of this word in the text
        mask = np.where(keep >= 64, ~np.uint64(0), (np.uint64(1) << keep.astype(np.uint64)) - 1)
        words &= mask
        same[1:] &= words[1:] == words[:-1]
    return same


def _scenarios(
    buf: Buffer, pos: np.ndarray, end: np.ndarray
) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Field 2: the distinct scenarios, each row's code, and the positions after it."""
    present = _has(buf, pos, end, tag(2, LENGTH_DELIMITED)[0])
    sizes, size_bytes = _varints(buf, pos + 1, present)
    sizes = sizes.astype(np.int64)
    start = pos + np.where(present, 1 + size_bytes, 0)
    if (sizes < 0).any() or (start + sizes > end).any():
        raise _LayoutMismatchError
    firsts = np.flatnonzero(~_same_as_previous(buf, start, sizes))
    names: list[str] = []
    codes_of_runs = []
    for row in firsts.tolist():
        text = buf.u8[start[row] : start[row] + sizes[row]].tobytes()
        name = text.decode("utf-8")
        if name not in names:
            names.append(name)
        codes_of_runs.append(names.index(name))
    codes = np.repeat(np.array(codes_of_runs, dtype=np.int64), np.diff([*firsts, pos.size]))
    return names, codes, start + sizes


def _field(buf: Buffer, pos: np.ndarray, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """One signal value per row (after its key) and the positions after it."""
    if kind == "f":
        return buf.word(pos).view("<f8"), pos + 8
    values, lengths = _varints(buf, pos)
    if kind == "b":
        return values != 0, pos + lengths
    return (values if kind == "u" else values.view(np.int64)), pos + lengths


def decode_messages(
    buf: Buffer, start: np.ndarray, end: np.ndarray, fields: Sequence[tuple[str, str]]
) -> tuple[list[str], dict[str, np.ndarray]] | None:
    """Decode messages ``buf[start[i]:end[i]]`` of the fixed layout into columns.

    Parameters
    ----------
    buf : Buffer
        Bytes holding the messages.
    start, end : ndarray of int64, shape (N,)
        Where each message begins and ends.
    fields : sequence of (str, str)
        Signal fields and kinds (see :func:`layout_fields`).

    Returns
    -------
    (list of str, dict of str to ndarray) or None
        The distinct scenarios, and the columns ``timestamp`` (int64 ns),
        ``scenario`` (int64 codes into that list) and one per field; None when
        a message does not follow the layout.
    """
    try:
        timestamp, pos = _timestamps(buf, start)
        names, codes, pos = _scenarios(buf, pos, end)
        columns = {"timestamp": timestamp, "scenario": codes}
        for number, (name, kind) in enumerate(fields, start=3):
            pos = _expect(buf, pos, tag(number, WIRE_TYPES[kind]))
            columns[name], pos = _field(buf, pos, kind)
    except _LayoutMismatchError:
        return None
    if not np.array_equal(pos, end):
        return None
    return names, columns
