"""Bad inputs of validate, export and manoeuvre: one line naming the culprit, nothing made.

- a plant whose outputs make the controller hold its command (the step API's fault
  flags) is reported per scenario and fails the verdict; one that makes it hold on
  every sample is a one-line ``PlantError``;
- a boolean argument of ``validate`` and ``export_design`` is a bool, nothing else;
- ``sosmc export`` refuses an ``--out`` folder that is not empty unless ``--force``,
  which replaces the export's own files only;
- a turn's, pull-out's or multisine's rudder is one the fin gets.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

import toolbox
from toolbox.config import Config
from toolbox.errors import ConfigError, PlantError
from toolbox.profiles import load_profile
from toolbox.sim.scenarios import Scenario

ROOT = Path(__file__).resolve().parents[1]
GAINS = "0.328,0.439,1.962,0.221"
ENG = ["--profile", "engineering", "--gains", GAINS]
#: The plant protocol (docs/validation.md): first-order yaw, rudder +-15 deg; ``bad``
#: replaces outputs on the plant steps ``steps`` (every step when ``None``).
PLANT = """
class Yaw:
    def __init__(self, bad=None, steps=None):
        self.bad, self.steps = bad, steps
        self.resets = 0

    def reset(self, start):
        self.psi, self.r, self.u, self.k = 0.0, 0.0, start.u, 0
        self.resets += 1

    def set_disturbance(self, d):
        self.d = d

    def advance(self, dt, delta_c):
        delta = max(-0.26, min(0.26, delta_c))
        self.r += dt * (0.82 * delta - self.r)
        self.psi += dt * self.r
        self.k += 1

    def output(self):
        out = {"psi": self.psi, "r": self.r, "beta": 0.0, "u": self.u}
        if self.bad is not None and (self.steps is None or self.k in self.steps):
            out.update(self.bad)
        return out


def good():
    return Yaw()


def huge_psi():
    return Yaw({"psi": 1e9})


def reversing():
    return Yaw({"u": -1.5})


def speed_dropout():
    return Yaw({"u": -1.0}, range(200, 250))
"""
#: One short step (the engineering profile's controller at 100 Hz, dt 0.01 s).
CONFIG = """
[simulation]
scenarios = ["short"]
[[simulation.custom]]
name = "short"
duration = 4.0
command_deg = 10.0
"""


def plants() -> dict[str, Any]:
    namespace: dict[str, Any] = {}
    exec(compile(PLANT, "plants.py", "exec"), namespace)
    return namespace


def short_config() -> Config:
    cfg = load_profile("engineering")
    step = Scenario("short", duration=4.0, command_deg=10.0)
    return replace(cfg, simulation=replace(cfg.simulation, custom=(step,), scenarios=("short",)))


def sosmc(tmp_path: Path, *argv: str) -> subprocess.CompletedProcess[str]:
    """``sosmc argv`` in a fresh interpreter (this checkout's toolbox), in ``tmp_path``."""
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)
    return subprocess.run(
        [sys.executable, "-m", "toolbox", *argv, "--logs", str(tmp_path / "logs")],
        cwd=tmp_path, capture_output=True, text=True, check=False,
        env={**os.environ, "PYTHONPATH": path},
    )  # fmt: skip


def one_line_error(done: subprocess.CompletedProcess[str]) -> str:
    """The stderr of a refused command: exit 2, nothing on stdout, exactly one line."""
    assert done.returncode == 2, (done.returncode, done.stdout, done.stderr)
    assert done.stdout == "" and done.stderr.count("\n") == 1, done.stderr
    return done.stderr


@pytest.fixture()
def plant_files(tmp_path: Path) -> tuple[Path, Path]:
    (tmp_path / "plants.py").write_text(PLANT)
    (tmp_path / "short.toml").write_text(CONFIG)
    return tmp_path / "plants.py", tmp_path / "short.toml"


# --- 1. the controller's held samples ------------------------------------------------


def test_held_samples_are_counted_named_and_fail_the_verdict(tmp_path: Path) -> None:
    cfg = short_config()
    ok = toolbox.validate(plants()["good"](), None, cfg)
    res = toolbox.validate(plants()["speed_dropout"](), None, cfg)
    (held,), (good,) = res.faults, ok.faults
    hold = cfg.hold
    expected = sum(1 for k in range(200, 250) if k % hold == 0)
    assert good.held == 0 and ok.held_samples == 0
    assert held.samples == good.samples == round(4.0 / cfg.simulation.dt / hold)
    assert held.held == expected == res.held_samples and held.inputs == {"speed": expected}
    assert held.first["speed"] == (pytest.approx(2.0), -1.0)
    assert not res.deployable
    d = res.to_dict()
    assert d["held_samples"] == expected and d["faults"][0]["inputs"] == {"speed": expected}
    assert d["scenarios"][0]["requirements_met"] is False and d["deployable"] is False
    reason = (
        f"the controller held its command on {expected} of {held.samples} samples: bad speed "
        "from the plant (-1 m/s, outside [0.001, 10] m/s) from t = 2 s (short)"
    )
    assert d["deployable_reasons"][-1] == reason
    assert list(res.to_frame()["held_samples"]) == [expected]
    # a good plant's result only gains the new keys
    assert ok.to_dict()["faults"] == [good.to_dict()] and ok.to_dict()["held_samples"] == 0


