"""sosmc validate as a user meets it: a plant file, table or JSON, a run folder, one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from toolbox.cli import main
from toolbox.recording.query import runs_table

PLANT = """
from dataclasses import replace
from toolbox.config import Config
from toolbox.sim.scenarios import Scenario
from toolbox.validation import ToolboxPlant

def make():
    return ToolboxPlant.from_config(Config())

class NoOutput:
    def reset(self, start): ...
    def advance(self, dt, delta_c): ...

def broken():
    raise ValueError("no licence")
"""
CONFIG = """
[simulation]
scenarios = ["short"]
[[simulation.custom]]
name = "short"
duration = 12.0
command_deg = 10.0
"""


@pytest.fixture()
def files(tmp_path: Path) -> tuple[Path, Path]:
    plant, cfg = tmp_path / "my_plant.py", tmp_path / "short.toml"
    plant.write_text(PLANT)
    cfg.write_text(CONFIG)
    return plant, cfg


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse errors
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def test_validate_prints_json_and_records_a_validation_run(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, files: tuple[Path, Path]
) -> None:
    plant, cfg = files
    logs = tmp_path / "logs"
    code, out, _ = run_cli(
        capsys, "validate", "--plant", f"{plant}:make", "--profile", "engineering",
        "--config", str(cfg), "--gains", "0.328,0.439,1.962,0.221", "--json", "--logs", str(logs),
    )  # fmt: skip
    assert code == 0
    rep = json.loads(out)
    assert rep["plant"] == f"{plant}:make" and rep["design"] == "gains"
    assert [s["name"] for s in rep["scenarios"]] == ["short"]
    assert {"deployable", "requirements", "deployable_reasons", "holding_need"} <= set(rep)
    runs = runs_table(logs)
    assert list(runs["kind"]) == ["validation"] and list(runs["plant"]) == [f"{plant}:make"]
    assert Path(rep["run_dir"], "config.toml").is_file()


def test_validate_prints_a_table_and_strict_fails_an_unmet_design(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, files: tuple[Path, Path]
) -> None:
    plant, cfg = files
    logs = tmp_path / "logs"
    args = ("validate", "--plant", f"{plant}:make", "--config", str(cfg), "--no-record")
    code, out, _ = run_cli(capsys, *args, "--logs", str(logs))
    assert code == 0 and "NOT deployable" in out and "rudder peak-to-peak" in out
    assert "RMSE deg" in out and "holding need from data (harmonic)" in out
    assert not logs.exists(), "--no-record writes nothing"
    code, _, _ = run_cli(capsys, *args, "--strict", "--logs", str(logs))
    assert code == 1


def test_validate_from_a_tuning_run_uses_its_best_gains(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, files: tuple[Path, Path]
) -> None:
    plant, cfg = files
    logs = str(tmp_path / "logs")
    code, out, _ = run_cli(
        capsys, "tune", "--config", str(cfg), "--budget", "20", "--population", "10",
        "--json", "--logs", logs,
    )  # fmt: skip
    assert code == 0
    tuned = json.loads(out)
    code, out, _ = run_cli(
        capsys, "validate", "--plant", f"{plant}:make", "--from-run", "latest",
        "--json", "--no-record", "--logs", logs,
    )  # fmt: skip
    assert code == 0
    rep = json.loads(out)
    assert rep["gains"] == pytest.approx(tuned["best"], rel=1e-15)
    assert rep["design"].startswith("run ") and rep["scenarios"][0]["name"] == "short"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--plant", "nocolon"], "expected MODULE:FACTORY"),
        (["--plant", "no_such_module_xyz:make"], "no module named 'no_such_module_xyz'"),
        (["--plant", "{plant}:nope"], "has no attribute 'nope'"),
        (["--plant", "{plant}:NoOutput"], "missing method output()"),
        (["--plant", "{plant}:broken"], "broken() raised ValueError: no licence"),
        (["--plant", "missing.py:make"], "file missing.py not found"),
        (["--plant", "{plant}:make", "--gains", "1,2"], "sosmc takes 4 gains"),
        (
            ["--plant", "{plant}:make", "--from-run", "latest", "--gains", "1,2,3,4"],
            "--from-run and --gains exclude each other",
        ),
        (["--plant", "{plant}:make", "--from-run", "nothing"], "run not found: nothing"),
        (["--plant", "{plant}:make", "--profile", "nope"], "unknown profile"),
        (["--plant", "{plant}:make", "--scenario", "zigzag"], "unknown scenario 'zigzag'"),
    ],
)
def test_bad_inputs_are_one_line_exit_2_and_create_nothing(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    files: tuple[Path, Path],
    argv: list[str],
    message: str,
) -> None:
    plant, _ = files
    logs = tmp_path / "logs"
    logs.mkdir()
    args = [a.replace("{plant}", str(plant)) for a in argv]
    code, out, err = run_cli(capsys, "validate", *args, "--logs", str(logs))
    assert code == 2 and out == ""
    assert message in err and err.count("\n") == 1, err
    assert list(logs.iterdir()) == [], "nothing created"
