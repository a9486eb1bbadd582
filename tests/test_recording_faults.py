"""Faults: kill -9, truncation, SIGINT/SIGTERM, corrupt and non-MCAP files."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from toolbox.bench.synthetic import record_synthetic_run
from toolbox.recording import (
    DamagedRunWarning,
    LogReadWarning,
    RunRecorder,
    TruncatedRunWarning,
    load_run,
    load_runs,
    load_topic,
    runs_table,
)

#: A child that records /controller/state in batches of 50 samples, says where
#: its run is after batch ``STOP``, then waits (or keeps writing) to be signalled.
CHILD = """
import sys, time
import numpy as np
from toolbox.recording import RunRecorder, RunInterrupted
logs, stop, keep_writing = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
t = np.arange(0.0, 1000.0, 0.01)
try:
    with RunRecorder.create(logs, "simulation", {"case": "child"}, seed=5,
                            chunk_size=4096, flush_interval=3600.0) as rec:
        for k in range(0, t.size, 50):
            part = t[k:k + 50]
            rec.write_signals("/controller/state", "setpoint1", part, {"e": part, "x": -part})
            if k // 50 == stop:
                print(rec.run_dir, flush=True)
                while not keep_writing:
                    time.sleep(0.05)
            if k // 50 > stop:
                time.sleep(0.01)
except RunInterrupted:
    sys.exit(130)
