"""Damaged vehicle files: every key is checked when the file is loaded.

Each fault is a :class:`~toolbox.errors.ConfigError` from
:func:`~toolbox.identification.vehicle.load_vehicle` and, from the commands, exit
2 with one ``error:`` line naming the file and the culprit, before anything is
fitted, simulated or written (no ``--logs`` folder). A trial outside the
vehicle's speed range is compared, with a warning (``compare-model``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from conftest import vehicle_toml
from test_trials import motion, write_csv

from toolbox.errors import ConfigError
from toolbox.identification.compare import compare_model
from toolbox.identification.vehicle import load_vehicle
from toolbox.plant.coefficients import load_coefficients
from toolbox.trials import load_trial

ROOT = Path(__file__).resolve().parents[1]

#: ``--profile engineering`` with a fixed design (certify without tuning).
ENGINEERING = ["--profile", "engineering", "--gains", "0.328,0.439,1.962,0.221"]


def _sound() -> str:
    return vehicle_toml(("Uv", "Ur", "vv", "rr", "Ud"), box="Nuv = [-26.0, -22.0]")


def write_vehicle(folder: Path, name: str, old: str = "", new: str = "") -> Path:
    """The sound vehicle file with its first ``old`` replaced by ``new``."""
    text = _sound()
    if old:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = folder / name
    path.write_text(text)
    return path


def sosmc(tmp_path: Path, *argv: str) -> subprocess.CompletedProcess[str]:
    """``python -m toolbox ARGV --logs tmp_path/logs`` in ``tmp_path`` (this checkout's code)."""
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    )
    return subprocess.run(
        [sys.executable, "-m", "toolbox", *argv, "--logs", str(tmp_path / "logs")],
        cwd=tmp_path, capture_output=True, text=True, env=env, timeout=300,
    )  # fmt: skip


def assert_refused(done: subprocess.CompletedProcess[str], tmp_path: Path, *named: str) -> str:
    """Exit 2, one ``error:`` line naming every one of ``named``, nothing created."""
    lines = done.stderr.splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr
    for text in named:
        assert text in lines[0], (text, lines[0])
    assert "Traceback" not in done.stderr and not done.stdout
    assert not (tmp_path / "logs").exists() and not (tmp_path / "out").exists()
    return lines[0]


def refused_on_loading(path: Path, *named: str) -> str:
    with pytest.raises(ConfigError) as caught:
        load_vehicle(path)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"{path}: ")
    for text in named:
        assert text in message, (text, message)
    return message


def test_the_sound_file_loads(tmp_path: Path) -> None:
    v = load_vehicle(write_vehicle(tmp_path, "v.toml"))
    assert v.structure == "prestero" and v.terms == ("Uv", "Ur", "vv", "rr", "Ud")
    assert v.trials == ("trial",) and v.given == ("m", "Izz") and v.speed_range == (1.0, 2.0)
    assert v.coefficient_box == {"Nuv": (-26.0, -22.0)} and v.servo_box == {"T_delta": (0.09, 0.11)}


def test_a_missing_coefficient_is_named(tmp_path: Path) -> None:
    refused_on_loading(write_vehicle(tmp_path, "v.toml", "Nrr = -94.0", ""), "missing key 'Nrr'")
    remus = resources.files("toolbox.plant.data").joinpath("remus100.toml").read_text()
    (tmp_path / "set.toml").write_text(remus.replace("Nrr = -94.0", ""))
    with pytest.raises(ConfigError, match=r"set\.toml: missing key 'Nrr'"):
        load_coefficients(str(tmp_path / "set.toml"))


