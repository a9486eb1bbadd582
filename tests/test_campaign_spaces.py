"""The campaign's ``reduced`` space: (lam, wt mu1, wt mu2) with wt = 1."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SHORT

from toolbox.campaign.settings import SPACE_CHOICES, CampaignSettings
from toolbox.config import Config, config_from_dict
from toolbox.control.gains import gain_names
from toolbox.control.sosmc import SuperTwisting
from toolbox.errors import ConfigError
from toolbox.tuning.run import make_objective, tune
from toolbox.tuning.space import make_space


def test_reduced_space_tunes_the_products_with_wt_fixed_at_one() -> None:
    cfg = Config()
    b = cfg.tuning.bounds("sosmc")
    space = make_space(SuperTwisting, cfg.tuning, np.array([0.5, 0.5, 1.5, 2.0]), "reduced")
    assert space.names == ("lam", "mu1", "mu2")
    assert space.fixed[gain_names(SuperTwisting).index("wt")] == 1.0
    np.testing.assert_allclose(space.bounds[0], b["lam"])
    np.testing.assert_allclose(space.bounds[1], np.multiply(b["mu1"], b["wt"]))
    np.testing.assert_allclose(space.bounds[2], np.multiply(b["mu2"], b["wt"]))


def test_only_the_products_matter() -> None:
    # (lam, mu1, mu2, wt) and (lam, wt mu1, wt mu2, 1) give the same cost
    objective = make_objective(config_from_dict(SHORT), "sosmc", "full", threads=1)
    g = np.array([[1.2, 0.8, 1.5, 2.0], [1.2, 1.6, 3.0, 1.0]])
    J = objective.combine(objective.scenario_costs(g))
    assert J[0] == pytest.approx(J[1], rel=1e-9)


def test_reduced_space_is_a_campaign_choice_not_a_default() -> None:
    assert SPACE_CHOICES["reduced"] == ("reduced",)
    assert CampaignSettings().spaces == ("paper", "full")
    assert "reduced" in SPACE_CHOICES["all"]


def test_tuning_in_the_reduced_space_keeps_wt_at_one() -> None:
    res = tune(config_from_dict(SHORT), space="reduced", budget=40, population=10, seed=0)
    assert res.to_dict()["best"]["wt"] == 1.0


def test_reduced_space_of_another_law_is_a_one_line_error() -> None:
    with pytest.raises(ConfigError, match="reduced space applies to sosmc only"):
        make_objective(Config(), "pid", "reduced")
