"""A run's ``running`` status comes from the writer's lock, never from a pid alone."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np

from toolbox.recording import RunRecorder, runs_table


def test_open_run_is_running_and_a_reused_pid_is_not(tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    t = np.arange(0.0, 5.0, 0.01)
    with RunRecorder.create(logs, "simulation", {"case": "lock"}, chunk_size=4096) as rec:
        rec.write_signals("/controller/state", "setpoint1", t, {"e": t})
        assert runs_table(logs)["status"].tolist() == ["running"]
        # A copy of the unfinished run: its summary names a live pid (this process,
        # as if the killed writer's pid had been reused), but nobody writes the copy.
        copy = tmp_path / "copy" / rec.run_dir.name
        shutil.copytree(rec.run_dir, copy)
        summary = json.loads((copy / "summary.json").read_text(encoding="utf-8"))
        assert (summary["status"], summary["pid"]) == ("running", os.getpid())
        assert runs_table(tmp_path / "copy")["status"].tolist() == ["incomplete"]
    assert runs_table(logs)["status"].tolist() == ["complete"]