# 1. the type and shape of every key
#: (text of the sound file, its replacement, what the message must say)
SHAPES = [
    ('terms = ["Uv", "Ur", "vv", "rr", "Ud"]', "terms = 3",
     "vehicle.terms = 3: expected a list of strings"),
    ('trials = ["trial"]', "trials = 5", "vehicle.trials = 5: expected a list of trial names"),
    ('given = ["m", "Izz"]', "given = 7", "vehicle.given = 7: expected a list of strings"),
    ('terms = ["Uv", "Ur", "vv", "rr", "Ud"]', 'terms = "Uv"', "vehicle.terms = 'Uv'"),
    ('trials = ["trial"]', 'trials = "trial"', "vehicle.trials = 'trial'"),
    ('trials = ["trial"]', 'trials = ["a", "a"]', "vehicle.trials: 'a' is listed twice"),
    ('given = ["m", "Izz"]', 'given = ["mass"]', "vehicle.given: unknown quantity 'mass'"),
    ("format = 1", "format = true", "vehicle.format = True"),
    ("speed_range = [1.0, 2.0]", "speed_range = [true, 2.0]", "vehicle.speed_range"),
    ("[normalised]\n", "[normalised]\nyfoo = 1.0\n", "normalised: unknown parameter 'yfoo'"),
    ("[normalised]\n", "[normalised]\nyUv = nan\n", "normalised.yUv = nan"),
    ("[uncertainty]\nspeed_range = [1.0, 2.0]", "[uncertainty]\nspeed_range = [1.0, 1.8]",
     "uncertainty.speed_range = [1.0, 1.8] differs from vehicle.speed_range"),
    ("time_constant = [0.09, 0.11]", "time_constant = [0.09, 0.11]\nrate = [1.0, 2.0]",
     "uncertainty.servo: unknown servo quantity 'rate' (allowed: time_constant)"),
    ("Nuv = [-26.0, -22.0]", "Nuv = [-inf, inf]", "uncertainty.coefficients.Nuv"),
]  # fmt: skip


@pytest.mark.parametrize(("old", "new", "named"), SHAPES, ids=[n[:40] for _, _, n in SHAPES])
def test_a_key_of_the_wrong_type_or_shape_is_named(
    old: str, new: str, named: str, tmp_path: Path
) -> None:
    refused_on_loading(write_vehicle(tmp_path, "v.toml", old, new), named)


def test_a_vehicle_file_without_coefficients_is_named(tmp_path: Path) -> None:
    path = tmp_path / "v.toml"
    text = _sound()
    path.write_text(text[: text.index("[coefficients]")] + text[text.index("[servo]") :])
    refused_on_loading(path, "coefficients: missing table")


@pytest.mark.parametrize(
    "argv",
    [
        ["compare-model", "{v}", "{trial}", "--no-plots"],
        ["simulate", "--vehicle", "{v}", "--scenario", "setpoint1", "--no-record"],
    ],
    ids=["compare-model", "simulate"],
)
def test_terms_not_a_list_is_exit_2_naming_file_and_key(argv: list[str], tmp_path: Path) -> None:
    v = write_vehicle(tmp_path, "v_terms_int.toml", '["Uv", "Ur", "vv", "rr", "Ud"]', "3")
    trial = write_csv(tmp_path / "trial.csv", motion())
    done = sosmc(tmp_path, *(a.format(v=v.name, trial=trial.name) for a in argv))
    assert_refused(
        done, tmp_path, "v_terms_int.toml: vehicle.terms = 3: expected a list of strings"
    )


# 2. the structure and the terms are the family's
def test_a_structure_outside_the_family_is_refused_with_the_allowed_names(tmp_path: Path) -> None:
    path = write_vehicle(tmp_path, "v.toml", 'structure = "prestero"', 'structure = "bogus"')
    named = ("vehicle.structure = 'bogus'", "linear, linear+U0, prestero", "full")
    refused_on_loading(path, *named)
    done = sosmc(tmp_path, "simulate", "--vehicle", "v.toml", "--scenario", "setpoint1")
    assert_refused(done, tmp_path, "v.toml: vehicle.structure = 'bogus'")