@pytest.mark.parametrize(
    ("factory", "culprit"),
    [
        ("huge_psi", "bad psi from the plant (1e+09 rad, outside [-1e+06, 1e+06] rad)"),
        ("reversing", "bad speed from the plant (-1.5 m/s, outside [0.001, 10] m/s)"),
    ],
)
def test_a_plant_held_on_every_sample_is_one_line(factory: str, culprit: str) -> None:
    with pytest.raises(PlantError) as err:
        toolbox.validate(plants()[factory](), None, short_config(), name=factory)
    text = str(err.value)
    assert text.startswith(f"plant {factory}: the controller held its command on every sample")
    assert "of short (400 of 400)" in text and culprit in text and "\n" not in text


def test_the_command_line_refuses_a_plant_held_on_every_sample(
    tmp_path: Path, plant_files: tuple[Path, Path]
) -> None:
    plant, cfg = plant_files
    for factory, culprit in (("huge_psi", "bad psi"), ("reversing", "bad speed")):
        err = one_line_error(
            sosmc(tmp_path, "validate", "--plant", f"{plant}:{factory}", *ENG, "--config", str(cfg))
        )
        assert f"plant {plant}:{factory}: the controller held its command" in err
        assert culprit in err
        assert not (tmp_path / "logs").exists(), "nothing recorded"


def test_the_command_line_reports_held_samples(
    tmp_path: Path, plant_files: tuple[Path, Path]
) -> None:
    plant, cfg = plant_files
    args = ["validate", "--plant", f"{plant}:speed_dropout", *ENG, "--config", str(cfg)]
    done = sosmc(tmp_path, *args, "--json", "--no-record")
    assert done.returncode == 0, done.stderr
    rep = json.loads(done.stdout)
    assert rep["held_samples"] == 50 and rep["faults"][0]["inputs"] == {"speed": 50}
    assert not rep["deployable"] and not rep["scenarios"][0]["requirements_met"]
    assert "held its command on 50 of 400 samples" in rep["deployable_reasons"][-1]
    done = sosmc(tmp_path, *args, "--no-record", "--strict")
    assert done.returncode == 1 and "NOT deployable" in done.stdout
    assert "held its command on 50 of 400 samples: bad speed" in done.stdout
    assert done.stdout.splitlines()[2].split()[-1] == "held"


# --- 2. booleans are bools -------------------------------------------------------------


@pytest.mark.parametrize("value", ["no", "false", 0, 1, None, "True"])
def test_validate_takes_a_real_bool_for_disturbance(value: Any, tmp_path: Path) -> None:
    plant = plants()["good"]()
    with pytest.raises(ConfigError) as err:
        toolbox.validate(plant, None, "engineering", disturbance=value, logs=tmp_path / "logs")
    assert str(err.value) == f"validate: disturbance = {value!r} must be True or False"
    assert plant.resets == 0, "nothing simulated"
    assert list(tmp_path.iterdir()) == [], "nothing created"


# --- 3. an export never overwrites what it did not write ---------------------------------


def entries(folder: Path) -> dict[str, str]:
    """Every entry of ``folder`` and its text ("<folder>" for a folder)."""
    return {p.name: "<folder>" if p.is_dir() else p.read_text() for p in folder.iterdir()}


def test_export_refuses_a_folder_that_is_not_empty(tmp_path: Path) -> None:
    out = tmp_path / "d"
    out.mkdir()
    (out / "hc.h").write_text("/* hand-written */\n")
    (out / "notes.txt").write_text("someone else's\n")
    before = entries(out)
    err = one_line_error(sosmc(tmp_path, "export", *ENG, "--out", "d"))
    assert err == (
        "error: --out d: exists and is not empty (2 entries: hc.h, notes.txt); choose a new "
        "or empty folder, or give --force to replace the export's files (hc.h, hc.c, "
        "README.md) and leave the rest\n"
    )
    assert entries(out) == before, "nothing written"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"], "nothing created"


