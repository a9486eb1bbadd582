"""The reference model with rate and acceleration limits: one step for the simulator,
the step API and the exported C; limits held, no overshoot, off = the linear filter."""

from __future__ import annotations

import math
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import toolbox
from toolbox.errors import ConfigError
from toolbox.sim.design import Design
from toolbox.sim.reference_model import ReferenceModel
from toolbox.sim.scenarios import Prefilter, Scenario, command, reference

DT = 0.01
STAIRS = Scenario("s", "staircase", 90.0, levels_deg=(90.0, -30.0), switch_times=(1.0, 45.0))
LIMITED = Prefilter(enabled=True, omega=0.5, zeta=1.0, rate_max_deg_s=4.0, accel_max_deg_s2=3.0)


def test_the_limits_hold_and_the_reference_does_not_overshoot() -> None:
    t = np.arange(int(STAIRS.duration / DT)) * DT
    psi_d, rate, accel = reference(STAIRS, t, LIMITED, DT)
    assert np.abs(rate).max() <= math.radians(4.0) * (1 + 1e-12)
    assert np.abs(accel).max() <= math.radians(3.0) * (1 + 1e-12)
    assert np.isclose(np.abs(rate).max(), math.radians(4.0)), "the rate limit acted"
    np.testing.assert_allclose(np.diff(psi_d) / DT, rate[:-1], atol=math.radians(0.02))
    first = psi_d[t < 45.0]
    assert math.degrees(first.max()) <= 90.0 + 1e-9 and math.degrees(first[-1]) > 89.9
    assert math.degrees(psi_d.min()) >= -30.0 - 1e-9


def test_the_step_api_is_the_simulators_limited_filter_bit_for_bit() -> None:
    t = np.arange(int(STAIRS.duration / DT)) * DT
    expected = np.stack(reference(STAIRS, t, LIMITED, DT))
    ref = ReferenceModel.from_prefilter(LIMITED, DT)
    got = np.array([ref.step(float(u)) for u in command(STAIRS, t)]).T
    np.testing.assert_array_equal(got, expected)


def test_no_limits_are_the_linear_filter_bit_for_bit() -> None:
    t = np.arange(3000) * DT
    off = Prefilter(enabled=True, rate_max_deg_s=math.inf, accel_max_deg_s2=math.inf)
    assert off.limits is None
    a = np.stack(reference(STAIRS, t, off, DT))
    b = np.stack(reference(STAIRS, t, Prefilter(enabled=True), DT))
    np.testing.assert_array_equal(a, b)


def test_bad_limits_are_one_line() -> None:
    with pytest.raises(ConfigError, match=r"simulation.prefilter.rate_max_deg_s = 0.0"):
        Prefilter(rate_max_deg_s=0.0)
    with pytest.raises(ConfigError, match=r"ReferenceModel: accel_max = -1.0"):
        ReferenceModel(accel_max=-1.0)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs a C compiler")
def test_the_exported_c_limits_its_reference_like_the_step_api(tmp_path: Path) -> None:
    from toolbox.export import export_design
    from toolbox.export.native import NativeController, compile_shared

    cfg = toolbox.load_profile("engineering")
    cfg = replace(cfg, simulation=replace(cfg.simulation, prefilter=LIMITED))
    design = Design.from_config(cfg)
    source = export_design(design, tmp_path / "hc", "lim").source
    c = NativeController(compile_shared([source], tmp_path / "lim.so"), "lim")
    ctrl = design.controller()
    rng = np.random.default_rng(3)
    commands = np.repeat(rng.uniform(-2.0, 2.0, 40), 150)
    py = np.array([ctrl.reference(float(u)) for u in commands])
    cc = np.array([c.reference(float(u)) for u in commands])
    np.testing.assert_array_equal(py, cc)
    assert np.abs(py[:, 1]).max() == pytest.approx(math.radians(4.0), rel=1e-12)
