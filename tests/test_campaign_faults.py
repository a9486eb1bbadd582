"""Campaign faults: damaged task files, a locked folder, explicit sizes, signals."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import SHORT_TOML

from toolbox.campaign.executors import LocalPool
from toolbox.campaign.runner import run_campaign
from toolbox.campaign.settings import CampaignSettings
from toolbox.campaign.store import CampaignStore, DamagedTaskWarning
from toolbox.cli import build_parser
from toolbox.commands.campaign import settings_from_args
from toolbox.config import Config
from toolbox.errors import ToolboxError

SMALL = CampaignSettings(
    optimizers=("sar",),
    seeds=2,
    spaces=("paper",),
    budget=50,
    population=10,
    robust_draws=0,
    chattering=False,
    baselines=(),
)
#: A campaign whose tasks run for a while (so that a signal finds them running).
SLOW_TOML = (
    SHORT_TOML
    + """
[campaign]
optimizers = ["sar", "ga"]
spaces = ["paper"]
seeds = 4
budget = 200000
population = 10
robust_draws = 0
chattering = false
"""
)


def test_half_written_task_file_is_redone_with_a_warning(
    short_config: Config, tmp_path: Path
) -> None:
    pool = LocalPool(1)
    try:
        first = run_campaign(short_config, SMALL, tmp_path, pool)
        damaged = sorted((tmp_path / "tasks").glob("tune-*.json"))[0]
        damaged.write_text(damaged.read_text()[:40])  # as if cut off mid-write
        with pytest.warns(DamagedTaskWarning, match=damaged.name):
            second = run_campaign(short_config, SMALL, tmp_path, pool)
    finally:
        pool.close()
    assert second["tasks"] == {"total": 2, "ran": 1, "skipped": 1}
    assert isinstance(json.loads(damaged.read_text())["cost"], float)  # written again
    assert (
        second["tuning"]["paper"]["algorithms"]["sar"]["J"]
        == (first["tuning"]["paper"]["algorithms"]["sar"]["J"])
    )


def test_a_folder_in_use_is_refused_and_released_after(
    short_config: Config, tmp_path: Path
) -> None:
    with CampaignStore(tmp_path):
        with pytest.raises(ToolboxError, match=f"in use by another campaign \\(pid {os.getpid()}"):
            run_campaign(short_config, SMALL, tmp_path, LocalPool(1))
        assert not list((tmp_path / "tasks").glob("*.json"))  # nothing ran
    with CampaignStore(tmp_path) as store:  # released: a later campaign may use it
        assert store.folder == tmp_path


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        ([], (3, 200, 4)),
        (["--budget", "321"], (3, 321, 4)),
        (["--seeds", "5", "--draws", "0"], (5, 200, 0)),
        (["--seeds", "2", "--budget", "99", "--draws", "7"], (2, 99, 7)),
    ],
)
def test_explicit_sizes_win_over_quick(
    extra: list[str], expected: tuple[int, int, int], default_config: Config
) -> None:
    args = build_parser().parse_args(["campaign", "--quick", *extra])
    s = settings_from_args(args).resolved(default_config.tuning, quick=True)
    assert (s.seeds, s.budget, s.robust_draws) == expected


def _start_campaign(tmp_path: Path) -> tuple[subprocess.Popen[str], Path]:
    """``sosmc campaign`` in its own process group, once its first tasks run."""
    (tmp_path / "slow.toml").write_text(SLOW_TOML)
    out = tmp_path / "camp"
    cmd = [sys.executable, "-m", "toolbox", "campaign", "--config", str(tmp_path / "slow.toml")]
    proc = subprocess.Popen(
        [*cmd, "--out", str(out), "--logs", str(tmp_path / "logs"), "--workers", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    deadline = time.monotonic() + 120
    while not (out / "tasks").is_dir() and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(3.0)  # the kernel is loaded and the workers are running tasks
    return proc, out


def _finished_files(out: Path) -> None:
    """Every file left in the campaign folder reads back; no temporary files."""
    assert not list(out.rglob("*.tmp"))
    for path in (out / "tasks").glob("*.json"):
        assert isinstance(json.loads(path.read_text()), dict)


@pytest.mark.slow
def test_sigterm_exits_143_with_one_line(tmp_path: Path) -> None:
    proc, out = _start_campaign(tmp_path)
    proc.send_signal(signal.SIGTERM)
    stdout, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM
    assert stdout == "" and err.strip().splitlines() == ["error: interrupted by SIGTERM"]
    _finished_files(out)


@pytest.mark.slow
def test_two_ctrl_c_exit_130_with_the_files_finished(tmp_path: Path) -> None:
    proc, out = _start_campaign(tmp_path)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole process group
    time.sleep(0.1)
    os.killpg(proc.pid, signal.SIGINT)  # impatient second Ctrl-C during the clean-up
    stdout, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGINT
    assert stdout == "" and err.strip().splitlines() == ["error: interrupted by SIGINT"]
    _finished_files(out)
    with CampaignStore(out):  # the lock went with the process
        pass
