"""The logging benchmark script runs end to end on a small sample (all readers exact).

It takes about 15 s, so it is marked ``slow`` (``pytest -m slow`` runs it).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_bench_logging_small(tmp_path: Path) -> None:
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "experiments" / "bench_logging.py"),
            "--samples",
            "4000",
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
    assert len(results["read"]) == 4
    assert all(row["exact"] for row in results["read"].values())
    assert "| reader |" in done.stdout