@pytest.mark.parametrize(
    ("terms", "named"),
    [
        ('["bogus"]',
         "vehicle.terms: unknown term 'bogus' (allowed: Uv, Ur, v, r, vv, rr, vr, rv, Ud)"),
        ('["Uv", "Uv", "Ud"]', "vehicle.terms: 'Uv' is listed twice"),
        ('["Uv", 3]', "vehicle.terms = ['Uv', 3]: expected a list of strings"),
    ],
)  # fmt: skip
def test_a_term_outside_the_family_is_refused(terms: str, named: str, tmp_path: Path) -> None:
    path = write_vehicle(tmp_path, "v.toml", '["Uv", "Ur", "vv", "rr", "Ud"]', terms)
    refused_on_loading(path, named)


def test_terms_need_not_be_the_structures(tmp_path: Path) -> None:
    """The documented rule: ``structure`` and ``terms`` are a record, not checked against
    each other; a vehicle built in Python is saved without a structure or terms."""
    path = write_vehicle(tmp_path, "v.toml", '["Uv", "Ur", "vv", "rr", "Ud"]', '["Uv", "Ur", "Ud"]')
    assert load_vehicle(path).terms == ("Uv", "Ur", "Ud")
    v = load_vehicle(path)
    built = replace(v, structure="", terms=(), given=(), trials=(), path="")
    again = load_vehicle(built.save(tmp_path / "built.toml"))
    assert again == replace(built, path=str(tmp_path / "built.toml"))


# 3. an identified interval contains its estimate
def test_an_interval_that_excludes_the_coefficient_is_refused_before_certify(
    tmp_path: Path,
) -> None:
    path = write_vehicle(tmp_path, "v_unc_excl.toml", "Nuv = [-26.0, -22.0]", "Nuv = [100, 200]")
    named = ("uncertainty.coefficients.Nuv = [100.0, 200.0]", "Nuv = -24.0")
    refused_on_loading(path, *named)
    done = sosmc(tmp_path, "certify", *ENGINEERING, "--vehicle", path.name, "--plants", "0")
    assert_refused(done, tmp_path, "v_unc_excl.toml", *named)


@pytest.mark.parametrize(
    ("new", "named"),
    [
        ("time_constant = [0.2, 0.3]",
         "uncertainty.servo.time_constant = [0.2, 0.3] does not contain the servo quantity's "
         "value time_constant = 0.1"),
        ("time_constant = [-1.0, 0.3]", "uncertainty.servo.time_constant = [-1.0, 0.3]"),
    ],
    ids=["outside", "negative"],
)  # fmt: skip
def test_the_servo_interval_contains_the_time_constant(
    new: str, named: str, tmp_path: Path
) -> None:
    path = write_vehicle(tmp_path, "v.toml", "time_constant = [0.09, 0.11]", new)
    refused_on_loading(path, named)


def test_a_normalised_interval_contains_its_estimate(tmp_path: Path) -> None:
    path = write_vehicle(tmp_path, "v.toml", "[normalised]\n", "[normalised]\nyUv = -0.4\n")
    box = "[uncertainty.normalised]\nyUv = [0.1, 0.2]\n"
    path.write_text(path.read_text().replace("[uncertainty.normalised]\n", box))
    refused_on_loading(path, "uncertainty.normalised.yUv = [0.1, 0.2] does not contain", "-0.4")
    path.write_text(path.read_text().replace("yUv = [0.1, 0.2]", "yUv = [-0.5, -0.3]"))
    assert load_vehicle(path).normalised_box == {"yUv": (-0.5, -0.3)}
    path.write_text(path.read_text().replace("yUv = -0.4\n", ""))
    refused_on_loading(path, "uncertainty.normalised: unknown parameter 'yUv'")


# 4. the model's validity is bad input, before the scenarios are fitted
def test_a_flipped_rudder_is_exit_2_before_the_scenarios_are_fitted(tmp_path: Path) -> None:
    path = write_vehicle(tmp_path, "v_flip.toml", "Nuu_delta = -6.15", "Nuu_delta = 6.15")
    refused_on_loading(path, "C3 = -", "must be > 0", "Nuu_delta")
    done = sosmc(tmp_path, "simulate", "--vehicle", path.name, "--scenario", "setpoint1")
    line = assert_refused(done, tmp_path, "v_flip.toml", "C3 = -", "must be > 0")
    assert "cannot fit scenarios" not in line


