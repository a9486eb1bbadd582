"""experiments/design_report.py traces the trade-off curve with ``sosmc pareto``."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "experiments" / "design_report.py"


@pytest.fixture
def report() -> ModuleType:
    """The script as a module (experiments/ is not a package)."""
    spec = importlib.util.spec_from_file_location("design_report", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def fake_run(code: int, out: str, err: str, seen: list[list[str]]) -> Any:
    """A ``subprocess.run`` stand-in that records the argv and answers ``code``."""

    def run(argv: list[str], **_: Any) -> subprocess.CompletedProcess[str]:
        seen.append(argv)
        return subprocess.CompletedProcess(argv, code, out, err)

    return run


def test_pareto_is_always_traced_with_the_reports_settings(
    report: ModuleType, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    seen: list[list[str]] = []
    front = {"points": [{"rmse_deg": 12.0}], "non_dominated": [0]}
    monkeypatch.setattr(subprocess, "run", fake_run(0, json.dumps(front), "", seen))
    # `sosmc pareto` is part of the toolbox: the report never probes for it.
    monkeypatch.setattr(importlib.util, "find_spec", lambda *a, **k: None)
    args = report.parse_args(["--pareto-points", "3", "--pareto-budget", "90", "--seed", "4"])
    data, note = report.pareto_data(args, tmp_path)
    assert data == front
    assert note == "pareto --profile engineering --points 3 --budget 90 --optimizer sar --seed 4"
    (argv,) = seen
    assert argv[:3] == [sys.executable, "-m", "toolbox"] and argv[-1] == "--json"


def test_a_failed_pareto_run_is_noted_not_raised(
    report: ModuleType, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    seen: list[list[str]] = []
    monkeypatch.setattr(subprocess, "run", fake_run(2, "", "warning\nerror: bad budget\n", seen))
    data, note = report.pareto_data(report.parse_args([]), tmp_path)
    assert data is None
    assert note == "not traced: `sosmc pareto` exited 2 (error: bad budget)."
