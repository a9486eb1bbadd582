"""Requirements in tuning: enforced as the constraint, reported in and out of sample."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from toolbox.config import Config
from toolbox.requirements import evaluate
from toolbox.sim.run import simulate
from toolbox.sim.settings import SimulationSettings
from toolbox.tuning.run import check_tuning, tune

ONE = Config(simulation=SimulationSettings(scenarios=("setpoint1",)))
GAINS = np.array([[0.5, 0.5, 1.5, 1.0], [0.3, 0.4, 3.4, 0.07]])


def mode(cfg: Config, value: str, **robust: int) -> Config:
    cfg = replace(cfg, requirements=replace(cfg.requirements, mode=value))
    return replace(cfg, robust=replace(cfg.robust, **robust)) if robust else cfg


def test_enforced_requirements_are_the_objective_constraint() -> None:
    assert check_tuning(mode(ONE, "report")).constraint is None
    obj = check_tuning(mode(ONE, "enforce", members=2))
    scored = obj.evaluate(GAINS)  # the full space: search vectors are the gains
    c = obj.scenario_costs(obj.space.to_gains(GAINS))
    expected = evaluate(obj.loop.config.requirements, obj.case_metrics(c)).violation
    assert np.array_equal(obj.violation(c), expected)
    assert len(obj.case_metrics(c)) == 2 and obj.case_labels() == [
        "setpoint1, plant 0",
        "setpoint1, plant 1",
    ]
    assert scored.violation is not None and scored.violation.shape == (2,)


def test_tune_reports_requirements_in_sample_validation_and_nominal() -> None:
    """Each role of data has its block; the top-level requirements are the nominal
    plant's (what `simulate` gives), and without a certificate nothing is deployable."""
    cfg = mode(ONE, "enforce", members=2, oos_noise_seeds=1, oos_members=2)
    res = tune(cfg, optimizer="sar", budget=60, population=10, seed=0, certify=False)
    rep = res.to_dict()
    assert res.nominal is not None and "certificate" not in rep
    for block in (rep["in_sample"], rep["out_of_sample"], res.nominal):
        names = [r["name"] for r in block["requirements"]]
        assert "final_rudder_p2p_deg" in names and block["requirements_mode"] == "enforce"
        assert all({"value", "limit", "margin", "met"} <= set(r) for r in block["requirements"])
        assert block["deployable"] == all(r["met"] for r in block["requirements"])
        assert block["deployable"] == (not block["deployable_reasons"])
    assert (rep["in_sample"]["role"], rep["out_of_sample"]["role"]) == ("tuning", "validation")
    assert rep["requirements"] == res.nominal["requirements"]
    sim = simulate(cfg, gains=res.best_gains).requirements_summary()
    for a, b in zip(rep["requirements"], sim["requirements"], strict=True):
        assert a["met"] == b["met"] and np.isclose(a["value"], b["value"], rtol=1e-9)
    assert not rep["deployable"] and rep["deployable_reasons"][-1].startswith("not certified")
    assert rep["deployable_basis"] == "nominal plant; no certificate"
    assert rep["in_sample"]["violation"] == res.result.violation
