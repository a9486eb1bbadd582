"""A campaign on a Dask cluster started from the command line, one worker killed mid-way.

As users run it: ``dask scheduler`` and two ``dask worker`` processes on the
loopback interface, ``sosmc campaign --scheduler``; one worker is killed with
SIGKILL once some tasks have finished. The campaign must finish, and its task
results must be identical to those of a local run.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from conftest import SHORT_TOML

CONFIG = (
    SHORT_TOML
    + """
[campaign]
optimizers = ["sar", "ga"]
spaces = ["paper"]
seeds = 4
budget = 3000
population = 10
robust_draws = 2
chattering = false
"""
)
DASK = shutil.which("dask", path=str(Path(sys.executable).parent))
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(DASK is None, reason="no dask command line"),
]


def _wait(condition: Any, seconds: float, what: str) -> None:
    """Poll ``condition()`` every 0.2 s for at most ``seconds``."""
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.2)


def _start(args: list[str], log: Path) -> subprocess.Popen[bytes]:
    """A background process in its own session, output to ``log``."""
    with log.open("wb") as out:
        return subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A scheduler and two single-threaded workers on 127.0.0.1: (address, workers)."""
    info = tmp_path / "scheduler.json"
    common = ["--no-dashboard"]
    procs = [
        _start(
            [DASK, "scheduler", "--host", "127.0.0.1", "--port", "0",
             "--scheduler-file", str(info), *common],
            tmp_path / "scheduler.log",
        )
    ]  # fmt: skip
    try:
        _wait(info.is_file, 60, "the scheduler file")
        _wait(lambda: "address" in info.read_text(), 10, "the scheduler address")
        address = json.loads(info.read_text())["address"]
        for k in range(2):
            procs.append(
                _start(
                    [DASK, "worker", "--scheduler-file", str(info), "--nthreads", "1",
                     "--no-nanny", "--host", "127.0.0.1", "--name", f"w{k}",
                     "--death-timeout", "60", *common],
                    tmp_path / f"worker{k}.log",
                )
            )  # fmt: skip
        yield address, procs[1:]
    finally:
        for proc in reversed(procs):
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in procs:
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=30)


def _workers_joined(address: str, count: int) -> bool:
    """Whether ``count`` workers are connected to the scheduler."""
    from distributed import Client

    with Client(address, timeout="10s") as client:
        return len(client.scheduler_info()["workers"]) >= count


def _campaign(tmp_path: Path, name: str, *extra: str) -> tuple[subprocess.Popen[str], Path]:
    """Start ``sosmc campaign`` on the test config; (process, campaign folder)."""
    (tmp_path / "c.toml").write_text(CONFIG)
    out = tmp_path / name
    args = [sys.executable, "-m", "toolbox", "campaign", "--config", str(tmp_path / "c.toml")]
    args += ["--out", str(out), "--logs", str(tmp_path / f"logs-{name}"), "--json", *extra]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, out


def _results(folder: Path) -> dict[str, Any]:
    """Every stored task result without its wall time."""
    out = {}
    for path in sorted((folder / "tasks").glob("*.json")):
        data = json.loads(path.read_text())
        data.pop("elapsed_s", None)
        out[path.name] = data
    return out


def test_campaign_survives_a_killed_worker_with_identical_results(
    cluster: tuple[str, list[subprocess.Popen[bytes]]], tmp_path: Path
) -> None:
    address, workers = cluster
    _wait(lambda: _workers_joined(address, 2), 60, "two workers")
    proc, folder = _campaign(tmp_path, "dask", "--scheduler", address)
    _wait(lambda: len(list((folder / "tasks").glob("tune-*.json"))) >= 2, 300, "two tasks")
    os.killpg(workers[0].pid, signal.SIGKILL)  # mid-campaign: tasks are still pending
    workers[0].wait(timeout=30)
    pending = 8 - len(list((folder / "tasks").glob("tune-*.json")))
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert pending > 0  # the kill did come before the end
    summary = json.loads(out)
    assert summary["executor"] == "dask" and summary["tasks"]["ran"] == summary["tasks"]["total"]
    local, local_folder = _campaign(tmp_path, "local", "--workers", "2")
    local_out, local_err = local.communicate(timeout=600)
    assert local.returncode == 0, local_err
    assert _results(folder) == _results(local_folder)
    assert len(_results(folder)) == summary["tasks"]["total"]
    numbers = json.loads(local_out)["tuning"]["paper"]["algorithms"]
    for name, alg in summary["tuning"]["paper"]["algorithms"].items():
        assert alg["J"] == numbers[name]["J"]
