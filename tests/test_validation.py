"""toolbox.validate: the protocol, agreement with simulate, a foreign plant, bad plants."""

from __future__ import annotations

import math
import re
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import toolbox
from toolbox.config import Config
from toolbox.errors import ConfigError, PlantError
from toolbox.profiles import load_profile
from toolbox.sim.scenarios import Prefilter, Scenario
from toolbox.validation import NlsysPlant, PlantOutput, PlantStart, ToolboxPlant, validate
from toolbox.validation.loader import load_plant
from toolbox.validation.runner import Unwrap

ROOT = Path(__file__).resolve().parents[1]
SIX_DOF = f"{ROOT / 'experiments' / 'plants' / 'remus100_6dof.py'}:make_plant"
#: The engineering profile's seed-0 design (README, docs/tuning.md).
DESIGN = {"lam": 0.328, "mu1": 0.439, "mu2": 1.962, "wt": 0.221}


def short_config(
    profile: str = "engineering", duration: float = 14.0, command: float = 10.0, **sim: Any
) -> Config:
    """A profile with one short step scenario (fast tests)."""
    cfg = load_profile(profile)
    step = Scenario("short", duration=duration, command_deg=command)
    return replace(
        cfg, simulation=replace(cfg.simulation, custom=(step,), scenarios=("short",), **sim)
    )


@pytest.mark.parametrize(
    ("profile", "law", "prefilter", "rate_hz"),
    [
        ("engineering", "sosmc", False, 100.0),
        ("paper", "sosmc", True, 50.0),
        ("engineering", "sosmc", False, 25.0),
        ("engineering", "pid", False, 100.0),
        ("paper", "fosmc", False, 100.0),
    ],
)
def test_the_toolbox_plant_through_the_protocol_reproduces_simulate_bit_for_bit(
    profile: str, law: str, prefilter: bool, rate_hz: float
) -> None:
    cfg = short_config(profile, prefilter=Prefilter(enabled=prefilter))
    cfg = replace(cfg, controller=replace(cfg.controller, rate_hz=rate_hz, kind=law))
    gains = list(DESIGN.values()) if law == "sosmc" else None
    sim = toolbox.simulate(cfg, gains=gains)
    res = validate(
        ToolboxPlant.from_config(cfg), None if gains is None else DESIGN, cfg, need="model"
    )
    got, want = res.to_dict(), sim.to_dict()
    for a, b in zip(got["scenarios"], want["scenarios"], strict=True):
        assert a.keys() == b.keys()
        for key, value in b.items():
            assert a[key] == value or (math.isnan(a[key]) and math.isnan(value)), key
    assert got["requirements"] == want["requirements"]
    assert got["deployable"] == want["deployable"]
    for a, b in zip(res.trajectories, sim.trajectories, strict=True):
        for name, trace in b.traces.items():
            np.testing.assert_array_equal(a.traces[name], trace, err_msg=name)


def test_the_holding_need_from_the_data_gives_simulates_verdicts() -> None:
    cfg = short_config(duration=24.0)
    sim = toolbox.simulate(cfg, gains=list(DESIGN.values()))
    res = validate(ToolboxPlant.from_config(cfg), DESIGN, cfg)
    assert res.holding_need == "data (harmonic)"
    row, ref = res.rows[0], sim.rows[0]
    assert row["holding_rudder_p2p_deg"] == pytest.approx(ref["holding_rudder_p2p_deg"], rel=0.1)
    assert res.to_dict()["deployable"] == sim.to_dict()["deployable"]


def test_a_python_control_system_validates_like_the_toolbox_plant() -> None:
    from toolbox.plant.model import SwayYawModel
    from toolbox.plant.nomoto import plant_nlsys

    cfg = short_config()
    plant = NlsysPlant(plant_nlsys(SwayYawModel.from_settings(cfg.plant)), name="nlsys")
    res = validate(plant, DESIGN, cfg, need="model")
    sim = toolbox.simulate(cfg, gains=list(DESIGN.values()))
    # the same equations and integrator; only the plant's running clock rounds differently
    np.testing.assert_allclose(
        res.trajectories[0].traces["psi"], sim.trajectories[0].traces["psi"], atol=1e-12
    )
    for key, value in sim.rows[0].items():
        if isinstance(value, float):
            assert res.rows[0][key] == pytest.approx(value, rel=1e-9, abs=1e-9), key
    assert res.deployable == sim.to_dict()["deployable"]
    with pytest.raises(ConfigError, match=r"no input 'rudder' \(inputs: delta_c, d\)"):
        NlsysPlant(plant.sys, command="rudder")
    bare = NlsysPlant(plant.sys, disturbance=None)
    with pytest.raises(ConfigError, match="no set_disturbance"):
        validate(bare, DESIGN, cfg)


@pytest.fixture(scope="module")
def six_dof() -> Any:
    return load_plant(SIX_DOF)


def test_a_foreign_six_dof_plant_runs_the_design_and_is_measured(six_dof: Any) -> None:
    cfg = short_config(duration=20.0, command=20.0)
    res = validate(six_dof, DESIGN, cfg)
    d = res.to_dict()
    assert d["plant"] == "remus100-6dof" and d["rudder_signal"] == "fin"
    assert d["inputs"] == {"disturbance": True, "current": False}
    row = d["scenarios"][0]
    assert not row["diverged"] and 0 < row["rise_time_s"] < 20
    assert abs(row["final_error_deg"]) < 1.0, "the design reaches the set point"
    delta = res.trajectories[0].traces["delta"][0]
    assert np.abs(delta).max() <= math.radians(15.0) + 1e-12, "the plant's own servo limits"
    rate = np.abs(np.diff(delta)) / cfg.simulation.dt
    assert rate.max() <= math.radians(20.0) * (1 + 1e-9)
    frame = res.to_frame()
    assert list(frame.index) == ["short"] and "overshoot_pct" in frame
    # the foreign plant is not the toolbox's: it turns slower than Prestero's model
    sim = toolbox.simulate(cfg, gains=list(DESIGN.values()))
    assert row["rise_time_s"] > 1.2 * sim.rows[0]["rise_time_s"]


