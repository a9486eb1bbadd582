"""The hand-written MCAP reading paths against the ``mcap`` package's reader, the oracle.

On recorded runs of several chunks (zstd, the toolbox's writer) and on a file
of uncompressed chunks written by ``mcap.writer.Writer``: the chunk reader
returns the records the library decompresses, the linear scan finds the
library's summary, and the column reader returns exactly the messages and
values that ``mcap.reader.make_reader`` (+ ``mcap_protobuf``) returns.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader, get_chunk_data_stream
from mcap.writer import CompressionType, Writer
from mcap_protobuf.decoder import DecoderFactory

from toolbox.bench.synthetic import record_synthetic_run
from toolbox.recording import mcap_columns
from toolbox.recording.mcap_chunk_read import check_crc, chunk_head, chunk_records
from toolbox.recording.mcap_scan import scan
from toolbox.recording.schema import SchemaBuilder
from toolbox.recording.wire_decode import layout_fields


def _plain_file(path: Path) -> Path:
    """A file of uncompressed chunks with message indexes, by the ``mcap`` writer.

    Its integers are below 2**56 (varints of at most 8 bytes), so the messages
    follow the fixed layout the column decoder reads.
    """
    schema = SchemaBuilder().build("/auv/state", (("psi", "f"), ("k", "i")))
    t_ns = np.arange(500) * 10_000_000
    columns = {"psi": np.linspace(0.5, 1.5, 500), "k": 3 * np.arange(500)}
    with path.open("wb") as fh:
        writer = Writer(fh, chunk_size=2048, compression=CompressionType.NONE)
        writer.start()
        schema_id = writer.register_schema(schema.full_name, "protobuf", schema.schema_data)
        channel = writer.register_channel("/auv/state", "protobuf", schema_id)
        for stamp, data in zip(t_ns.tolist(), schema.encode("s", t_ns, columns), strict=True):
            writer.add_message(channel, stamp, data, stamp)
        writer.finish()
    return path


@pytest.fixture(scope="module", params=["recorded", "plain"])
def mcap_file(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A recorded run (zstd chunks) or a library-written file (uncompressed chunks)."""
    folder = tmp_path_factory.mktemp(request.param)
    if request.param == "plain":
        return _plain_file(folder / "plain.mcap")
    scenarios = ["setpoint1", "setpoint2"]
    return record_synthetic_run(folder, scenarios, duration=12.0, chunk_size=16384).mcap_path


def _library_chunks(path: Path) -> list[tuple[int, Chunk]]:
    """``(offset, chunk record)`` of every chunk, read by the library's stream reader."""
    out = []
    with path.open("rb") as fh:
        reader = StreamReader(fh, emit_chunks=True)
        offset = fh.tell()
        for record in reader.records:
            if isinstance(record, Chunk):
                out.append((offset, record))
            offset = fh.tell()
    return out


def test_chunk_reader_returns_the_librarys_records(mcap_file: Path) -> None:
    data = memoryview(mcap_file.read_bytes())
    chunks = _library_chunks(mcap_file)
    assert len(chunks) > 3
    for offset, chunk in chunks:
        head = chunk_head(data, offset)
        stream, size = get_chunk_data_stream(chunk, validate_crc=True)
        raw = chunk_records(data, head)
        check_crc(raw, head.crc)
        assert raw == stream.read(size)
        assert (head.start_ns, head.end_ns, head.size, head.crc, head.compression) == (
            chunk.message_start_time,
            chunk.message_end_time,
            chunk.uncompressed_size,
            chunk.uncompressed_crc,
            chunk.compression,
        )


def test_linear_scan_finds_the_librarys_summary(mcap_file: Path) -> None:
    found = scan(memoryview(mcap_file.read_bytes()))
    with mcap_file.open("rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        metadata = [(m.name, dict(m.metadata)) for m in reader.iter_metadata()]
    assert summary is not None and found.stopped_at is None
    assert found.summary.chunk_indexes == summary.chunk_indexes
    assert found.summary.channels == summary.channels
    assert found.summary.schemas == summary.schemas
    assert found.metadata == metadata


def test_column_reader_returns_the_librarys_messages(mcap_file: Path) -> None:
    data = memoryview(mcap_file.read_bytes())
    summary = mcap_columns.read_summary(mcap_file)
    ours: dict[str, list[tuple[int, bytes]]] = {}
    for index in summary.chunk_indexes:
        chunk = mcap_columns._chunk_bytes(data, index, set())
        raw = bytes(chunk.u8[: chunk.size])
        for channel_id, at in index.message_index_offsets.items():
            pairs = mcap_columns._message_index(data, at, channel_id)
            begin, end = mcap_columns._messages(chunk, pairs, channel_id)
            messages = ours.setdefault(summary.channels[channel_id].topic, [])
            for log_time, b, e in zip(pairs[:, 0].tolist(), begin, end, strict=True):
                messages.append((log_time, raw[b:e]))
    library: dict[str, list[tuple[int, bytes]]] = {}
    with mcap_file.open("rb") as fh:
        for _schema, channel, message in make_reader(fh).iter_messages(log_time_order=False):
            library.setdefault(channel.topic, []).append((message.log_time, message.data))
    assert ours == library and sum(map(len, ours.values())) >= 500


def test_column_reader_returns_the_librarys_values(mcap_file: Path) -> None:
    frames, rest = mcap_columns.read_columns(mcap_file, None, (None, None), set())
    assert rest == [] and frames
    with mcap_file.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        decoded = list(reader.iter_decoded_messages(log_time_order=False))
    for topic, frame in frames.items():
        rows = [d for d in decoded if d.channel.topic == topic]
        fields = layout_fields(rows[0].schema.name, rows[0].schema.data) or ()
        assert len(frame) == len(rows) > 0
        stamps = [d.decoded_message.timestamp.ToNanoseconds() for d in rows]
        assert frame["timestamp"].tolist() == stamps == [d.message.log_time for d in rows]
        assert frame["scenario"].tolist() == [d.decoded_message.scenario for d in rows]
        for name, _kind in fields:
            expected = pd.Series([getattr(d.decoded_message, name) for d in rows])
            values = frame[name].to_numpy()
            assert values.tobytes() == expected.to_numpy(dtype=values.dtype).tobytes(), name
