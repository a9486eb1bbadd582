"""The logging benchmark (script and ``sosmc bench --logging``) runs on a small sample."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from toolbox.cli import main

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_bench_logging_script_small(tmp_path: Path) -> None:
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "experiments" / "bench_logging.py"),
            "--samples",
            "4000",
            "--repeats",
            "1",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    results = json.loads((tmp_path / "bench_logging.json").read_text(encoding="utf-8"))
    assert results["samples"] == 4000
    assert results["exact"] and all(results["exact"].values())
    assert "| reader |" in done.stdout


def test_sosmc_bench_logging_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--logging", "--samples", "2000", "--repeats", "2", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["samples"] == 2000 and rep["fields"] == 8
    for key in ("log_write_s", "log_write_mcap_s", "log_write_rrd_s", "log_read_s"):
        assert rep[key] > 0, key
    assert rep["log_read_rerun_s"] > 0
    assert rep["exact"]["load_topic"] and rep["exact"]["rerun"]
    assert rep["mcap_bytes"] > 2000 * 8 * 8 / 4 and rep["rrd_bytes"] > 0


def test_sosmc_bench_logging_rejects_tiny_samples(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--logging", "--samples", "1"]) != 0
    assert "--samples" in capsys.readouterr().err


@pytest.mark.slow
def test_bench_mcap_read_script_small() -> None:
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "experiments" / "bench_mcap_read.py"),
            "--samples",
            "4000",
            "--repeats",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    rows = {line.split(" | ")[0]: line for line in done.stdout.splitlines() if line.startswith("|")}
    assert {"| chunks", "| scan", "| read", "| window"} <= set(rows)
    assert rows["| read"].endswith("| 4000, 4000 |")
    assert "exact: True" in done.stdout