def test_a_current_reaches_a_plant_that_takes_one(six_dof: Any) -> None:
    cfg = short_config(duration=12.0)
    cfg = replace(cfg, plant=replace(cfg.plant, current_speed=0.3, current_direction_deg=90.0))
    res = validate(six_dof, DESIGN, cfg, disturbance=False)
    assert res.inputs == {"disturbance": False, "current": True}
    assert res.holding_need == "data (harmonic)"


class Minimal:
    """A plant with the three required methods only: Nomoto yaw, no fin angle reported."""

    def reset(self, start: PlantStart) -> None:
        self.psi, self.r = start.psi, start.r

    def advance(self, dt: float, delta_c: float) -> None:
        delta = min(max(delta_c, -0.26), 0.26)
        self.r += dt * (0.82 * delta - self.r) / 1.0
        self.psi += dt * self.r

    def output(self) -> PlantOutput:
        return PlantOutput(psi=self.psi, r=self.r, beta=0.0)


def test_a_plant_without_a_fin_angle_is_measured_on_the_command() -> None:
    cfg = short_config("paper")
    res = validate(Minimal(), None, cfg, disturbance=False)
    assert res.rudder_signal == "command"
    tr = res.trajectories[0]
    assert np.isnan(tr.traces["delta"]).all()
    assert res.rows[0]["rudder_tv_deg"] > 0


def test_a_missing_method_is_one_line_naming_it() -> None:
    class NoAdvance:
        def reset(self, start: PlantStart) -> None: ...

        def output(self) -> PlantOutput:
            return PlantOutput(0.0, 0.0, 0.0)

    with pytest.raises(
        ConfigError, match=r"^plant NoAdvance: missing method advance\(dt, delta_c\) "
    ):
        validate(NoAdvance(), None, short_config())


def test_inputs_the_plant_cannot_take_are_refused_before_any_run() -> None:
    with pytest.raises(ConfigError, match=r"no set_disturbance.*disturbance=False"):
        validate(Minimal(), None, short_config("paper"))
    cfg = short_config("paper")
    cfg = replace(cfg, plant=replace(cfg.plant, current_speed=0.2))
    with pytest.raises(ConfigError, match=r"no set_current\(speed, direction\)"):
        validate(Minimal(), None, cfg, disturbance=False)


def test_a_plant_that_raises_or_breaks_the_protocol_is_one_line() -> None:
    class Raises(Minimal):
        def advance(self, dt: float, delta_c: float) -> None:
            raise RuntimeError("solver failed")

    class NoSway(Minimal):
        def output(self) -> PlantOutput:
            return PlantOutput(psi=self.psi, r=self.r)

    class Text(Minimal):
        def output(self) -> dict[str, Any]:
            return {"psi": "north", "r": 0.0, "v": 0.0}

    cfg = short_config("paper")
    with pytest.raises(PlantError, match=r"^plant Raises: advance\(\) raised RuntimeError: solver"):
        validate(Raises(), None, cfg, disturbance=False)
    with pytest.raises(ConfigError, match=r"output\(\) has neither v nor beta"):
        validate(NoSway(), None, cfg, disturbance=False)
    with pytest.raises(ConfigError, match="psi = 'north' is not a real number"):
        validate(Text(), None, cfg, disturbance=False)


def test_a_diverging_plant_is_flagged_and_not_deployable() -> None:
    class Unstable(Minimal):
        def advance(self, dt: float, delta_c: float) -> None:
            self.r = 2.0 * self.r + 0.1
            self.psi += dt * self.r

    res = validate(Unstable(), None, short_config("paper"), disturbance=False)
    assert res.rows[0]["diverged"] and not res.deployable
    assert np.isnan(res.trajectories[0].traces["psi"][0, -1])


def test_bad_design_inputs_are_one_line() -> None:
    plant = ToolboxPlant.from_config(Config())
    with pytest.raises(ConfigError, match="sosmc takes 4 gains"):
        validate(plant, [0.1, 0.2], "paper")
    with pytest.raises(ConfigError, match="need = 'guess'"):
        validate(plant, None, "paper", need="guess")
    with pytest.raises(ConfigError, match="method = 'median'"):
        validate(plant, None, "paper", need_method="median")
    res = toolbox.simulate(short_config("paper"))
    with pytest.raises(ConfigError, match="carries its own config; drop profile"):
        validate(plant, res, "paper")


def test_unwrap_makes_a_compass_heading_continuous_and_leaves_a_continuous_one_alone() -> None:
    psi = np.linspace(0.0, 12.0, 500)
    wrapped = (psi + math.pi) % (2 * math.pi) - math.pi
    unwrap = Unwrap()
    np.testing.assert_allclose([unwrap(float(v)) for v in wrapped], psi, atol=1e-12)
    same = Unwrap()
    assert [same(float(v)) for v in psi[:200]] == psi[:200].tolist()


def test_the_docs_smallest_plant_runs_as_written() -> None:
    text = (ROOT / "docs" / "validation.md").read_text()
    example = next(b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "class Nomoto" in b)
    ns: dict[str, Any] = {}
    exec(compile(example, "validation.md", "exec"), ns)
    res = ns["res"]
    assert res.rudder_signal == "command" and abs(res.rows[0]["final_error_deg"]) < 0.5
