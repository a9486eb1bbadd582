"""The column-wise MCAP writer makes the same file as the ``mcap`` package's Writer."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, Writer

from toolbox import APP_ID, __version__
from toolbox.recording.mcap_chunks import split_points
from toolbox.recording.mcap_writer import McapRunWriter
from toolbox.recording.schema import SchemaBuilder, TopicSchema

LIBRARY = f"{APP_ID}/{__version__} {LIBRARY_IDENTIFIER}"


def _batches(rng: np.random.Generator) -> list[tuple[TopicSchema, str, np.ndarray, dict]]:
    """Batches of two topics (one with a string field), interleaved, of varied sizes."""
    builder = SchemaBuilder()
    state = builder.build("/auv/state", (("psi", "f"), ("r", "f"), ("k", "i")))
    notes = builder.build("/notes", (("x", "f"), ("note", "U")))
    out = []
    for k, n in enumerate([1, 700, 3, 2500, 64]):
        t_ns = np.sort(rng.integers(0, 10**12, size=n))
        cols = {"psi": rng.normal(size=n), "r": -rng.normal(size=n), "k": rng.integers(-9, 9, n)}
        out.append((state, f"setpoint{k % 2}", t_ns, cols))
        if k % 2:
            note = np.array([f"n{i}" for i in range(n)])
            out.append((notes, "tuning", t_ns[::-1].copy(), {"x": t_ns / 1e9, "note": note}))
    return out


def _write_ours(path: Path, batches: list, chunk_size: int) -> None:
    writer = McapRunWriter(path, chunk_size=chunk_size, flush_interval=1e9, compression_level=3)
    writer.add_metadata("run", {"run_id": "x"})
    writer.add_attachment("config.json", "application/json", b"{}", 5)
    seen: set[str] = set()
    for schema, scenario, t_ns, cols in batches:
        if schema.topic not in seen:
            writer.register(schema, {"psi": "rad"} if schema.topic == "/auv/state" else {})
            seen.add(schema.topic)
        writer.write(schema.topic, t_ns, schema.encode_pieces(scenario, t_ns, cols))
        writer.add_metadata("scenario", {"name": scenario})
    writer.finish()


def _write_reference(path: Path, batches: list, chunk_size: int) -> None:
    with path.open("wb") as fh:
        writer = Writer(fh, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        writer.start(profile="", library=LIBRARY)
        writer.add_metadata("run", {"run_id": "x"})
        writer.add_attachment(5, 5, "config.json", "application/json", b"{}")
        channels: dict[str, int] = {}
        sequences: dict[int, int] = {}
        for schema, scenario, t_ns, cols in batches:
            if schema.topic not in channels:
                schema_id = writer.register_schema(
                    schema.full_name, SchemaEncoding.Protobuf, schema.schema_data
                )
                units = {"unit.psi": "rad"} if schema.topic == "/auv/state" else {}
                channels[schema.topic] = writer.register_channel(
                    schema.topic, MessageEncoding.Protobuf, schema_id, units
                )
            channel = channels[schema.topic]
            for stamp, data in zip(t_ns.tolist(), schema.encode(scenario, t_ns, cols), strict=True):
                writer.add_message(channel, stamp, data, stamp, sequences.get(channel, 0))
                sequences[channel] = sequences.get(channel, 0) + 1
            writer.add_metadata("scenario", {"name": scenario})
        writer.finish()


@pytest.mark.parametrize("chunk_size", [200, 4096, 30_000, 1 << 20])
def test_file_is_byte_identical_to_the_mcap_writer(tmp_path: Path, chunk_size: int) -> None:
    batches = _batches(np.random.default_rng(chunk_size))
    _write_ours(tmp_path / "ours.mcap", batches, chunk_size)
    _write_reference(tmp_path / "reference.mcap", batches, chunk_size)
    ours = (tmp_path / "ours.mcap").read_bytes()
    assert ours == (tmp_path / "reference.mcap").read_bytes()


def test_chunks_close_after_the_message_that_overflows() -> None:
    sizes = np.array([10, 10, 10, 10, 10])
    assert split_points(sizes, 0, 25) == [(slice(0, 3), True), (slice(3, 5), False)]
    assert split_points(sizes, 30, 25) == [
        (slice(0, 1), True),
        (slice(1, 4), True),
        (slice(4, 5), False),
    ]
    assert split_points(sizes, 0, 1000) == [(slice(0, 5), False)]
