"""Requirements on hand-made metric dicts: worst values, margins, NaN rules, violation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolbox.config import config_from_dict
from toolbox.errors import ConfigError
from toolbox.requirements import REQUIREMENTS, RequirementSettings, evaluate, reasons, summary

#: Metrics of a design meeting every default limit.
GOOD = {
    "overshoot_pct": 1.0,
    "settling_time_s": 12.0,
    "final_max_abs_error_deg": 0.1,
    "final_rudder_p2p_deg": 0.5,
    "rudder_rate_rms_deg_s": 3.0,
    "limit_fraction": 0.2,
}


def _dict(**changes: float) -> dict[str, np.ndarray]:
    """One scenario's metrics for a batch of one candidate."""
    return {k: np.array([changes.get(k, v)]) for k, v in GOOD.items()}


def _row(report, name: str) -> dict:
    return next(item for item in report.to_list(0) if item["name"] == name)


def test_met_design_has_zero_violation_and_positive_margins() -> None:
    rep = evaluate(RequirementSettings(), [_dict(), _dict(overshoot_pct=3.0)])
    assert rep.feasible[0] and rep.violation[0] == 0.0
    assert _row(rep, "overshoot_pct") == {
        "name": "overshoot_pct", "value": 3.0, "limit": 5.0, "margin": 2.0, "met": True,
    }  # fmt: skip
    assert [item["name"] for item in rep.to_list(0)] == list(REQUIREMENTS)
    assert summary(rep)["deployable"] and summary(rep)["deployable_reasons"] == []


def test_worst_scenario_decides_and_violation_is_normalised() -> None:
    metrics = [_dict(), _dict(final_rudder_p2p_deg=9.8), _dict(rudder_rate_rms_deg_s=30.0)]
    rep = evaluate(RequirementSettings(), metrics)
    p2p = _row(rep, "final_rudder_p2p_deg")
    assert p2p["value"] == 9.8 and not p2p["met"] and p2p["margin"] == pytest.approx(-7.8)
    assert rep.violation[0] == pytest.approx((9.8 - 2.0) / 2.0 + (30.0 - 10.0) / 10.0)
    text = reasons(rep, 0, 10.0, ["a", "b", "c"])
    assert text == [
        "rudder peak-to-peak in the last 10 s is 9.8 deg > 2 deg (b)",
        "RMS rudder rate is 30 deg/s > 10 deg/s (c)",
    ]
    assert not summary(rep)["deployable"]


def test_off_limits_are_always_met_but_reported() -> None:
    rep = evaluate(RequirementSettings(), [_dict(settling_time_s=1e4, limit_fraction=1.0)])
    settle = _row(rep, "settling_time_s")
    assert settle["value"] == 1e4 and settle["met"] and settle["limit"] == math.inf
    assert rep.violation[0] == 0.0


def test_turning_a_limit_on_makes_it_count() -> None:
    s = RequirementSettings(settling_time_s=10.0, limit_fraction=0.1)
    rep = evaluate(s, [_dict()])
    assert not rep.feasible[0]
    assert rep.violation[0] == pytest.approx(0.2 + 1.0)
    assert reasons(rep)[1] == "time at the rudder's position or rate limit is 20 % > 10 %"


def test_no_step_skips_the_step_requirements() -> None:
    sine = _dict(overshoot_pct=math.nan, settling_time_s=math.nan)
    s = RequirementSettings(settling_time_s=10.0)
    alone = evaluate(s, [sine])
    assert np.isnan(alone.value[0, 0]) and alone.met[:2, 0].all() and alone.worst[0, 0] == -1
    mixed = evaluate(s, [sine, _dict(overshoot_pct=7.0, settling_time_s=5.0)])
    assert mixed.value[0, 0] == 7.0 and mixed.worst[0, 0] == 1 and not mixed.met[0, 0]


def test_never_settling_and_unmeasurable_values_are_not_met() -> None:
    s = RequirementSettings(settling_time_s=10.0)
    rep = evaluate(s, [_dict(settling_time_s=math.nan, final_max_abs_error_deg=math.nan)])
    assert rep.value[1, 0] == math.inf and not rep.met[1, 0]
    assert rep.value[2, 0] == math.inf and not rep.met[2, 0]
    assert rep.violation[0] == math.inf
    assert reasons(rep)[0] == "settling time: never settles into the band"


def test_batches_keep_candidates_apart() -> None:
    both = {k: np.array([v, 10 * v]) for k, v in GOOD.items()}
    rep = evaluate(RequirementSettings(), [both])
    assert rep.value.shape == (len(REQUIREMENTS), 2)
    assert rep.feasible.tolist() == [True, False]
    assert (rep.violation > 0).tolist() == [False, True]


def test_bad_input_is_refused() -> None:
    with pytest.raises(ValueError, match="no metrics"):
        evaluate(RequirementSettings(), [])
    partial = _dict()
    del partial["limit_fraction"]
    with pytest.raises(ValueError, match="limit_fraction"):
        evaluate(RequirementSettings(), [partial])


