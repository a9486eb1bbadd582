"""The command line: manoeuvre -> identify -> vehicle file -> compare-model and --vehicle."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from toolbox.cli import main
from toolbox.trials import load_trial


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Two manoeuvres of the stable set at two speeds, and a vehicle identified from them."""
    tmp = tmp_path_factory.mktemp("ident_cli")
    logs = tmp / "logs"
    runs: list[Path] = []
    for kind, speed in (("zigzag", "1.2"), ("turn", "1.8")):
        argv = ["manoeuvre", kind, "--coefficients", "nomoto_stable", "--speed", speed,
                "--duration", "30", "--logs", str(logs), "--seed", "3"]  # fmt: skip
        assert main(argv) == 0
        # the new run folder (two runs of one second sort by their hash, not their order)
        runs += [p for p in logs.iterdir() if p.is_dir() and p not in runs]
    vehicle = tmp / "vehicle.toml"
    argv = ["identify", *map(str, runs), "--structure", "prestero", "--out", str(vehicle)]
    assert main(argv) == 0
    return {"logs": logs, "vehicle": vehicle, "zigzag": runs[0], "turn": runs[1], "tmp": tmp}


def test_manoeuvre_run_reads_back_as_a_trial(workspace: dict[str, Path]) -> None:
    trial = load_trial(workspace["zigzag"])
    assert trial.metadata["format"] == "toolbox" and trial.name.endswith("/zigzag20-20")
    for col in ("t", "u", "v", "r", "psi", "delta_cmd", "delta", "r_true", "psi_true"):
        assert trial.has(col), col
    noise = trial.signal("r") - trial.signal("r_true")
    assert 0.5 < np.std(noise) / np.radians(0.05) < 1.5
    assert abs(trial.dt - 0.02) < 1e-12 and np.ptp(trial.signal("delta_cmd")) > 0.4


def test_identify_wrote_a_vehicle_that_the_commands_use(
    workspace: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    v = str(workspace["vehicle"])
    text = workspace["vehicle"].read_text()
    assert "[coefficients]" in text and "[uncertainty.coefficients]" in text
    nomoto = run_json(capsys, "nomoto", "--vehicle", v, "--json")
    assert nomoto["coefficients"] == "identified" and nomoto["open_loop_stable"]
    assert abs(nomoto["K"] - 0.82) < 0.12  # the stable set: K = 0.82 1/s at 1.5 m/s
    sim = run_json(capsys, "simulate", "--vehicle", v, "--scenario", "setpoint1", "--json",
                   "--logs", str(workspace["tmp"] / "simlogs"))  # fmt: skip
    assert np.isfinite(sim["scenarios"][0]["rmse_deg"]) if "scenarios" in sim else sim
    assert main(["nomoto", "--vehicle", v, "--speed", "5"]) == 2
    err = capsys.readouterr().err
    assert "outside the speed range" in err and err.count("\n") == 1
    assert main(["nomoto", "--vehicle", v, "--coefficients", "remus100"]) == 2
    assert "exclude each other" in capsys.readouterr().err


def test_identify_json_and_refusals(
    workspace: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["identify", str(workspace["zigzag"]), "--out", str(workspace["vehicle"])]) == 2
    assert "exists" in capsys.readouterr().err
    assert main(["identify", str(workspace["tmp"] / "missing.csv")]) == 2
    assert "trial not found" in capsys.readouterr().err
    assert main(["identify", str(workspace["zigzag"]), "--structure", "bogus"]) == 2
    assert "structures" in capsys.readouterr().err


def test_compare_model_prints_fits_and_writes_pngs(
    workspace: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    plots = workspace["tmp"] / "plots"
    out = run_json(capsys, "compare-model", str(workspace["vehicle"]), str(workspace["turn"]),
                   "--plots", str(plots), "--json")  # fmt: skip
    ((name, fits),) = out["fits"].items()
    assert set(fits) >= {"psi", "r", "v"} and fits["r"]["fit_percent"] > 95.0
    assert Path(out["plots"][name]).is_file()
    assert main(["compare-model", str(workspace["tmp"] / "none.toml"), str(workspace["turn"])]) == 2
    assert "vehicle file not found" in capsys.readouterr().err


def test_certify_takes_the_vehicle(
    workspace: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    """``certify --vehicle`` certifies on the vehicle's box and scenarios: the same
    certificate as the Python API on the vehicle's config, not the built-in plant's."""
    from toolbox.certificate.run import certify
    from toolbox.config import Config
    from toolbox.identification.vehicle import apply_vehicle
    from toolbox.jsonio import dumps
    from toolbox.sim.vehicle_fit import fit_to_vehicle

    v, gains = str(workspace["vehicle"]), [0.5, 0.4, 1.5, 1.0]
    argv = ["certify", "--gains", ",".join(map(str, gains)), "--plants", "0", "--no-record",
            "--json"]  # fmt: skip
    out = run_json(capsys, *argv, "--vehicle", v)
    cfg = fit_to_vehicle(apply_vehicle(Config(), v)).config
    expected = certify(cfg, gains, plants=0).to_dict()
    for report in (out, expected):
        report.pop("elapsed_s")
    assert json.loads(dumps(expected)) == out
    builtin = run_json(capsys, *argv)
    assert builtin["nominal"]["cost"] != out["nominal"]["cost"]