def test_force_replaces_a_previous_export_and_leaves_the_rest(tmp_path: Path) -> None:
    out = tmp_path / "d"
    assert sosmc(tmp_path, "export", *ENG, "--out", "d").returncode == 0
    exported = entries(out)
    assert sorted(exported) == ["README.md", "hc.c", "hc.h"]
    (out / "hc.h").write_text("/* edited by hand */\n")
    (out / "notes.txt").write_text("kept\n")
    err = one_line_error(sosmc(tmp_path, "export", *ENG, "--out", "d"))
    assert "--out d: exists and is not empty (4 entries: README.md, hc.c, hc.h, ...)" in err
    assert (out / "hc.h").read_text() == "/* edited by hand */\n"
    done = sosmc(tmp_path, "export", *ENG, "--out", "d", "--force")
    assert done.returncode == 0, done.stderr
    assert entries(out) == {**exported, "notes.txt": "kept\n"}


def test_force_refuses_an_export_name_taken_by_a_folder(tmp_path: Path) -> None:
    out = tmp_path / "d"
    (out / "README.md").mkdir(parents=True)
    err = one_line_error(sosmc(tmp_path, "export", *ENG, "--out", "d", "--force"))
    assert err == "error: --out d: README.md is a folder, not a file\n"
    assert entries(out) == {"README.md": "<folder>"}


def test_export_design_refuses_a_folder_that_is_not_empty(tmp_path: Path) -> None:
    from toolbox.export import export_design
    from toolbox.sim.design import Design

    design = Design.from_config(load_profile("engineering"), [0.328, 0.439, 1.962, 0.221])
    out = tmp_path / "d"
    out.mkdir()
    (out / "hc.h").write_text("/* hand-written */\n")
    with pytest.raises(
        ConfigError, match=r"^export: out .*/d: exists and is not empty \(1 entry: hc\.h\)"
    ):
        export_design(design, out)
    with pytest.raises(ConfigError, match="pass force=True to replace the export's files"):
        export_design(design, out, "hc", None)
    assert entries(out) == {"hc.h": "/* hand-written */\n"}
    odd = tmp_path / "odd"
    (odd / "a\nb").mkdir(parents=True)
    with pytest.raises(ConfigError) as err:
        export_design(design, odd)
    assert "(1 entry: 'a\\nb')" in str(err.value) and "\n" not in str(err.value)
    for value in ("yes", 1, None):
        with pytest.raises(ConfigError) as err:
            export_design(design, tmp_path / "new", force=value)  # type: ignore[arg-type]
        assert str(err.value) == f"export_design: force = {value!r} must be True or False"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d", "odd"], "nothing created"
    result = export_design(design, out, force=True)
    assert result.header.read_text().startswith("/*") and "hand-written" not in entries(out)["hc.h"]
    assert sorted(entries(out)) == ["README.md", "hc.c", "hc.h"]


# --- 4. a manoeuvre's rudder is the rudder it runs ---------------------------------------


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["turn", "--rudder", "30"], "--rudder 30: beyond the rudder limit"),
        (["turn", "--rudder", "-15.5"], "--rudder -15.5: beyond the rudder limit"),
        (["pullout", "--rudder", "16", "--hold", "10"], "--rudder 16: beyond the rudder limit"),
        (["multisine", "--rudder", "20"], "--rudder 20: beyond the rudder limit"),
    ],
)
def test_a_rudder_beyond_the_limit_is_refused(
    argv: list[str], message: str, tmp_path: Path
) -> None:
    err = one_line_error(sosmc(tmp_path, "manoeuvre", *argv, "--duration", "20"))
    assert message in err
    assert f"(allowed for a {argv[0]}: 0 < |rudder| <= 15 deg)" in err
    assert list(tmp_path.iterdir()) == [], "nothing created"


def test_the_limit_is_the_plants_when_smaller(tmp_path: Path) -> None:
    (tmp_path / "r10.toml").write_text("[plant]\nrudder_max_deg = 10.0\n")
    err = one_line_error(sosmc(tmp_path, "manoeuvre", "turn", "--config", "r10.toml"))
    assert err == (
        "error: --rudder 15 (the turn's default): beyond the rudder limit, which the command "
        "never exceeds (allowed for a turn: 0 < |rudder| <= 10 deg)\n"
    )
    assert not (tmp_path / "logs").exists()
    done = sosmc(tmp_path, "manoeuvre", "turn", "--config", "r10.toml", "--rudder", "10",
                 "--duration", "1", "--json")  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["scenario"] == "turn10"


def test_check_rudder_is_the_commands_rule() -> None:
    from toolbox.plant.model import SwayYawModel
    from toolbox.trials.manoeuvres import Manoeuvre, check_rudder

    model = SwayYawModel.from_settings(load_profile("engineering").plant)
    with pytest.raises(ConfigError, match=r"^rudder_deg: beyond .*turn: 0 < \|rudder\| <= 15 deg"):
        check_rudder(Manoeuvre("turn", rudder_deg=30.0), model)
    check_rudder(Manoeuvre("turn", rudder_deg=-15.0), model)
    check_rudder(Manoeuvre("zigzag", rudder_deg=20.0), model)  # a zig-zag a/b: requested
