"""The ``runs``, ``query``, ``replay`` and ``compare-runs`` commands."""

from __future__ import annotations

import argparse
import importlib
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from rerun.chunk import RrdReader

from toolbox import APP_ID
from toolbox.bench.synthetic import record_synthetic_run, scenario_signals
from toolbox.errors import ConfigError, LogReadError, ToolboxError
from toolbox.recording import find_mcap_files, load_topic

COMMANDS = {"runs": "runs", "query": "query", "replay": "replay", "compare-runs": "compare_runs"}


def sosmc(*argv: str) -> int:
    """Parse ``argv`` with the commands' own parsers and run the command."""
    parser = argparse.ArgumentParser(prog="sosmc")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(f"toolbox.commands.{module_name}")
        assert isinstance(module.HELP, str) and module.HELP
        command = sub.add_parser(name, help=module.HELP)
        module.add_arguments(command)
        command.set_defaults(_run=module.run)
    args = parser.parse_args(list(argv))
    return args._run(args)


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two finished runs of two scenarios each."""
    root = tmp_path_factory.mktemp("logs")
    for seed, controller in ((1, "stsmc"), (2, "pid")):
        record_synthetic_run(
            root,
            ["setpoint1", "setpoint2"],
            duration=3.0,
            seed=seed,
            labels={"controller": controller},
            config={"c": controller},
        )
    return root


def test_runs_text_and_json(logs: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert sosmc("runs", "--logs", str(logs)) == 0
    text = capsys.readouterr().out
    assert "stsmc" in text and "pid" in text and "complete" in text and "iae" in text
    assert sosmc("runs", "--logs", str(logs), "--json") == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["controller"] for r in rows] == ["stsmc", "pid"]
    assert rows[0]["optimizer"] is None and rows[0]["complete"] is True


def test_runs_errors_and_empty(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(LogReadError, match="not found"):
        sosmc("runs", "--logs", str(tmp_path / "missing"))
    assert sosmc("runs", "--logs", str(tmp_path)) == 0
    assert "no runs" in capsys.readouterr().out


def test_query_json_returns_exactly_the_logged_values(
    logs: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run_id = find_mcap_files(logs)[0].parent.name
    assert (
        sosmc(
            "query",
            "--logs",
            str(logs),
            "--topic",
            "/controller/state",
            "--run",
            run_id,
            "--scenario",
            "setpoint1",
            "--json",
        )
        == 0
    )
    rows = json.loads(capsys.readouterr().out)
    t = np.arange(0.0, 3.0, 0.01)
    expected = scenario_signals(t, np.radians(10.0), seed=1)["/controller/state"]
    assert [r["timestamp"] for r in rows] == np.rint(t * 1e9).astype(np.int64).tolist()
    for field, values in expected.items():
        assert np.array([r[field] for r in rows]).tobytes() == values.tobytes()
    assert {r["run_id"] for r in rows} == {run_id}


def test_query_csv_and_window(
    logs: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "ref.csv"
    assert (
        sosmc(
            "query",
            "--logs",
            str(logs),
            "--topic",
            "/auv/state",
            "--start",
            "1",
            "--end",
            "2",
            "--csv",
            str(out),
        )
        == 0
    )
    assert "wrote 400 rows" in capsys.readouterr().out
    frame = pd.read_csv(out)
    assert frame["timestamp"].between(1_000_000_000, 1_990_000_000).all()
    direct = load_topic(logs, "/auv/state", start=1.0, end=2.0)
    assert frame["psi"].to_numpy().tobytes() == direct["psi"].to_numpy().tobytes()
    assert sosmc("query", "--logs", str(logs), "--topic", "/auv/state", "--end", "0.02") == 0
    assert "8 rows of /auv/state from 2 run(s)" in capsys.readouterr().out


def test_query_unknown_topic_and_run(logs: Path) -> None:
    with pytest.raises(ConfigError, match=r"no topic /auv/typo .*recorded: /auv/reference"):
        sosmc("query", "--logs", str(logs), "--topic", "/auv/typo")
    with pytest.raises(LogReadError, match="run not found: nope"):
        sosmc("query", "--logs", str(logs), "--topic", "/auv/state", "--run", "nope")
    with pytest.raises(ToolboxError, match="invalid topic"):
        sosmc("query", "--logs", str(logs), "--topic", "auv")


def test_replay_without_display_prints_the_command(
    logs: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert sosmc("replay", "latest", "--logs", str(logs)) == 0
    latest = find_mcap_files(logs)[-1].parent
    assert capsys.readouterr().out.strip() == (
        f"no display available; open the recording with: rerun {latest / 'run.rrd'}"
    )
    assert sosmc("replay", str(latest), "--print") == 0
    assert capsys.readouterr().out.strip() == f"rerun {latest / 'run.rrd'}"


def test_compare_runs_writes_one_overlay_recording(
    logs: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ids = [p.parent.name for p in find_mcap_files(logs)]
    out = tmp_path / "cmp.rrd"
    assert sosmc("compare-runs", *ids, "--logs", str(logs), "--out", str(out), "--json") == 0
    result = json.loads(capsys.readouterr().out)
    assert result["runs"] == ids and result["scenarios"] == ["setpoint1", "setpoint2"]
    reader = RrdReader(out)
    (recording,) = reader.recordings()
    assert recording.application_id == APP_ID
    assert recording.recording_id == result["recording_id"]
    assert len(reader.blueprints()) == 1
    entities = {c.entity_path for c in reader.stream().to_chunks()}
    for run_id in ids:
        assert f"/plots/setpoint2/heading/{run_id}/psi" in entities
        assert f"/plots/setpoint1/rudder/{run_id}/delta_c" in entities
    with pytest.raises(ToolboxError, match="exists"):
        sosmc("compare-runs", *ids, "--logs", str(logs), "--out", str(out))
    with pytest.raises(ToolboxError, match="at least two"):
        sosmc("compare-runs", ids[0], "--logs", str(logs), "--out", str(tmp_path / "x.rrd"))
    with pytest.raises(ToolboxError, match=f"run {ids[0]} is given twice"):
        sosmc("compare-runs", ids[0], ids[0], "--logs", str(logs), "--out", str(tmp_path / "y.rrd"))
    assert not (tmp_path / "y.rrd").exists()