@pytest.mark.parametrize(
    ("table", "culprit"),
    [
        ({"mode": "strict"}, "requirements.mode"),
        ({"overshoot_pct": 0.0}, "requirements.overshoot_pct"),
        ({"final_rudder_p2p_deg": -1.0}, "requirements.final_rudder_p2p_deg"),
        ({"rudder_rate_rms": 5.0}, "unknown key 'rudder_rate_rms'"),
        ({"plant_share": 0.0}, "requirements.plant_share"),
        ({"plant_share": 1.5}, "requirements.plant_share"),
        ({"p2p_basis": "always"}, "requirements.p2p_basis"),
        ({"tuning_margin": 1.0}, "requirements.tuning_margin"),
        ({"tuning_margin": -0.1}, "requirements.tuning_margin"),
    ],
)
def test_requirements_section_is_checked(table: dict, culprit: str) -> None:
    with pytest.raises(ConfigError, match=culprit):
        config_from_dict({"requirements": table}, "bad.toml")


def test_defaults_are_the_issue_limits_reported() -> None:
    s = RequirementSettings()
    assert s.mode == "report" and not s.enforced
    assert s.active == (
        "overshoot_pct", "final_max_abs_error_deg", "final_rudder_p2p_deg", "rudder_rate_rms_deg_s",
    )  # fmt: skip


def test_margin_of_an_off_requirement_is_infinite() -> None:
    rep = evaluate(RequirementSettings(), [_dict(settling_time_s=math.nan)])
    assert _row(rep, "settling_time_s")["margin"] == math.inf


def test_every_requirement_is_a_metric_of_both_simulators() -> None:
    from toolbox.sim.compiled.inputs import TRACE_ONLY_METRICS
    from toolbox.sim.metrics import METRIC_NAMES

    assert set(REQUIREMENTS) <= set(METRIC_NAMES) - set(TRACE_ONLY_METRICS)


def _plants(share: float, *dicts: dict[str, np.ndarray]) -> object:
    """Two scenarios x len(dicts) // 2 plants, scenario-major, under ``plant_share``."""
    members = len(dicts) // 2
    return evaluate(
        RequirementSettings(plant_share=share), dicts, [i % members for i in range(len(dicts))]
    )


def test_plant_share_lets_the_worst_plants_go_jointly() -> None:
    # plants 0..3; plant 1 fails the overshoot, plant 3 the peak-to-peak (in scenario 2)
    bad_os, bad_p2p = _dict(overshoot_pct=9.0), _dict(final_rudder_p2p_deg=3.0)
    dicts = (_dict(), bad_os, _dict(), _dict(), _dict(), _dict(), _dict(), bad_p2p)
    every = _plants(1.0, *dicts)
    assert not every.feasible[0] and every.worst[0, 0] == 1 and every.worst[3, 0] == 7
    # 3 of 4 plants: one failing plant may go, but plants 1 and 3 fail different
    # requirements, so only 2 plants meet every requirement: not met (joint rule)
    three = _plants(0.75, *dicts)
    assert not three.feasible[0]
    assert three.violation[0] == pytest.approx((3.0 - 2.0) / 2.0)  # plant 3 kept, plant 1 gone
    assert _row(three, "overshoot_pct")["value"] == 1.0
    assert _plants(0.5, *dicts).feasible[0]
    # the reported worst case is a kept plant's scenario
    assert _plants(0.5, *dicts).worst[3, 0] in (0, 2, 4, 6)


def test_plant_share_one_and_no_plants_are_the_worst_case() -> None:
    dicts = [_dict(overshoot_pct=float(v)) for v in (1.0, 7.0, 2.0, 3.0)]
    plain = evaluate(RequirementSettings(), dicts)
    shared = evaluate(RequirementSettings(plant_share=1.0), dicts, [0, 1, 0, 1])
    assert np.array_equal(plain.value, shared.value) and np.array_equal(plain.worst, shared.worst)
    # without plant labels every dict counts, whatever the share
    assert evaluate(RequirementSettings(plant_share=0.5), dicts).value[0, 0] == 7.0
    # with labels, the share keeps the better plant (0) per candidate
    assert evaluate(RequirementSettings(plant_share=0.5), dicts, [0, 1, 0, 1]).value[0, 0] == 2.0


def test_p2p_need_is_taken_off_the_peak_to_peak_only() -> None:
    dicts = [_dict(final_rudder_p2p_deg=1.5), _dict(final_rudder_p2p_deg=6.0, overshoot_pct=4.0)]
    raw = evaluate(RequirementSettings(), dicts)
    assert not raw.feasible[0]
    excess = evaluate(RequirementSettings(), dicts, p2p_need=[0.2, 4.5])
    p2p = _row(excess, "final_rudder_p2p_deg")
    assert p2p["value"] == pytest.approx(1.5) and p2p["met"] and excess.feasible[0]
    assert _row(excess, "overshoot_pct")["value"] == 4.0
    short = evaluate(RequirementSettings(), dicts, p2p_need=[0.2, 3.5])
    assert _row(short, "final_rudder_p2p_deg")["value"] == pytest.approx(2.5)
    assert not short.feasible[0]


