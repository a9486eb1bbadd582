"""The report's sentences follow its numbers: two result sets, two sets of sentences."""

from __future__ import annotations

from typing import Any

from toolbox.campaign.comparison import Method
from toolbox.campaign.ranking import Rule
from toolbox.campaign.report_claims import claims_section
from toolbox.campaign.report_text import findings_section, method_lines
from toolbox.campaign.summary import space_summary

BOUNDS = {"lam": [0.05, 3.0], "mu1": [0.01, 5.0], "mu2": [0.01, 5.0], "wt": [0.05, 5.0]}
NAMES = ("sar", "ga", "gwo")


def task(name: str, seed: int, J: float, feasible: bool, mode: str) -> dict[str, Any]:
    """A stored task result with winner cost J (4 set points carrying it as 1:2:3:4)."""
    return {
        "task": {"optimizer": name, "seed": seed, "space": "full"},
        "cost": J,
        "feasible": feasible,
        "violation": 0.0 if feasible else 0.5 + seed,
        "requirements_mode": mode,
        "deployable": feasible,
        "rmse_deg": [0.4 * J, 0.8 * J, 1.2 * J, 1.6 * J],
        "scenarios": ["setpoint1", "setpoint2", "setpoint3", "setpoint4"],
        "history": {"fes": [20, 40], "best": [J + 1, J], "mean": [J + 2, J + 1]},
        "best": {"lam": 1.0, "mu1": 1.0 + seed, "mu2": 2.0, "wt": 2.0 - 0.5 * seed},
        "elapsed_s": 1.0,
        "evaluations": 40,
    }


def summary(
    costs: dict[str, list[float]], feasible: bool, mode: str, seeds: int, cert: bool = False
) -> dict:
    """A whole-campaign summary of one space built by the real summary code (``cert``:
    every winner has a certificate, certified on even seeds)."""
    rows = [
        task(name, s, J, feasible and s != 1, mode)
        for name, Js in costs.items()
        for s, J in enumerate(Js)
    ]
    for r in rows if cert else []:
        bound = 0.03 if r["task"]["seed"] % 2 == 0 else 0.2
        r["certificate"] = {"violation_rate_upper": bound, "epsilon": 0.05, "confidence": 0.99,
                            "plants": 90, "certified": bound <= 0.05}  # fmt: skip
    method = Method(Rule(by_violation=mode == "enforce"), 0.001)
    summ = space_summary(rows, NAMES, 40, method)
    settings = {"equivalence_margin": 0.001, "seeds": seeds, "infeasible_rank": "auto"}
    return {"tuning": {"full": summ}, "settings": settings, "bounds": BOUNDS}


PLATEAU = {name: [11.8838 + 1e-5 * i] * 3 for i, name in enumerate(NAMES)}
SPREAD = {"sar": [14.0, 14.2, 14.1], "ga": [15.0, 15.3, 15.2], "gwo": [15.9, 16.0, 15.8]}


def text(lines: list[str]) -> str:
    return "\n".join(lines)


def test_the_plateau_sentence_depends_on_the_spread() -> None:
    flat = text(findings_section(summary(PLATEAU, False, "report", 3)))
    steep = text(findings_section(summary(SPREAD, True, "enforce", 3)))
    assert "on this measure the optimizers end on one plateau" in flat
    assert "plateau" in steep and "not a plateau at this budget" in steep
    assert "one plateau" not in steep
    # computed over the feasible seeds 0 and 2: 100 (15.85 - 14.05) / 14.05
    assert "spans 14.05 to 15.85, a spread of 12.8 %" in steep
    assert "best mean rank is SAR's" in steep


def test_the_feasibility_sentence_counts_the_winners() -> None:
    none = text(findings_section(summary(PLATEAU, False, "report", 3)))
    some = text(findings_section(summary(SPREAD, True, "enforce", 3)))
    assert "none of the 9 winners meets the requirements (requirements only reported" in none
    assert "6 of 9 winners meet the requirements (SAR 2/3, GA 2/3, GWO 2/3)." in some
    assert "mean J of the feasible winners spans" in some
    assert "mean J of the (infeasible) winners spans" in none


