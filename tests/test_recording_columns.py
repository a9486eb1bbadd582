"""The column-wise MCAP reader: exact, same as rerun-sdk's reader, CRC checked once."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from mcap.writer import IndexType, Writer

from toolbox.bench.synthetic import record_synthetic_run
from toolbox.recording import load_topic, mcap_columns, mcap_read
from toolbox.recording.schema import SchemaBuilder
from toolbox.recording.wire import join_rows, message_pieces, total_lengths
from toolbox.recording.wire_decode import Buffer, decode_messages, layout_fields

FIELDS = (("a", "f"), ("k", "i"), ("n", "u"), ("ok", "b"))


def _encoded(t_ns: np.ndarray, columns: dict, scenario: str = "setpoint1") -> tuple:
    """A buffer of messages encoded column-wise, with each message's start and end."""
    pieces = message_pieces(FIELDS, scenario, t_ns, columns)
    assert pieces is not None
    ends = np.cumsum(total_lengths(pieces))
    return Buffer(join_rows(pieces).tobytes()), ends - total_lengths(pieces), ends


def _columns(n: int) -> tuple[np.ndarray, dict]:
    rng = np.random.default_rng(5)
    values = rng.normal(size=n)
    values[:6] = [0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324]
    t_ns = np.sort(rng.integers(0, 2**55, size=n))
    t_ns[:3] = [0, 1, 10**9]
    columns = {
        "a": values,
        "k": rng.integers(0, 2**55, size=n),
        "n": rng.integers(0, 2**56, size=n, dtype=np.uint64),
        "ok": values > 0,
    }
    return t_ns, columns


def test_decoding_inverts_encoding_bit_for_bit() -> None:
    t_ns, columns = _columns(5000)
    buf, start, end = _encoded(t_ns, columns)
    decoded = decode_messages(buf, start, end, FIELDS)
    assert decoded is not None
    names, out = decoded
    assert names == ["setpoint1"] and not out["scenario"].any()
    assert out["timestamp"].tolist() == t_ns.tolist()
    assert out["a"].tobytes() == columns["a"].tobytes()
    for name in ("k", "n", "ok"):
        assert out[name].dtype == columns[name].dtype
        assert np.array_equal(out[name], columns[name])


def test_messages_off_the_layout_are_left_to_the_general_decoder() -> None:
    t_ns, columns = _columns(10)
    columns["k"] = columns["k"].copy()
    columns["k"][3] = -1  # a 10-byte varint
    assert decode_messages(*_encoded(t_ns, columns), FIELDS) is None
    schema = SchemaBuilder().build("/t", FIELDS)
    message = schema.message_class(a=1.0, k=2, n=3)  # "ok" not set
    data = message.SerializeToString()
    buf = Buffer(data)
    assert decode_messages(buf, np.array([0]), np.array([len(data)]), FIELDS) is None
    assert layout_fields(schema.full_name, schema.schema_data) == FIELDS
    notes = SchemaBuilder().build("/n", (("x", "f"), ("note", "U")))
    assert layout_fields(notes.full_name, notes.schema_data) is None


def test_scenarios_are_told_apart_across_rows() -> None:
    t_ns, columns = _columns(6)
    parts = [_encoded(t_ns, columns, name) for name in ("b", "a-long-scenario-name", "b")]
    data = b"".join(p[0].u8[: p[0].size].tobytes() for p in parts)
    sizes = np.cumsum([0, *(p[0].size for p in parts)])
    start = np.concatenate([p[1] + s for p, s in zip(parts, sizes, strict=False)])
    end = np.concatenate([p[2] + s for p, s in zip(parts, sizes, strict=False)])
    decoded = decode_messages(Buffer(data), start, end, FIELDS)
    assert decoded is not None
    names, out = decoded
    assert [names[c] for c in out["scenario"]] == ["b"] * 6 + ["a-long-scenario-name"] * 6 + [
        "b"
    ] * 6


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    logs = tmp_path_factory.mktemp("logs")
    return record_synthetic_run(logs, ["setpoint1", "setpoint2"], chunk_size=8192).run_dir


@pytest.mark.parametrize("window", [(None, None), (1_500_000_000, 3_000_000_000)])
def test_column_reader_matches_rerun_reader(run_dir: Path, window: tuple) -> None:
    path = run_dir / "run.mcap"
    ours = mcap_read.read_topics(path, None, *window)
    general = mcap_read._read_general(path, None, *window)
    assert sorted(ours) == sorted(general) and len(ours) == 5
    for topic, frame in ours.items():
        other = general[topic]
        order = ["scenario", "timestamp"]
        a = frame.sort_values(order, kind="stable").reset_index(drop=True)
        b = other.sort_values(order, kind="stable").reset_index(drop=True)
        pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_chunk_crcs_are_checked_once_per_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    rec = record_synthetic_run(tmp_path, ["setpoint1"], chunk_size=8192)
    calls: list[int] = []
    check = mcap_columns.check_crc
    monkeypatch.setattr(mcap_columns, "check_crc", lambda d, c: (calls.append(c), check(d, c)))
    chunks = len(mcap_columns.read_summary(rec.mcap_path).chunk_indexes)
    first = load_topic(rec.run_dir, "/auv/state")
    assert len(calls) == chunks > 1  # every chunk, also those without /auv/state
    second = load_topic(rec.run_dir, "/controller/state")
    third = load_topic(rec.run_dir, "/auv/state")
    assert len(calls) == chunks
    assert first.equals(third) and len(second) == len(first)


def test_truncated_files_are_verified_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    rec = record_synthetic_run(tmp_path / "src", ["setpoint1"], chunk_size=8192)
    cut = tmp_path / "cut.mcap"
    data = rec.mcap_path.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    calls: list[object] = []
    stream = mcap_read.get_chunk_data_stream
    monkeypatch.setattr(
        mcap_read, "get_chunk_data_stream", lambda r, **k: (calls.append(r), stream(r, **k))[1]
    )
    with pytest.warns(mcap_read.TruncatedRunWarning):
        load_topic(cut, "/auv/state")
    once = len(calls)
    with pytest.warns(mcap_read.TruncatedRunWarning):
        load_topic(cut, "/controller/state")
    assert once > 1 and len(calls) == once


def test_files_without_message_indexes_use_the_general_decoder(tmp_path: Path) -> None:
    schema = SchemaBuilder().build("/auv/state", (("psi", "f"),))
    t_ns = np.arange(300) * 10_000_000
    psi = np.linspace(-1.0, 1.0, 300)
    path = tmp_path / "plain.mcap"
    with path.open("wb") as fh:
        writer = Writer(fh, chunk_size=1024, index_types=IndexType.CHUNK)
        writer.start()
        schema_id = writer.register_schema(schema.full_name, "protobuf", schema.schema_data)
        channel = writer.register_channel("/auv/state", "protobuf", schema_id)
        for stamp, data in zip(t_ns.tolist(), schema.encode("s", t_ns, {"psi": psi}), strict=True):
            writer.add_message(channel, stamp, data, stamp)
        writer.finish()
    assert mcap_columns.read_columns(path, None, (None, None), set()) == ({}, ["/auv/state"])
    frame = mcap_read.read_topics(path)["/auv/state"]
    assert frame["psi"].to_numpy().tobytes() == psi.tobytes()
    assert frame["timestamp"].tolist() == t_ns.tolist()
