"""The Rerun side of a run written by a forked child: the recording's process never
loads rerun-sdk, and the file is whole even when that process is killed.

Each case runs in a fresh interpreter: this test process has loaded rerun-sdk to
read the files back, and a process that has loaded it records in-process (a fork
must not copy its threads' state).
"""

from __future__ import annotations

import subprocess
import sys
import time
import warnings
from pathlib import Path

from rerun.chunk import RrdReader

from toolbox import APP_ID

RECORD = """
import sys
from toolbox.recording.rerun_process import NATIVE_MODULE
from toolbox.bench.synthetic import record_synthetic_run
rec = record_synthetic_run(sys.argv[1], ["setpoint1", "setpoint2"], duration=1.0)
print(rec.run_id, type(rec._rerun).__name__, NATIVE_MODULE in sys.modules)
"""

KILLED = """
import sys, time
import numpy as np
from toolbox.recording import RunRecorder
rec = RunRecorder.create(sys.argv[1], "simulation", {"case": "killed"}, seed=1)
t = np.arange(0.0, 10.0, 0.01)
for k in range(0, t.size, 100):
    rec.write_signals("/controller/state", "setpoint1", t[k:k + 100], {"e": t[k:k + 100]})
print(rec.rrd_path, flush=True)
time.sleep(600)
"""


def _entities(path: Path) -> set[str]:
    return {c.entity_path for c in RrdReader(path).stream().to_chunks()}


def test_a_recording_process_never_loads_rerun(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-c", RECORD, str(tmp_path)], capture_output=True, text=True, check=True
    )
    run_id, writer, loaded = out.stdout.split()
    assert writer == "BackgroundRerun" and loaded == "False"
    reader = RrdReader(tmp_path / run_id / "run.rrd")
    (recording,) = reader.recordings()
    assert (recording.application_id, recording.recording_id) == (APP_ID, run_id)
    assert len(reader.blueprints()) == 1
    entities = _entities(tmp_path / run_id / "run.rrd")
    assert {"/signals/setpoint2/controller/state", "/plots/setpoint1/heading/psi_d"} <= entities


def test_the_rerun_file_is_finished_when_the_recording_process_is_killed(
    tmp_path: Path,
) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-c", KILLED, str(tmp_path)], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout is not None
    rrd = Path(proc.stdout.readline().strip())
    proc.kill()
    proc.wait(timeout=30)
    deadline = time.monotonic() + 60
    while not _finished(rrd):  # the child sees its parent go, writes what it had, closes
        assert time.monotonic() < deadline, f"{rrd} was not finished"
        time.sleep(0.2)
    assert "/signals/setpoint1/controller/state" in _entities(rrd)


def _finished(path: Path) -> bool:
    """The file opens without the reader's warning about a missing footer."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            RrdReader(path)
        except Exception:
            return False
    return not caught
