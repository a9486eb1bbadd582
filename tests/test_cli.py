"""The command line as a user meets it: JSON outputs and one-line errors for bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from toolbox.cli import main


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse errors
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def test_nomoto_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "nomoto", "--json")
    assert code == 0
    rep = json.loads(out)
    for key in ("C1", "C2", "C3", "K", "T1", "T2", "T3", "T", "poles"):
        assert key in rep
    assert rep["T2"] < 0 and max(rep["poles"]) > 0
    assert rep["T"] == pytest.approx(rep["T1"] + rep["T2"] - rep["T3"])


def test_nomoto_other_speed_and_set(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(
        capsys, "nomoto", "--json", "--speed", "2.0", "--coefficients", "nomoto_stable"
    )
    rep = json.loads(out)
    assert code == 0 and rep["speed"] == 2.0 and rep["open_loop_stable"]


def test_simulate_all_json(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, out, _ = run_cli(
        capsys, "simulate", "--scenario", "all", "--json", "--logs", str(tmp_path)
    )
    assert code == 0
    rep = json.loads(out)
    names = [s["name"] for s in rep["scenarios"]]
    assert names == ["setpoint1", "setpoint2", "setpoint3", "setpoint4"]
    for s in rep["scenarios"]:
        assert set(s) >= {"name", "command_deg", "rmse_deg", "final_error_deg"}
        assert abs(s["final_error_deg"]) < 2.0
    assert rep["mean_rmse_deg"] == pytest.approx(sum(s["rmse_deg"] for s in rep["scenarios"]) / 4)
    assert Path(rep["plot"]).is_file()


def test_simulate_table(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, out, _ = run_cli(
        capsys,
        "simulate",
        "--controller",
        "pid",
        "--scenario",
        "setpoint1",
        "--logs",
        str(tmp_path),
    )
    assert code == 0 and "setpoint1" in out and "mean RMSE" in out


def _write(tmp_path: Path, text: str) -> str:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return str(path)


BAD_CASES = {
    "unknown key": (["--config", "{bad}"], "[plant]\nspeeed = 1.5\n", "speeed"),
    "zero step": (["--config", "{bad}"], "[simulation]\ndt = 0.0\n", "simulation.dt"),
    "negative step": (["--config", "{bad}"], "[simulation]\ndt = -0.01\n", "simulation.dt"),
    "bad toml": (["--config", "{bad}"], "[plant\n", "invalid TOML"),
    "missing config": (["--config", "{missing}"], None, "not found"),
    "unknown scenario": (["--scenario", "setpoint9"], None, "setpoint9"),
    "unknown controller": (["--controller", "lqr"], None, "lqr"),
    "gains length": (["--gains", "1,2,3"], None, "4 gains"),
    "gains sign": (["--gains", "0.5,-1,1.5,1"], None, "mu1"),
    "gains text": (["--gains", "a,b"], None, "--gains"),
    "unknown coefficients": (["--coefficients", "remus200"], None, "remus200"),
}


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_bad_input_one_line_error(
    case: str, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    argv, text, culprit = BAD_CASES[case]
    bad = _write(tmp_path, text) if text is not None else ""
    argv = [a.format(bad=bad, missing=str(tmp_path / "nope.toml")) for a in argv]
    code, out, err = run_cli(capsys, "simulate", "--logs", str(tmp_path), *argv)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert culprit in lines[0]


def test_bad_input_from_a_real_process(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "toolbox", "simulate", "--gains", "1,2", "--logs", str(tmp_path)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1 and "sosmc takes 4 gains" in proc.stderr


def test_unknown_option_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli(capsys, "simulate", "--bogus")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "--bogus" in err


def test_the_command_list_shows_each_commands_line(capsys: pytest.CaptureFixture[str]) -> None:
    """``sosmc --help`` lists every command with its one line as written (a ``%`` in
    it is text, not a format code)."""
    import importlib

    from toolbox.cli import COMMANDS

    code, out, _ = run_cli(capsys, "--help")
    assert code == 0
    flat = " ".join(out.split())
    for name, module_name in COMMANDS.items():
        line = importlib.import_module(f"toolbox.commands.{module_name}").HELP
        assert f"{name} {' '.join(line.split())}" in flat, name
