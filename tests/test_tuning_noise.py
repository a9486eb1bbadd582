"""Tuning on several sensor-noise realisations (``[robust] noise_seeds``, ``noise_pairing``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from toolbox.config import Config, config_from_dict
from toolbox.errors import ConfigError
from toolbox.profiles import load_profile
from toolbox.sim.settings import SimulationSettings
from toolbox.tuning.ensemble import noise_cases
from toolbox.tuning.run import make_objective, tune
from toolbox.tuning.scores import TUNING_SEED_OFFSET, case_weights, tuning_seeds
from toolbox.tuning.settings import RobustSettings

ONE = Config(simulation=SimulationSettings(scenarios=("setpoint1",)))
GAINS = np.array([[0.5, 0.5, 1.5, 1.0], [2.0, 3.0, 1.0, 0.7], [1.0, 1.0, 1.0, 1.0]])


def robust(cfg: Config, **kw: object) -> Config:
    return replace(cfg, robust=replace(cfg.robust, **kw))


def with_seed(cfg: Config, seed: int) -> Config:
    return replace(cfg, simulation=replace(cfg.simulation, seed=seed))


def test_seeds_start_with_the_simulation_seed_and_avoid_the_held_out_ones() -> None:
    cfg = with_seed(robust(ONE, noise_seeds=3), 5)
    assert tuning_seeds(cfg) == [5, 5 + TUNING_SEED_OFFSET + 1, 5 + TUNING_SEED_OFFSET + 2]
    assert tuning_seeds(ONE) == [0], "one realisation: the configured noise alone"


def test_all_pairing_is_every_member_on_every_noise_seed() -> None:
    """Case k M + m of the merged calls is member m on noise seed k, bit for bit."""
    cfg = robust(ONE, members=3, noise_seeds=2)
    both = make_objective(cfg)
    J = both.member_costs(both.scenario_costs(GAINS))  # (B, 2 M)
    assert J.shape == (3, 6) and both.ensemble.plant_ids == (0, 1, 2, 0, 1, 2)
    first = make_objective(robust(cfg, noise_seeds=1))
    second = make_objective(robust(with_seed(cfg, tuning_seeds(cfg)[1]), noise_seeds=1))
    assert np.array_equal(J[:, :3], first.member_costs(first.scenario_costs(GAINS)))
    assert np.array_equal(J[:, 3:], second.member_costs(second.scenario_costs(GAINS)))
    assert not np.array_equal(J[:, :3], J[:, 3:]), "the second realisation is other noise"
    assert np.array_equal(both(GAINS), J.mean(axis=1))


def test_cycle_pairing_gives_each_member_one_realisation() -> None:
    cfg = robust(ONE, members=3, noise_seeds=2)
    cross = make_objective(cfg)
    cycle = make_objective(robust(cfg, noise_pairing="cycle"))
    Jx = cross.member_costs(cross.scenario_costs(GAINS))
    Jc = cycle.member_costs(cycle.scenario_costs(GAINS))
    assert Jc.shape == (3, 3)
    assert np.array_equal(Jc, Jx[:, [0, 3 + 1, 2]]), "member m on realisation m mod 2"


def test_nominal_plant_on_several_noise_seeds() -> None:
    obj = make_objective(robust(ONE, noise_seeds=2))
    assert obj.members == 2 and obj.ensemble.plant_ids == (0, 0)
    J = obj.member_costs(obj.scenario_costs(GAINS))
    nominal = make_objective(ONE)(GAINS)
    assert np.allclose(J[:, 0], nominal, rtol=1e-12, atol=0)
    assert not np.allclose(J[:, 1], nominal, rtol=1e-6, atol=0)


def test_one_plant_on_two_seeds_counts_as_one_plant() -> None:
    """plant_share drops plants, never one noise seed of a plant."""
    cfg = robust(ONE, members=2, noise_seeds=3)
    obj = make_objective(cfg)
    plants, _ = case_weights(cfg, obj.ensemble.cases, 6, obj.ensemble.plant_ids)
    assert plants == [0, 1, 0, 1, 0, 1]
    cases, ids, noise = noise_cases(obj.ensemble.cases[:2], 3, "all")
    assert ids == (0, 1, 0, 1, 0, 1) and noise == (0, 0, 1, 1, 2, 2) and len(cases) == 6


def test_tune_reports_every_case_and_its_noise_seed() -> None:
    cfg = robust(ONE, members=2, noise_seeds=2, oos_noise_seeds=1, oos_members=0)
    enforced = replace(cfg, requirements=replace(cfg.requirements, mode="enforce"))
    res = tune(enforced, budget=40, population=10)
    ins = res.to_dict()["in_sample"]
    assert ins["noise_seeds"] == tuning_seeds(cfg) and ins["noise_pairing"] == "all"
    assert len(ins["member_costs"]) == 4 and ins["cost"] == pytest.approx(
        np.mean(ins["member_costs"]), rel=1e-12
    )
    other = TUNING_SEED_OFFSET + 1
    assert make_objective(cfg).case_labels() == [
        "setpoint1, plant 0, noise seed 0",
        "setpoint1, plant 1, noise seed 0",
        f"setpoint1, plant 0, noise seed {other}",
        f"setpoint1, plant 1, noise seed {other}",
    ]


def test_noise_settings_from_toml_and_bad_values() -> None:
    cfg = config_from_dict({"robust": {"members": 4, "noise_seeds": 2, "noise_pairing": "cycle"}})
    assert cfg.robust == RobustSettings(members=4, noise_seeds=2, noise_pairing="cycle")
    with pytest.raises(ConfigError, match=r"robust\.noise_seeds"):
        RobustSettings(noise_seeds=0)
    with pytest.raises(ConfigError, match=r"robust\.noise_pairing"):
        RobustSettings(noise_pairing="random")
    assert RobustSettings(members=2, noise_seeds=3, noise_pairing="cycle").realisations == 2
    assert RobustSettings(members=2, noise_seeds=3).realisations == 3


def test_cycle_uses_at_most_one_realisation_per_plant() -> None:
    """Fewer members than noise seeds (e.g. ``members = 4`` over the engineering profile)."""
    cfg = robust(ONE, members=2, noise_seeds=5, noise_pairing="cycle")
    assert tuning_seeds(cfg) == [0, TUNING_SEED_OFFSET + 1]
    obj = make_objective(cfg)
    assert obj.members == 2 and len(obj.noise_evaluators) == 1
    assert make_objective(robust(ONE, noise_seeds=3, noise_pairing="cycle")).ensemble is None


@pytest.mark.slow
def test_engineering_design_is_deployable_in_and_out_of_sample() -> None:
    """The shipped engineering problem gives a design that meets every requirement on
    the plants and noise it was tuned on and on the validation set, and that the
    certificate on 700 fresh plants passes (docs/tuning.md, "Choosing the method")."""
    d = tune(load_profile("engineering"), seed=0).to_dict()
    assert d["in_sample"]["deployable"], d["in_sample"]["deployable_reasons"]
    assert d["out_of_sample"]["deployable"], d["out_of_sample"]["deployable_reasons"]
    cert = d["certificate"]
    assert d["deployable"] and cert["deployable"], d["deployable_reasons"]
    assert cert["plants"] == 700 and cert["violation_rate_upper"] <= 0.05
    ins = d["in_sample"]
    assert len(ins["member_costs"]) == 16 and len(set(ins["noise_seeds"])) == 16