"""


def _start_child(logs: Path, stop: int, keep_writing: bool) -> tuple[subprocess.Popen[str], Path]:
    """Start :data:`CHILD` and wait until it has written ``stop + 1`` batches."""
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(logs), str(stop), "1" if keep_writing else "0"],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    return proc, Path(proc.stdout.readline().strip())


def test_kill_9_leaves_a_readable_incomplete_run(tmp_path: Path) -> None:
    proc, run_dir = _start_child(tmp_path, stop=20, keep_writing=False)
    proc.kill()
    proc.wait(timeout=30)
    table = runs_table(tmp_path)
    assert table["status"].tolist() == ["incomplete"] and not table["complete"].iloc[0]
    with pytest.warns(TruncatedRunWarning, match="truncated"):
        frame = load_topic(run_dir, "/controller/state")
    written = np.arange(0.0, 1000.0, 0.01)[: 21 * 50]
    n = len(frame)
    assert 0 < n <= written.size and n >= written.size - 80  # at most the last chunk is lost
    assert frame["e"].to_numpy().tobytes() == written[:n].tobytes()
    assert frame["timestamp"].tolist() == np.rint(written[:n] * 1e9).astype(np.int64).tolist()
    summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    assert summary["status"] == "running"  # never finished


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_signal_finishes_files_and_marks_interrupted(tmp_path: Path, signum: int) -> None:
    proc, run_dir = _start_child(tmp_path, stop=3, keep_writing=True)
    proc.send_signal(signum)
    assert proc.wait(timeout=60) == 130
    summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    name = signal.Signals(signum).name
    assert (summary["status"], summary["reason"]) == ("interrupted", f"interrupted by {name}")
    table = runs_table(tmp_path)
    assert table["status"].tolist() == ["interrupted"]
    frame = load_topic(run_dir, "/controller/state")  # complete file: no warning
    assert len(frame) >= 200 and len(frame) % 50 == 0  # whole batches only
    assert summary["topics"]["/controller/state"] == len(frame)
    reader = RrdReader(run_dir / "run.rrd")
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1


def test_truncated_copy_reads_up_to_last_chunk(tmp_path: Path) -> None:
    rec = record_synthetic_run(tmp_path / "src", ["setpoint1"], duration=20.0, chunk_size=8192)
    full = load_run(rec.run_dir)
    cut = tmp_path / "logs" / "cut"
    cut.mkdir(parents=True)
    data = rec.mcap_path.read_bytes()
    (cut / "run.mcap").write_bytes(data[: len(data) // 2])
    with pytest.warns(TruncatedRunWarning):
        part = load_run(cut)
    assert 0 < sum(map(len, part.values())) < sum(map(len, full.values()))
    for topic, frame in part.items():
        whole = full[topic].iloc[: len(frame)].reset_index(drop=True)
        assert frame.drop(columns="run_id").equals(whole.drop(columns="run_id"))
    assert runs_table(tmp_path / "logs")["status"].tolist() == ["incomplete"]


@pytest.fixture
def logs_with_bad_files(tmp_path: Path) -> Path:
    """Two good runs, a non-MCAP file, a damaged chunk and garbage after the magic."""
    good = [
        record_synthetic_run(tmp_path, ["setpoint1"], duration=10.0, chunk_size=8192, seed=s)
        for s in (1, 2)
    ]
    data = good[0].mcap_path.read_bytes()
    middle = len(data) // 3
    blobs = {
        "not-mcap": b"time,psi\n0,0\n",
        "damaged": data[:middle] + bytes(4000) + data[middle + 4000 :],
        "garbage": data[:8] + b"garbage" * 50,
    }
    for name, blob in blobs.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "run.mcap").write_bytes(blob)
    return tmp_path


def test_bad_files_are_named_and_other_runs_still_load(logs_with_bad_files: Path) -> None:
    logs = logs_with_bad_files
    with pytest.warns(LogReadWarning) as caught:
        frames = load_runs(logs, topics=["/auv/state"])
    messages = " ".join(str(w.message) for w in caught)
    for name in ("not-mcap", "damaged", "garbage"):
        assert str(logs / name / "run.mcap") in messages
    assert "not an MCAP file" in messages and "corrupt MCAP file" in messages
    assert "damaged MCAP file" in messages and "skipped" in messages
    assert frames["/auv/state"]["run_id"].nunique() == 2  # "damaged" is a copy of run 1
    with pytest.warns(DamagedRunWarning, match=r"damaged/run\.mcap: damaged MCAP file; chunk"):
        part = load_run(logs / "damaged")
    original = load_run(logs / part["/auv/state"]["run_id"].iloc[0])  # "damaged" copies it
    assert 0 < sum(map(len, part.values())) < sum(map(len, original.values()))
    with pytest.warns(LogReadWarning):
        table = runs_table(logs).set_index("path")
    assert table.loc[str(logs / "not-mcap"), "status"] == "unreadable"
    assert table.loc[str(logs / "garbage"), "status"] == "unreadable"
    assert "not an MCAP file" in table.loc[str(logs / "not-mcap"), "error"]
    assert table.loc[str(logs / "damaged"), "status"] == "damaged"
    assert "skipped" in table.loc[str(logs / "damaged"), "error"]
    assert (table["status"] == "complete").sum() == 2


def test_exception_marks_failed_and_propagates(tmp_path: Path) -> None:
    with pytest.raises(ZeroDivisionError), RunRecorder.create(tmp_path, "tuning", {}) as rec:
        rec.write_signals(
            "/optimizer/iteration", "tuning", [0.0, 1.0], {"iteration": [0, 1], "best": [2.0, 1.0]}
        )
        _ = 1 / 0
    summary = json.loads(rec.summary_path.read_text(encoding="utf-8"))
    assert summary["status"] == "failed"
    assert summary["reason"] == "ZeroDivisionError: division by zero"
    assert runs_table(tmp_path)["status"].tolist() == ["failed"]
    assert load_topic(rec.run_dir, "/optimizer/iteration")["best"].tolist() == [2.0, 1.0]


SHORT_RUN = """
[simulation]
scenarios = ["short"]
[[simulation.custom]]
name = "short"
duration = 3.0
command_deg = 20.0
"""


def test_cli_run_stopped_by_sigterm_exits_143_and_is_interrupted(tmp_path: Path) -> None:
    config = tmp_path / "short.toml"
    config.write_text(SHORT_RUN)
    logs = tmp_path / "logs"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "toolbox",
            "tune",
            "--config",
            str(config),
            "--budget",
            "1000000",
            "--backend",
            "numpy",
            "--json",
            "--logs",
            str(logs),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while not list(logs.glob("*/run.mcap")) and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(3.0)  # a few batches
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM
    assert out == ""
    assert err.strip().splitlines()[-1] == "error: interrupted by SIGTERM"
    assert runs_table(logs)["status"].tolist() == ["interrupted"]
    assert len(load_topic(logs, "/optimizer/evaluations")) > 0