def test_the_redundancy_line_reports_the_winners_gains() -> None:
    out = text(findings_section(summary(SPREAD, True, "enforce", 3)))
    # median-seed winners, feasibility first: seed 2 (wt 1, mu1 3) for SAR and GA,
    # seed 0 (wt 2, mu1 1) for GWO, whose seed 2 has the lower J
    assert "`wt` ranges from 1 to 2 (a factor 2) and `wt mu1` from 2 to 3 (a factor 1.5)" in out


def test_claims_print_the_decision_and_what_it_means_for_the_claim() -> None:
    few = text(claims_section(summary(SPREAD, True, "enforce", 3)))
    assert "**insufficient seeds**; the claim cannot be decided with 3 seeds" in few
    assert "not held" not in few
    assert "0 of 2 claims held, 0 do not hold, 2 undecided" in few
    many = {k: [v[0] + 0.01 * i for i in range(10)] for k, v in SPREAD.items()}
    s = summary(many, True, "enforce", 10)
    rows = s["tuning"]["full"]["improvement"]
    out = text(claims_section(s))
    for r in rows:
        assert f"**{r['decision']}**" in out
    # 9 feasible seed pairs, SAR lower on every one: better; by 6.7 % against GA (less than
    # half the paper's 22 %: does not hold) and 11.9 % against GWO (at least half of 15 %)
    assert {r["decision"] for r in rows} == {"better"}
    assert "1 of 2 claims held (GWO), 1 do not hold, 0 undecided" in out
    assert "The largest significant difference in J is" in out


def test_the_method_lines_compute_the_power_at_this_seed_count() -> None:
    few = text(method_lines({**summary(SPREAD, True, "enforce", 3), "settings": {
        "equivalence_margin": 0.001, "seeds": 3, "infeasible_rank": "auto"}}))  # fmt: skip
    assert "no outcome can be significant (*insufficient seeds*)" in few
    many = summary({k: v * 4 for k, v in SPREAD.items()}, True, "enforce", 12)
    assert "insufficient seeds*)" not in text(method_lines(many))


def test_certificates_are_carried_per_winner() -> None:
    plain = text(findings_section(summary(SPREAD, True, "enforce", 3)))
    assert "6 of 9 winners are deployable as their tuning reports it." in plain
    assert "certified" not in plain
    s = summary(SPREAD, True, "enforce", 3, cert=True)
    out = text(findings_section(s))
    # seeds 0 and 2 certified for every optimizer
    assert "6 of 9 are certified (violation rate at most 5 % at confidence 99 %: SAR 2/3" in out
    assert s["tuning"]["full"]["algorithms"]["ga"]["certificate"]["certified"] == [
        True, False, True,
    ]  # fmt: skip
    from toolbox.campaign.report_tables import standing_table

    assert standing_table(s["tuning"]["full"]).splitlines()[0].endswith("| certified |")


def test_the_overall_sentence_says_when_equivalent_comparisons_still_differ() -> None:
    """Ten seeds of one tiny, consistent gap: the difference test is significant, the
    TOST puts it inside the margin; the sentence must not call the difference
    insignificant."""
    many = {k: [v[0] + 1e-6 * i for i in range(10)] for k, v in PLATEAU.items()}
    s = summary(many, False, "report", 10)
    rows = s["tuning"]["full"]["improvement"]
    assert {r["decision"] for r in rows} == {"equivalent"}
    assert all(r["p_holm"] < 0.05 for r in rows)
    out = text(claims_section(s))
    assert "No comparison in J is decided better or worse. 2 of 2 differ significantly" in out
    few = text(claims_section(summary(PLATEAU, False, "report", 3)))
    assert "No comparison in J is decided better or worse." in few
    assert "differ significantly" not in few