def test_holding_rudder_follows_the_plant_and_disturbance() -> None:
    from dataclasses import replace

    from toolbox.plant.model import SwayYawModel
    from toolbox.plant.params import DisturbanceSettings, PlantSettings
    from toolbox.requirements import evaluate_on_plant, holding_p2p, p2p_need

    nominal, dist = SwayYawModel.from_settings(PlantSettings()), DisturbanceSettings()
    need = holding_p2p(nominal, dist)
    assert 1.6 < need < 2.0  # deg: the default sine needs most of the 2 deg limit
    assert holding_p2p(nominal, dist, 2.0) == pytest.approx(2 * need)
    c = nominal.coefficients
    half = {"Yuu_delta": c.Yuu_delta / 2, "Nuu_delta": c.Nuu_delta / 2}
    weak = replace(nominal, coefficients=replace(c, **half))
    assert holding_p2p(weak, dist) == pytest.approx(2 * need)  # half the rudder: twice the motion
    slow = replace(nominal, speed=1.0)
    assert holding_p2p(slow, dist) > 2.0 * need  # rudder force ~ U^2
    assert holding_p2p(nominal, replace(dist, amplitude=0.0)) == 0.0
    excess = RequirementSettings(p2p_basis="excess")
    assert p2p_need(RequirementSettings(), weak, dist) == 0.0
    assert p2p_need(excess, weak, dist, 0.5) == pytest.approx(need)
    # one plant: the nominal need comes off, 3 deg of motion leaves about 1.2 deg
    rep = evaluate_on_plant(excess, [_dict(final_rudder_p2p_deg=3.0)], nominal, dist)
    assert _row(rep, "final_rudder_p2p_deg")["value"] == pytest.approx(3.0 - need)
    plain = evaluate_on_plant(
        RequirementSettings(), [_dict(final_rudder_p2p_deg=3.0)], nominal, dist
    )
    assert _row(plain, "final_rudder_p2p_deg")["value"] == 3.0


def test_tuning_constraint_takes_each_plants_need_and_the_margin() -> None:
    from toolbox.tuning.scores import case_weights, requirement_constraint, tuning_ensemble

    table = {"mode": "enforce", "p2p_basis": "excess", "tuning_margin": 0.1}
    cfg = config_from_dict({"requirements": table, "robust": {"members": 2}}, "eng.toml")
    ensemble = tuning_ensemble(cfg, "sosmc")
    assert ensemble is not None
    plants, needs = case_weights(cfg, ensemble.cases, 4)  # 2 scenarios x 2 plants
    assert plants == [0, 1, 0, 1] and needs is not None and needs[0] == needs[2] != needs[1]
    # 1.9 deg beyond each plant's need: met for the report, not with 10 % kept free
    metrics = [_dict(final_rudder_p2p_deg=n + 1.9) for n in needs]
    report = evaluate(cfg.requirements, metrics, plants, needs)
    assert report.feasible[0]
    constraint = requirement_constraint(cfg)
    assert constraint is not None
    assert np.asarray(constraint(metrics))[0] == pytest.approx((1.9 - 1.8) / 1.8)


def test_the_peak_to_peak_row_says_what_it_counts() -> None:
    metrics = [_dict(final_rudder_p2p_deg=3.0)]
    total = evaluate(RequirementSettings(), metrics)
    assert _row(total, "final_rudder_p2p_deg")["basis"] == "total"
    assert "basis" not in _row(total, "overshoot_pct")
    excess = evaluate(RequirementSettings(p2p_basis="excess"), metrics, None, [1.8])
    row = _row(excess, "final_rudder_p2p_deg")
    assert row["basis"] == "excess" and row["value"] == pytest.approx(1.2) and row["met"]
    worse = evaluate(RequirementSettings(p2p_basis="excess"), metrics, None, [0.5])
    assert "beyond the holding need is 2.5 deg > 2 deg" in reasons(worse, 0, 10.0)[0]


def test_rows_violation_is_the_reports_total_violation() -> None:
    """The campaign recomputes a winner's violation from its stored rows."""
    import json

    from toolbox.jsonio import dumps
    from toolbox.requirements import rows_violation

    metrics = [_dict(final_rudder_p2p_deg=9.8), _dict(rudder_rate_rms_deg_s=30.0, overshoot_pct=7)]
    rep = evaluate(RequirementSettings(), metrics)
    rows = json.loads(dumps(rep.to_list(0)))  # as stored: NaN as null, inf as "inf"
    assert rows_violation(rows) == pytest.approx(rep.violation[0])
    assert rows_violation(evaluate(RequirementSettings(), [_dict()]).to_list(0)) == 0.0
    never = evaluate(RequirementSettings(), [_dict(final_max_abs_error_deg=math.nan)])
    assert rows_violation(json.loads(dumps(never.to_list(0)))) == math.inf
