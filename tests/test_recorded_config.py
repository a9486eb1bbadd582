"""A run records its effective config: every override, hashed, and reproducible.

``<run>/config.toml`` holds the configuration after every command-line override;
``--config <run>/config.toml`` must give the run's numbers again, and the
recorded hash is the hash of that config. Also: tuning without one finite,
non-diverged candidate fails (and its run is marked failed), and an interrupt
while a run folder is being made leaves no folder behind.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any

import pytest

from toolbox.cli import main
from toolbox.config import Config, load_config
from toolbox.config_io import dumps_toml, to_dict
from toolbox.errors import ToolboxError
from toolbox.jsonio import config_hash
from toolbox.recording.recorder import CONFIG_NAME, RunRecorder
from toolbox.tuning.run import tune

#: Keys of a report that name files or time, not results.
VOLATILE = ("run_dir", "mcap", "rrd", "plot", "elapsed_s")


def _run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict[str, Any]:
    """Run ``sosmc argv --json``; its report."""
    capsys.readouterr()
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _results(report: dict[str, Any]) -> dict[str, Any]:
    """The report without paths and timings (also those of nested blocks, such as the
    certificate's)."""
    return {
        k: _results(v) if isinstance(v, dict) else v for k, v in report.items() if k not in VOLATILE
    }


def _summary(run_dir: str) -> dict[str, Any]:
    """A run's ``summary.json``."""
    return json.loads((Path(run_dir) / "summary.json").read_text())


def _round_trip(
    capsys: pytest.CaptureFixture[str], logs: Path, *argv: str, keep: tuple[str, ...] = ()
) -> dict[str, Any]:
    """Run a command with overrides, then again from its recorded config (plus the
    options ``keep`` that are not settings, such as ``--backend``); compare."""
    first = _run_json(capsys, *argv, *keep, "--logs", str(logs))
    recorded = Path(first["run_dir"]) / CONFIG_NAME
    again = _run_json(capsys, argv[0], "--config", str(recorded), *keep, "--logs", str(logs))
    assert _results(again) == _results(first)
    cfg = load_config(recorded)
    assert _summary(first["run_dir"])["config_hash"] == config_hash(to_dict(cfg))
    assert _summary(again["run_dir"])["config_hash"] == config_hash(to_dict(cfg))
    assert config_hash(to_dict(cfg)) != config_hash(to_dict(Config()))
    return first


def test_simulate_records_every_override(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ("simulate", "--controller", "pid", "--gains", "1.2,0.25,1.75", "--seed", "3",
            "--scenario", "setpoint2", "--speed", "1.25",
            "--coefficients", "nomoto_stable")  # fmt: skip
    first = _round_trip(capsys, tmp_path, *argv)
    cfg = load_config(Path(first["run_dir"]) / CONFIG_NAME)
    assert cfg.controller.kind == "pid"
    assert (cfg.controller.pid.kp, cfg.controller.pid.ki, cfg.controller.pid.kd) == (
        1.2,
        0.25,
        1.75,
    )
    assert (cfg.simulation.seed, cfg.simulation.scenarios) == (3, ("setpoint2",))
    assert (cfg.plant.speed, cfg.plant.coefficients) == (1.25, "nomoto_stable")
    assert first["gains"] == {"kp": 1.2, "ki": 0.25, "kd": 1.75}


def test_simulate_records_the_discretisation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    first = _round_trip(capsys, tmp_path, "simulate", "--discretisation", "implicit")
    cfg = load_config(Path(first["run_dir"]) / CONFIG_NAME)
    assert cfg.controller.sosmc.discretisation == "implicit"


def test_simulate_from_run_reproduces_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    first = _run_json(capsys, "simulate", "--controller", "fosmc", "--seed", "2",
                      "--logs", str(tmp_path))  # fmt: skip
    run_id = Path(first["run_dir"]).name
    assert main(["simulate", "--from-run", run_id, "--logs", str(tmp_path), "--json"]) == 0
    out, err = capsys.readouterr()
    assert _results(json.loads(out)) == _results(first)
    assert err == ""  # a complete run: no warning


def test_from_run_of_a_cut_run_warns_and_uses_its_config(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A cut run's config.toml is whole (written first): ``--from-run`` reruns it, and
    says in one line that the run is not complete."""
    first = _run_json(capsys, "simulate", "--seed", "2", "--logs", str(tmp_path))
    mcap = Path(first["mcap"])
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size * 3 // 10])
    run_id = mcap.parent.name
    code = main(["simulate", "--from-run", run_id, "--logs", str(tmp_path), "--json"])
    out, err = capsys.readouterr()
    assert code == 0 and _results(json.loads(out)) == _results(first)
    assert err.splitlines() == [
        f"warning: --from-run {run_id}: the run is incomplete; its recorded config.toml is used"
    ]


def test_tune_records_every_override(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ("tune", "--controller", "fosmc", "--optimizer", "ga", "--budget", "30",
            "--population", "10", "--seed", "5")  # fmt: skip
    first = _round_trip(capsys, tmp_path, *argv)
    t = load_config(Path(first["run_dir"]) / CONFIG_NAME).tuning
    assert (t.optimizer, t.budget, t.population, t.seed) == ("ga", 30, 10, 5)
    assert first["controller"] == "fosmc"


def test_config_toml_round_trips_every_value() -> None:
    cfg = Config()
    text = dumps_toml(to_dict(cfg))
    assert "rudder_rate_max_deg_s = inf" in text
    assert load_config_text(text) == cfg


def load_config_text(text: str) -> Config:
    """A :class:`Config` from TOML text."""
    from toolbox.config import config_from_dict

    return config_from_dict(tomllib.loads(text))


@pytest.fixture
def diverging(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every evaluation counts as diverged. (With the gain range, a config cannot make
    every candidate diverge on the default plant: the search bounds must lie within
    [1e-6, 1e6], where the rudder's limit keeps the vehicle sane.)"""
    monkeypatch.setattr("toolbox.tuning.run.is_real", lambda costs: False)


@pytest.mark.usefixtures("diverging")
def test_tune_without_a_real_candidate_raises() -> None:
    with pytest.raises(ToolboxError, match="no finite, non-diverged candidate"):
        tune(Config(), "sosmc", budget=20, population=10, backend="numpy")


@pytest.mark.usefixtures("diverging")
def test_tune_command_without_a_real_candidate_fails_its_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    logs = tmp_path / "logs"
    argv = ["tune", "--budget", "20", "--population", "10", "--backend", "numpy",
            "--logs", str(logs)]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "no finite, non-diverged candidate" in err[0]
    (run_dir,) = logs.iterdir()
    summary = _summary(str(run_dir))
    assert summary["status"] == "failed"
    assert "no finite, non-diverged candidate" in summary["reason"]


def test_interrupt_while_creating_a_run_leaves_no_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def interrupted(self: RunRecorder, *args: Any, **kwargs: Any) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(RunRecorder, "__init__", interrupted)
    with pytest.raises(KeyboardInterrupt):
        RunRecorder.create(tmp_path, "simulation", {"a": 1})
    assert list(tmp_path.iterdir()) == []


def test_campaign_records_its_effective_config(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    logs = tmp_path / "logs"
    argv = ("campaign", "--quick", "--seeds", "1", "--budget", "40", "--optimizers", "sar", "ga",
            "--space", "paper", "--draws", "0", "--workers", "1")  # fmt: skip
    first = _run_json(capsys, *argv, "--out", str(tmp_path / "a"), "--logs", str(logs))
    recorded = logs / first["run_id"] / CONFIG_NAME
    cfg = load_config(recorded)
    c = cfg.campaign
    expected = (1, 0, ("sar", "ga"), ("paper",), 40)  # explicit sizes win over --quick
    assert (c.seeds, c.robust_draws, c.optimizers, c.spaces, c.budget) == expected
    assert _summary(str(logs / first["run_id"]))["config_hash"] == config_hash(to_dict(cfg))
    again = _run_json(
        capsys, "campaign", "--config", str(recorded), "--out", str(tmp_path / "b"),
        "--logs", str(logs),
    )  # fmt: skip
    assert _without_times(again["tuning"]) == _without_times(first["tuning"])
    assert again["settings"] == first["settings"]


def _without_times(obj: Any) -> Any:
    """``obj`` without its wall-time entries (``elapsed_s``), at any depth."""
    if isinstance(obj, dict):
        return {k: _without_times(v) for k, v in obj.items() if k != "elapsed_s"}
    if isinstance(obj, list):
        return [_without_times(v) for v in obj]
    return obj
