"""Damaged files: a bad chunk, a bad summary section, a bad or cut ``run.rrd``."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from toolbox.bench.synthetic import record_synthetic_run
from toolbox.cli import main
from toolbox.recording import DamagedRunWarning, load_run, runs_table
from toolbox.recording.mcap_columns import _message_index, read_summary


@pytest.fixture(scope="module")
def intact(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, pd.DataFrame]]:
    """A finished run of several chunks, and its frames."""
    logs = tmp_path_factory.mktemp("intact")
    rec = record_synthetic_run(logs, ["setpoint1"], duration=30.0, chunk_size=32768)
    return rec.run_dir, load_run(rec.run_dir)


def _copy(run_dir: Path, dest: Path, edit: dict[str, tuple[int, int]]) -> Path:
    """Copy a run folder, flipping ``count`` bytes from ``offset`` of each named file."""
    out = dest / run_dir.name
    out.mkdir(parents=True)
    for path in run_dir.iterdir():
        data = bytearray(path.read_bytes())
        if path.name in edit:
            offset, count = edit[path.name]
            data[offset : offset + count] = bytes(b ^ 0xFF for b in data[offset : offset + count])
        (out / path.name).write_bytes(bytes(data))
    return out


def test_a_damaged_chunk_skips_only_its_messages(intact: tuple, tmp_path: Path) -> None:
    run_dir, full = intact
    mcap = run_dir / "run.mcap"
    chunks = read_summary(mcap).chunk_indexes
    assert len(chunks) >= 5
    k = len(chunks) // 2
    bad = chunks[k]
    damaged = _copy(run_dir, tmp_path, {"run.mcap": (bad.chunk_start_offset + 200, 256)})
    with pytest.warns(DamagedRunWarning, match=f"chunk {k + 1} of {len(chunks)} .* skipped"):
        part = load_run(damaged)
    data = memoryview(mcap.read_bytes())
    channels = read_summary(mcap).channels
    lost = {
        channels[cid].topic: _message_index(data, at, cid)[:, 0]
        for cid, at in bad.message_index_offsets.items()
    }
    assert sum(map(len, lost.values())) > 0
    for topic, frame in full.items():
        gone = frame["timestamp"].isin(lost.get(topic, np.array([], dtype=np.uint64)))
        expected = frame[~gone].reset_index(drop=True)
        pd.testing.assert_frame_equal(part.get(topic, expected.iloc[:0]), expected)
    row = runs_table(tmp_path).iloc[0]
    assert row["status"] == "damaged" and not row["complete"]
    assert f"chunk {k + 1} of {len(chunks)}" in row["error"] and "(run complete)" in row["error"]


def test_a_damaged_summary_is_read_by_a_linear_scan(intact: tuple, tmp_path: Path) -> None:
    run_dir, full = intact
    data = (run_dir / "run.mcap").read_bytes()
    footer = len(data) - 8 - 29  # opcode, length, summary start, offsets start, CRC; magic
    (summary_start,) = struct.unpack_from("<Q", data, footer + 9)
    damaged = _copy(run_dir, tmp_path, {"run.mcap": (summary_start + 40, 64)})
    with pytest.warns(DamagedRunWarning, match="summary section damaged"):
        part = load_run(damaged)
    assert part.keys() == full.keys()
    for topic, frame in full.items():
        pd.testing.assert_frame_equal(part[topic], frame)
    row = runs_table(tmp_path).iloc[0]
    assert row["status"] == "damaged" and "linear scan" in row["error"]
    assert row["scenarios"] == "setpoint1" and row["run_id"] == run_dir.name


@pytest.mark.parametrize("cut", [False, True])
def test_a_damaged_or_cut_rrd_shows_in_runs_and_replay(
    intact: tuple, tmp_path: Path, cut: bool, capsys: pytest.CaptureFixture[str]
) -> None:
    run_dir, _ = intact
    size = (run_dir / "run.rrd").stat().st_size
    damaged = _copy(run_dir, tmp_path, {} if cut else {"run.rrd": (size // 2, 256)})
    if cut:
        (damaged / "run.rrd").write_bytes((run_dir / "run.rrd").read_bytes()[: size // 2])
    row = runs_table(tmp_path).iloc[0]
    assert row["status"] == "damaged" and "run.rrd is damaged" in row["error"]
    assert main(["replay", str(damaged), "--print"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot replay: run.rrd is damaged" in err
    assert main(["replay", str(run_dir), "--print"]) == 0  # the intact original
