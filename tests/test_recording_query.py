"""Query filters (topic, time window, scenario, runs), runs table and sources."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from toolbox.bench.synthetic import SIM_TOPICS, record_synthetic_run, scenario_signals
from toolbox.errors import ConfigError, LogReadError, ToolboxError
from toolbox.recording import find_mcap_files, load_run, load_runs, load_topic, runs_table


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two runs: three scenarios with stsmc, two with pid (seed 2)."""
    root = tmp_path_factory.mktemp("logs")
    record_synthetic_run(root, ["setpoint1", "setpoint2", "setpoint3"], duration=4.0, seed=1)
    record_synthetic_run(
        root,
        ["setpoint1", "setpoint2"],
        duration=4.0,
        seed=2,
        labels={"controller": "pid"},
        config={"controller": "pid"},
    )
    return root


def test_one_frame_per_topic_with_run_id(logs: Path) -> None:
    frames = load_runs(logs)
    assert sorted(frames) == sorted(SIM_TOPICS)
    state = frames["/auv/state"]
    assert list(state.columns) == [
        "run_id",
        "scenario",
        "timestamp",
        "t",
        "v",
        "r",
        "psi",
        "delta",
        "beta",
    ]
    assert state["run_id"].nunique() == 2 and len(state) == 5 * 400
    first = state[state["run_id"] == state["run_id"].iloc[0]]
    assert first["scenario"].unique().tolist() == ["setpoint1", "setpoint2", "setpoint3"]
    assert np.all(np.diff(first[first["scenario"] == "setpoint2"]["timestamp"]) > 0)
    assert np.allclose(state["t"], state["timestamp"] / 1e9, rtol=0, atol=0)


def test_values_match_what_was_written(logs: Path) -> None:
    t = np.arange(0.0, 4.0, 0.01)
    expected = scenario_signals(t, np.radians(20.0), seed=1)["/controller/state"]
    frame = load_topic(find_mcap_files(logs)[0], "/controller/state", scenarios=["setpoint2"])
    for field, values in expected.items():
        assert frame[field].to_numpy().tobytes() == values.tobytes()


def test_topic_filter_only_loads_that_topic(logs: Path) -> None:
    frames = load_runs(logs, topics=["/env/disturbance"])
    assert list(frames) == ["/env/disturbance"]
    assert list(frames["/env/disturbance"].columns)[-1] == "d"
    for call in (
        lambda: load_runs(logs, topics=["/no/such"]),
        lambda: load_topic(logs, "/no/such"),
    ):
        with pytest.raises(
            ConfigError, match=r"^no topic /no/such in the selected runs \(recorded: "
        ):
            call()
    empty = load_topic(logs, "/auv/state", start=1e6)  # recorded, but not in the window
    assert empty.empty and list(empty.columns) == ["run_id", "scenario", "timestamp", "t"]


def test_time_window_is_half_open_and_in_seconds(logs: Path) -> None:
    frame = load_topic(logs, "/auv/reference", start=1.0, end=1.5)
    assert frame["timestamp"].min() == 1_000_000_000
    assert frame["timestamp"].max() == 1_490_000_000
    assert len(frame) == 5 * 50
    assert len(load_topic(logs, "/auv/reference", start=3.95)) == 5 * 5
    assert len(load_topic(logs, "/auv/reference", end=0.005)) == 5
    with pytest.raises(ToolboxError, match="empty"):
        load_topic(logs, "/auv/reference", start=2.0, end=1.0)
    with pytest.raises(ToolboxError, match="finite"):
        load_topic(logs, "/auv/reference", start=float("nan"))


def test_scenario_and_run_filters(logs: Path) -> None:
    first, second = find_mcap_files(logs)
    frame = load_topic([second], "/sensors", scenarios=["setpoint2"])
    assert frame["scenario"].unique().tolist() == ["setpoint2"]
    assert frame["run_id"].unique().tolist() == [second.parent.name]
    both = load_topic([first, second.parent], "/sensors", scenarios=["setpoint1"])
    assert both["run_id"].unique().tolist() == [first.parent.name, second.parent.name]
    assert set(load_run(first)) == set(SIM_TOPICS)
    both = load_topic([first, second], "/sensors", scenarios=["setpoint2", "setpoint3"])
    assert both["scenario"].unique().tolist() == ["setpoint2", "setpoint3"]  # each in one run
    with pytest.raises(ConfigError, match=r"^scenario 'setpoint3' was not recorded \(recorded: "):
        load_topic([second], "/sensors", scenarios=["setpoint2", "setpoint3"])


def test_runs_table_from_metadata(logs: Path) -> None:
    table = runs_table(logs)
    assert len(table) == 2
    assert table["controller"].tolist() == ["stsmc", "pid"]
    assert table["seed"].tolist() == [1, 2]
    assert table["status"].tolist() == ["complete", "complete"]
    assert table["complete"].all() and table["kind"].eq("simulation").all()
    assert table["scenarios"].tolist() == ["setpoint1,setpoint2,setpoint3", "setpoint1,setpoint2"]
    assert table["iae"].tolist() == [0.25, 0.25]
    assert pd.to_datetime(table["start_time"]).is_monotonic_increasing


def test_sources_and_missing_paths(logs: Path, tmp_path: Path) -> None:
    runs = [p.parent for p in find_mcap_files(logs)]
    assert sorted(runs) == sorted(logs.iterdir())
    assert find_mcap_files([runs[0] / "run.rrd", runs[0]]) == [runs[0] / "run.mcap"]
    with pytest.raises(LogReadError, match="not found"):
        find_mcap_files(tmp_path / "nothing")
    assert runs_table(tmp_path).empty


def test_a_file_that_is_not_a_run_is_one_warning_and_an_empty_frame(tmp_path: Path) -> None:
    """Nothing readable selected: the warning says why; the topic and scenario checks
    (which need a readable run to say what was recorded) do not add a second error."""
    from toolbox.recording.mcap_read import LogReadWarning

    text = tmp_path / "f.txt"
    text.write_text("not a recording")
    with pytest.warns(LogReadWarning, match="f.txt: not an MCAP file") as caught:
        frame = load_topic(text, "/auv/state", scenarios=["setpoint1"])
    assert len(caught) == 1 and frame.empty
    with pytest.raises(LogReadError, match="not an MCAP file"):
        load_topic(text, "/auv/state", errors="raise")
