"""Damaged vehicle files: every key is checked when the file is loaded.

Each fault is a :class:`~toolbox.errors.ConfigError` from
:func:`~toolbox.identification.vehicle.load_vehicle` and, from the commands, exit
2 with one ``error:`` line naming the file and the culprit, before anything is
fitted, simulated or written (no ``--logs`` folder).
"""

from __future__ import annotations

import os
import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest

from toolbox.errors import ConfigError
from toolbox.identification.vehicle import load_vehicle
from toolbox.plant.coefficients import load_coefficients

ROOT = Path(__file__).resolve().parents[1]

#: A sound vehicle file (the layout ``sosmc identify --out`` writes) around REMUS 100.
VEHICLE = """[vehicle]
format = 1
structure = "prestero"
terms = ["Uv", "Ur", "vv", "rr", "Ud"]
trials = ["trial"]
speed_range = [1.0, 2.0]
level = 0.95
given = ["m", "Izz"]

[coefficients]
{coefficients}

[servo]
time_constant = 0.1
rate_max_deg_s = inf
rudder_max_deg = 15.0

[normalised]

[uncertainty]
speed_range = [1.0, 2.0]

[uncertainty.coefficients]
Nuv = [-26.0, -22.0]

[uncertainty.normalised]

[uncertainty.servo]
time_constant = [0.09, 0.11]
"""

#: ``--profile engineering`` with a fixed design (certify without tuning).
ENGINEERING = ["--profile", "engineering", "--gains", "0.328,0.439,1.962,0.221"]


def _sound() -> str:
    remus = resources.files("toolbox.plant.data").joinpath("remus100.toml").read_text()
    table = "\n".join(line for line in remus.splitlines() if line and not line.startswith("#"))
    return VEHICLE.format(coefficients=table)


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