def test_fitting_scenarios_to_a_flipped_rudder_is_bad_input(tmp_path: Path) -> None:
    """From Python too (a config whose plant is such a set): a ConfigError, not an
    InfeasibleError (exit 3 is for requirements no controller meets on a valid plant)."""
    from toolbox.config import Config
    from toolbox.sim.vehicle_fit import fit_to_vehicle

    remus = resources.files("toolbox.plant.data").joinpath("remus100.toml").read_text()
    (tmp_path / "flip.toml").write_text(remus.replace("Nuu_delta = -6.15", "Nuu_delta = 6.15"))
    cfg = Config()
    cfg = replace(cfg, plant=replace(cfg.plant, coefficients=str(tmp_path / "flip.toml")))
    with pytest.raises(ConfigError, match=r"C3 = -1\.749 must be > 0"):
        fit_to_vehicle(cfg)


# 5. an unknown coefficient of the box: the one line, no "scenarios fitted" before it
def test_an_unknown_box_coefficient_is_the_only_line(tmp_path: Path) -> None:
    path = write_vehicle(tmp_path, "v_unc.toml", "Nuv = [-26.0, -22.0]", "Nfoo = [1.0, 2.0]")
    refused_on_loading(path, "uncertainty.coefficients: unknown coefficient 'Nfoo'", "Nuv")
    done = sosmc(tmp_path, "certify", *ENGINEERING, "--vehicle", path.name, "--plants", "0")
    assert_refused(done, tmp_path, "v_unc.toml", "'Nfoo'")


def test_m_and_izz_are_not_box_coefficients(tmp_path: Path) -> None:
    path = write_vehicle(tmp_path, "v.toml", "Nuv = [-26.0, -22.0]", "m = [30.0, 31.0]")
    message = refused_on_loading(path, "unknown coefficient 'm'")
    assert "Izz," not in message


# 6. a trial outside the vehicle's speed range: compared, and said
def test_compare_model_warns_of_a_trial_outside_the_speed_range(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    narrow = "speed_range = [1.0, 1.5]"
    text = _sound().replace("speed_range = [1.0, 2.0]", narrow)
    (tmp_path / "v_narrow.toml").write_text(text)
    m = motion()
    write_csv(tmp_path / "fast.csv", dict(m, u=np.full(m["t"].size, 2.0)))
    write_csv(tmp_path / "slow.csv", dict(m, u=np.full(m["t"].size, 1.2)))
    vehicle = load_vehicle(tmp_path / "v_narrow.toml")
    trials = [load_trial(tmp_path / "fast.csv"), load_trial(tmp_path / "slow.csv")]
    cmp = compare_model(vehicle, trials)
    said = (
        "trial fast at 2.0 m/s is outside the vehicle's speed range [1.0, 1.5] m/s: "
        "the model is extrapolated"
    )
    assert cmp.warnings == (said,)
    assert cmp.to_dict()["warnings"] == [said] and not cmp.speed_ranges["fast"]["inside"]
    assert compare_model(vehicle, trials[1:]).warnings == ()

    from toolbox.cli import main

    monkeypatch.chdir(tmp_path)  # the command line, in process (the same code as sosmc)
    capsys.readouterr()
    assert main(["compare-model", "v_narrow.toml", "fast.csv", "slow.csv", "--no-plots"]) == 0
    out, err = capsys.readouterr()
    assert err.splitlines() == [f"warning: {said}"]
    assert "fast" in out and "slow" in out
    assert main(["compare-model", "v_narrow.toml", "fast.csv", "--no-plots", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["warnings"] == [said]
    assert not (tmp_path / "logs").exists()
