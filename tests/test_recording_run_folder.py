"""Run ids, name sanitising, unique folders under rapid creation, run resolution."""

from __future__ import annotations

import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from datetime import UTC, datetime
from pathlib import Path

import pytest

from toolbox.errors import LogReadError, ToolboxError
from toolbox.jsonio import config_hash
from toolbox.recording import RunRecorder
from toolbox.recording.run_folder import (
    create_run_dir,
    make_run_id,
    resolve_run,
    sanitize_name,
)

ID_RE = re.compile(r"^\d{8}T\d{6}Z-simulation-[0-9a-f]{12}(-\d+)?$")


@pytest.mark.parametrize(
    ("raw", "clean"),
    [
        ("setpoint 1", "setpoint_1"),
        ("../../etc/passwd", "etc_passwd"),
        ("a/b\\c:d*e", "a_b_c_d_e"),
        ("...", "run"),
        ("", "run"),
        ("ok-name_1.2", "ok-name_1.2"),
        ("x" * 200, "x" * 96),
    ],
)
def test_sanitize_name(raw: str, clean: str) -> None:
    assert sanitize_name(raw) == clean


def test_run_id_is_readable_and_hashes_the_config() -> None:
    when = datetime(2026, 1, 5, 14, 15, 2, tzinfo=UTC)
    digest = config_hash({"b": 1, "a": [1, 2]})
    assert digest == config_hash({"a": [1, 2], "b": 1})  # key order does not matter
    assert digest != config_hash({"a": [1, 2], "b": 2})
    assert make_run_id("simulation", digest, when) == f"20260105T141502Z-simulation-{digest}"


def test_existing_folder_is_never_reused(tmp_path: Path) -> None:
    first_id, first = create_run_dir(tmp_path, "same")
    (first / "keep.txt").write_text("x", encoding="utf-8")
    second_id, second = create_run_dir(tmp_path, "same")
    assert (first_id, second_id) == ("same", "same-2")
    assert (first / "keep.txt").read_text(encoding="utf-8") == "x"
    assert second != first and not any(second.iterdir())


def test_rapid_creation_in_threads_gives_unique_folders(tmp_path: Path) -> None:
    with ThreadPoolExecutor(max_workers=8) as pool:
        made = list(pool.map(lambda _: create_run_dir(tmp_path, "burst"), range(40)))
    assert len({run_id for run_id, _ in made}) == 40


def test_rapid_recorders_in_processes_get_unique_runs(tmp_path: Path) -> None:
    code = (
        "import sys; from toolbox.recording import RunRecorder\n"
        "with RunRecorder.create(sys.argv[1], 'simulation', {'same': 1}) as r: pass\n"
        "print(r.run_id)"
    )
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", code, str(tmp_path)], stdout=subprocess.PIPE, text=True
        )
        for _ in range(3)
    ]
    ids = [p.communicate(timeout=120)[0].strip() for p in procs]
    assert all(p.returncode == 0 for p in procs)
    assert len(set(ids)) == 3 and all(ID_RE.match(i) for i in ids)


def test_recorder_rejects_bad_input_in_one_line(tmp_path: Path) -> None:
    with pytest.raises(ToolboxError, match="invalid run kind"):
        RunRecorder.create(tmp_path, "nonsense", {})
    with pytest.raises(ToolboxError, match=r"config\.f: cannot record"):
        RunRecorder.create(tmp_path, "simulation", {"f": object()})
    with pytest.raises(ToolboxError, match="cannot read config file"):
        RunRecorder.create(tmp_path, "simulation", {}, config_path=tmp_path / "none.toml")
    assert not any(tmp_path.iterdir())  # nothing was created for bad input
    with RunRecorder.create(tmp_path, "simulation", {}) as rec:
        with pytest.raises(ToolboxError, match="invalid scenario"):
            rec.write_signals("/auv/state", "bad name", [0.0], {"psi": [0.0]})
        with pytest.raises(ToolboxError, match="invalid topic"):
            rec.write_signals("auv state", "s1", [0.0], {"psi": [0.0]})
        with pytest.raises(ToolboxError, match="reserved"):
            rec.write_signals("/auv/state", "s1", [0.0], {"timestamp": [0.0]})
        with pytest.raises(ToolboxError, match=r"expected shape \(2,\)"):
            rec.write_signals("/auv/state", "s1", [0.0, 1.0], {"psi": [0.0]})
        with pytest.raises(ToolboxError, match="finite seconds"):
            rec.write_signals("/auv/state", "s1", [-1.0], {"psi": [0.0]})
        rec.write_signals("/auv/state", "s1", [0.0], {"psi": [0.0]})
        with pytest.raises(ToolboxError, match="differ from the first batch"):
            rec.write_signals("/auv/state", "s1", [1.0], {"r": [0.0]})
    with pytest.raises(ToolboxError, match="is closed"):
        rec.write_signals("/auv/state", "s1", [2.0], {"psi": [0.0]})


def test_resolve_run_by_id_prefix_latest_and_path(tmp_path: Path) -> None:
    for name in ("20260101T000000Z-simulation-aaaa", "20260102T000000Z-tuning-bbbb"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "summary.json").write_text("{}", encoding="utf-8")
    first, second = sorted(tmp_path.iterdir())
    assert resolve_run(tmp_path, first.name) == first
    assert resolve_run(tmp_path, "20260102") == second
    assert resolve_run(tmp_path, "latest") == second
    assert resolve_run(tmp_path, str(first)) == first
    assert resolve_run(tmp_path, str(first / "summary.json")) == first
    with pytest.raises(LogReadError, match="ambiguous"):
        resolve_run(tmp_path, "2026")
    with pytest.raises(LogReadError, match="run not found"):
        resolve_run(tmp_path, "../elsewhere")
    with pytest.raises(LogReadError, match="logs folder not found"):
        resolve_run(tmp_path / "missing", "x")
