"""The uncertain plant set: reproducible draws inside the box, ranges, bad ranges refused."""

from __future__ import annotations

import numpy as np
import pytest

from toolbox.campaign.robustness import RobustDraw, run_draw
from toolbox.campaign.settings import STUDY_BOX
from toolbox.config import config_from_dict
from toolbox.config_io import to_dict
from toolbox.errors import ConfigError
from toolbox.plant.coefficients import load_coefficients
from toolbox.plant.uncertainty import HYDRO, RUDDER, PlantUncertainty


def test_draws_are_reproducible_and_inside_the_box() -> None:
    coef, box = load_coefficients("remus100"), PlantUncertainty()
    ranges = box.coefficient_ranges(coef)
    for seed in range(20):
        a = box.draw(coef, np.random.default_rng(seed))
        assert a == box.draw(coef, np.random.default_rng(seed))
        assert 1.0 <= a.speed <= 2.0 and 0.0 <= a.disturbance_scale <= 2.0
        for name, (low, high) in ranges.items():
            assert low <= getattr(a.coefficients, name) <= high, name
        ratio = [getattr(a.coefficients, n) / getattr(coef, n) for n in RUDDER]
        assert ratio[0] == pytest.approx(ratio[1], rel=1e-15) and 0.5 <= ratio[0] <= 1.5
        assert a.coefficients.m == coef.m and a.coefficients.Izz == coef.Izz


def test_point_box_is_the_nominal_plant() -> None:
    coef = load_coefficients("remus100")
    box = PlantUncertainty((1.0, 1.0), (1.0, 1.0), (1.5, 1.5), (1.0, 1.0))
    draw = box.draw(coef, np.random.default_rng(0))
    assert box.is_nominal and draw.coefficients == coef and draw.speed == 1.5
    assert all(low == high for low, high in box.coefficient_ranges(coef).values())
    assert len(HYDRO) == 12


@pytest.mark.parametrize(
    "section",
    [
        {"speed_range": [2.0, 1.0]},
        {"coef_scale": [0.0, 1.0]},
        {"rudder_scale": [1.0]},
        {"disturbance_scale": [-1.0, 1.0]},
        {"speed_range": [1.0, float("inf")]},
        {"speed_range": [1.0, 20.0]},
        {"spread": 0.3},
        {"rudder_factor": "both"},
    ],
)
def test_bad_ranges_are_refused(section: dict) -> None:
    with pytest.raises(ConfigError, match="uncertainty"):
        config_from_dict({"uncertainty": section})


def test_each_rudder_coefficient_has_its_own_factor_drawn_after_the_hydrodynamic_ones() -> None:
    """``rudder_factor = "each"``: the draw of the campaign's robustness study, every
    coefficient but m and Izz scaled independently, in field order, from one stream."""
    coef = load_coefficients("remus100")
    for seed in range(10):
        a = STUDY_BOX.draw(coef, np.random.default_rng(seed))
        rng = np.random.default_rng(seed)
        speed, scale = rng.uniform(1.0, 2.0), rng.uniform(0.0, 2.0)
        factors = rng.uniform(0.7, 1.3, len(HYDRO) + len(RUDDER))
        assert (a.speed, a.disturbance_scale) == (speed, scale)
        for name, k in zip((*HYDRO, *RUDDER), factors, strict=True):
            assert getattr(a.coefficients, name) == getattr(coef, name) * k, name
        ratio = [getattr(a.coefficients, n) / getattr(coef, n) for n in RUDDER]
        assert ratio[0] != ratio[1]


def test_the_robustness_study_draws_its_plant_from_the_campaign_box() -> None:
    """One draw function: a robustness draw's speed and disturbance are those of
    ``[campaign.uncertainty]``'s draw from the draw's own stream."""
    cfg = config_from_dict({"campaign": {"uncertainty": {"speed_range": [1.2, 1.3]}}})
    box = cfg.campaign.uncertainty
    draw = RobustDraw(3, box, 2.0, (("a", (0.5, 0.5, 2.0, 0.2)),), "test")
    plant = box.draw(load_coefficients("remus100"), np.random.default_rng([3, 1]))
    out = run_draw(draw, to_dict(cfg), "numpy")
    assert out["speed"] == plant.speed and 1.2 <= out["speed"] <= 1.3
    assert out["disturbance_amplitude"] == cfg.disturbance.amplitude * plant.disturbance_scale


def test_a_box_table_elsewhere_is_named_by_its_own_path() -> None:
    with pytest.raises(ConfigError, match=r"^bad.toml: campaign\.uncertainty\.speed_range = "):
        config_from_dict({"campaign": {"uncertainty": {"speed_range": [2.0, 1.0]}}}, "bad.toml")
    with pytest.raises(ConfigError, match=r"campaign\.coef_spread is replaced by"):
        config_from_dict({"campaign": {"coef_spread": 0.3}})
    with pytest.raises(ConfigError, match=r"uncertainty\.rudder_factor = 'each'"):
        config_from_dict({"uncertainty": {"rudder_factor": "each"}})
