"""Column-wise protobuf encoding: byte-identical to ``SerializeToString()``."""

from __future__ import annotations

import numpy as np
import pytest

from toolbox.recording import wire
from toolbox.recording.schema import SchemaBuilder

#: Values at the varint length boundaries (2**(7k) - 1 and 2**(7k)).
BOUNDARIES = sorted({v for k in range(1, 10) for v in (2 ** (7 * k) - 1, 2 ** (7 * k))})
FLOATS = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324, -1.7976931348623157e308, 1 / 3])
FIELDS = (("a", "f"), ("b", "f"), ("c", "i"), ("d", "u"), ("e", "b"))


def _split(pieces: list[wire.Piece]) -> list[bytes]:
    """The messages laid out by :func:`wire.join_rows`, one by one."""
    flat = wire.join_rows(pieces)
    lengths = wire.total_lengths(pieces)
    assert flat.size == lengths.sum()
    return [part.tobytes() for part in np.split(flat, np.cumsum(lengths)[:-1])]


def _columns(rng: np.random.Generator, n: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Random times (negative, zero, huge) and field values with the edge cases first."""
    t_ns = rng.integers(-(2**62), 2**62, size=n)
    special = [0, 1, -1, 10**9, -(10**9), 10**9 - 1, 2**63 - 1, -(2**63), *BOUNDARIES[:12]]
    t_ns[: len(special)] = special
    ints = rng.integers(-(2**63), 2**63 - 1, size=n, endpoint=True)
    ints[:6] = [0, -1, 1, 2**63 - 1, -(2**63), 127]
    uints = rng.integers(0, 2**64 - 1, size=n, dtype=np.uint64, endpoint=True)
    uints[: len(BOUNDARIES)] = BOUNDARIES
    floats = rng.normal(size=n) * 10.0 ** rng.integers(-300, 300, size=n)
    floats[: FLOATS.size] = FLOATS
    columns = {"a": floats, "b": floats[::-1].copy(), "c": ints, "d": uints, "e": floats > 0}
    return t_ns, columns


@pytest.mark.parametrize("scenario", ["setpoint1", "s", "x" * 64])
def test_columns_encode_like_the_protobuf_library(scenario: str) -> None:
    schema = SchemaBuilder().build("/test/topic", FIELDS)
    t_ns, columns = _columns(np.random.default_rng(3), 3000)
    pieces = wire.message_pieces(schema.fields, scenario, t_ns, columns)
    assert pieces is not None
    assert _split(pieces) == schema.encode(scenario, t_ns, columns)


def test_many_fields_get_two_byte_tags() -> None:
    fields = tuple((f"f{k}", "f") for k in range(20))  # field numbers 3 to 22
    schema = SchemaBuilder().build("/wide", fields)
    rng = np.random.default_rng(0)
    columns = {name: rng.normal(size=50) for name, _ in fields}
    t_ns = np.arange(50) * 10_000_000
    pieces = wire.message_pieces(schema.fields, "wide", t_ns, columns)
    assert pieces is not None
    assert _split(pieces) == schema.encode("wide", t_ns, columns)


def test_string_fields_fall_back_to_the_protobuf_library() -> None:
    schema = SchemaBuilder().build("/notes", (("x", "f"), ("note", "U")))
    columns = {"x": np.array([0.5, -0.0]), "note": np.array(["", "é"])}
    t_ns = np.array([0, 1])
    assert wire.message_pieces(schema.fields, "s", t_ns, columns) is None
    pieces = schema.encode_pieces("s", t_ns, columns)
    assert _split(pieces) == schema.encode("s", t_ns, columns)


def test_varints_match_the_reference_encoding() -> None:
    values = np.array([0, *BOUNDARIES, 2**64 - 1], dtype=np.uint64)
    assert _split([wire.varints(values)]) == [wire.varint(int(v)) for v in values]
