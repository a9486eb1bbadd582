"""The kernel is parametric in the plant: one library for any plant, one plant per
candidate, and the robustness draws on the compiled path."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from toolbox.campaign.robustness import RobustDraw, ensemble_plants, run_draw
from toolbox.campaign.settings import STUDY_BOX
from toolbox.config import Config
from toolbox.config_io import to_dict
from toolbox.control.factory import make_law
from toolbox.errors import ConfigError
from toolbox.plant.coefficients import load_coefficients
from toolbox.sim.compiled import CompiledSimulator, PlantCase, find_compiler, numpy_results
from toolbox.sim.compiled.inputs import TRACE_ONLY_METRICS
from toolbox.sim.compiled.plants import resolve_cases
from toolbox.sim.metrics import METRIC_NAMES
from toolbox.sim.setup import ClosedLoop, build_closed_loop

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
SCENARIOS = ("setpoint1", "setpoint4")
GAINS = np.array([[0.5, 0.5, 1.5, 1.0], [1.2, 2.0, 2.5, 0.6], [0.3, 0.2, 0.8, 2.0]])


def _loop(**plant: Any) -> ClosedLoop:
    cfg = Config()
    return build_closed_loop(replace(cfg, plant=replace(cfg.plant, **plant)), "sosmc", SCENARIOS)


def _assert_agree(fast: list, ref: list) -> None:
    for f, r in zip(fast, ref, strict=True):
        np.testing.assert_array_equal(f.diverged, r.diverged)
        np.testing.assert_allclose(f.final_state, r.final_state, rtol=1e-9, atol=1e-9)
        for name in METRIC_NAMES:
            if name not in TRACE_ONLY_METRICS:
                np.testing.assert_allclose(
                    f.metrics[name], r.metrics[name], rtol=1e-9, atol=1e-9, err_msg=name
                )


@needs_cc
def test_two_plants_share_one_kernel(tmp_path: Path) -> None:
    a = _loop()
    b = _loop(speed=1.1, coefficients="nomoto_stable", rudder_time_constant=0.2)
    first = CompiledSimulator(a, tmp_path).run(GAINS)
    second = CompiledSimulator(b, tmp_path).run(GAINS)
    assert len(list(tmp_path.glob("*.so"))) == 1
    _assert_agree(second, numpy_results(b, GAINS))
    assert not np.allclose(first[0].metrics["rmse_deg"], second[0].metrics["rmse_deg"])


@needs_cc
def test_rate_limit_and_current_are_structure(tmp_path: Path) -> None:
    CompiledSimulator(_loop(), tmp_path).run(GAINS[:1])
    CompiledSimulator(_loop(rudder_rate_max_deg_s=20.0), tmp_path).run(GAINS[:1])
    CompiledSimulator(_loop(rudder_rate_max_deg_s=30.0), tmp_path).run(GAINS[:1])
    CompiledSimulator(_loop(current_speed=0.3), tmp_path).run(GAINS[:1])
    assert len(list(tmp_path.glob("*.so"))) == 3


@pytest.fixture(scope="module")
def ensemble() -> tuple[ClosedLoop, list[PlantCase], np.ndarray]:
    """The default loop, six drawn plants and gains for each."""
    loop = _loop()
    plants = ensemble_plants(loop.config, 6, seed=4)
    return loop, plants, np.vstack([GAINS, GAINS])


@needs_cc
def test_a_plant_per_candidate_agrees_with_numpy(ensemble: tuple, tmp_path: Path) -> None:
    loop, plants, gains = ensemble
    assert len({c.model.speed for c in plants}) == len(plants)
    assert len({c.law.nominal.C3h for c in plants}) == len(plants)  # type: ignore[union-attr]
    fast = CompiledSimulator(loop, tmp_path).run(gains, plants=plants)
    with np.errstate(all="ignore"):
        _assert_agree(fast, numpy_results(loop, gains, plants=plants))


@needs_cc
def test_each_candidate_runs_on_its_own_plant(ensemble: tuple, tmp_path: Path) -> None:
    """Candidate i of a mixed batch equals a run of plant i alone, bit for bit."""
    loop, plants, gains = ensemble
    mixed = CompiledSimulator(loop, tmp_path).run(gains, plants=plants)
    for i in (0, 3, 5):
        case = replace(plants[i], disturbance_scale=1.0)
        alone_loop = replace(loop, model=case.model, law=case.law)
        alone = CompiledSimulator(alone_loop, tmp_path).run(gains[i : i + 1])
        batch = CompiledSimulator(loop, tmp_path).run(
            gains, plants=[*plants[:i], case, *plants[i + 1 :]]
        )
        for res, one in zip(batch, alone, strict=True):
            assert res.metrics["rmse_deg"][i] == one.metrics["rmse_deg"][0]
            np.testing.assert_array_equal(res.final_state[i], one.final_state[0])
    assert len(list(tmp_path.glob("*.so"))) == 1
    assert not np.allclose(mixed[0].metrics["rmse_deg"], mixed[0].metrics["rmse_deg"][0])


@needs_cc
def test_nominal_cases_are_the_nominal_run(tmp_path: Path) -> None:
    loop = _loop()
    sim = CompiledSimulator(loop, tmp_path)
    same = sim.run(GAINS, plants=[PlantCase(loop.model)] * len(GAINS))
    for a, b in zip(same, sim.run(GAINS), strict=True):
        np.testing.assert_array_equal(a.metrics["rmse_deg"], b.metrics["rmse_deg"])


@needs_cc
def test_mixed_structures_in_one_batch(tmp_path: Path) -> None:
    loop = _loop()
    limited = _loop(rudder_rate_max_deg_s=20.0, current_speed=0.3).model
    plants = [PlantCase(loop.model), PlantCase(limited), PlantCase(loop.model, None, 0.5)]
    fast = CompiledSimulator(loop, tmp_path).run(GAINS, plants=plants)
    _assert_agree(fast, numpy_results(loop, GAINS, plants=plants))


def test_plant_cases_are_checked() -> None:
    loop = _loop()
    with pytest.raises(ConfigError, match="one per candidate"):
        resolve_cases(loop.law, loop.model, [PlantCase(loop.model)], 2)
    other = make_law(replace(loop.config.controller, rate_hz=50.0), loop.model, "sosmc")
    with pytest.raises(ConfigError, match="structure"):
        resolve_cases(loop.law, loop.model, [PlantCase(loop.model, other)], 1)
    coarse = replace(loop.model, coefficients=load_coefficients("nomoto_stable"))
    assert resolve_cases(loop.law, loop.model, [PlantCase(coarse)], 1)[0].law is loop.law


@needs_cc
def test_robustness_draw_compiled_equals_numpy() -> None:
    cfg = Config()
    cfg = replace(cfg, simulation=replace(cfg.simulation, scenarios=SCENARIOS))
    controllers = (("a", tuple(GAINS[0])), ("b", tuple(GAINS[1])))
    draw = RobustDraw(2, STUDY_BOX, 2.0, controllers, "test")
    fast = run_draw(draw, to_dict(cfg), "compiled")
    slow = run_draw(draw, to_dict(cfg), "numpy")
    assert fast.keys() == slow.keys()
    for label, _ in controllers:
        f, s = fast[label], slow[label]
        np.testing.assert_allclose(f["rmse_deg"], s["rmse_deg"], rtol=1e-9, atol=0)
        assert (f["diverged"], f["success"]) == (s["diverged"], s["success"])
        assert f["Phi"] == s["Phi"]
