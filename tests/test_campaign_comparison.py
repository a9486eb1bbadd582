"""Feasibility-first comparisons: ordering, equivalence (TOST), labels, exact Friedman."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from toolbox.campaign.comparison import Method, family, ranking
from toolbox.campaign.paired import compare
from toolbox.campaign.ranking import Outcome, Rule, in_sample, median_index
from toolbox.campaign.stats import friedman
from toolbox.campaign.verdicts import LABELS, claim_held, decide_family

ENFORCED, REPORTED = Rule(by_violation=True), Rule(by_violation=False)


def ok(J: float) -> Outcome:
    return Outcome(J, True, 0.0, (J,))


def bad(J: float, cv: float) -> Outcome:
    return Outcome(J, False, cv, (J,))


def test_a_feasible_design_ranks_above_any_infeasible_one() -> None:
    designs = [bad(5.0, 0.1), ok(20.0), bad(4.0, 2.0), ok(10.0)]
    assert ENFORCED.order(designs) == [3, 1, 0, 2]  # feasible by J, infeasible by violation
    assert REPORTED.order(designs) == [3, 1, 2, 0]  # requirements reported: infeasible by J
    np.testing.assert_allclose(ENFORCED.ranks(designs), [3, 2, 4, 1])
    # equal keys share the mid-rank
    np.testing.assert_allclose(ENFORCED.ranks([ok(1.0), ok(1.0), bad(0.5, 1.0)]), [1.5, 1.5, 3])
    assert median_index([ok(3.0), bad(1.0, 1.0), ok(2.0)], ENFORCED) == 0


def test_winners_that_differ_in_feasibility_are_compared_by_feasibility_not_cost() -> None:
    # the reference is feasible on seed 0 with a much higher J than the other's infeasible one
    ref = [ok(20.0), ok(11.0), ok(12.0)]
    other = [bad(10.0, 0.5), ok(11.5), ok(12.5)]
    c = compare(ref, other, ENFORCED, 0.001)
    assert c.basis == "feasibility" and c.discordant == (1, 0) and c.direction == 1
    assert c.p_equivalence is None and c.improvements == ()
    row = family(_rows(ref), {"x": _rows(other)}, in_sample, Method())[0]
    assert row["improvement_pct"] is None and row["setpoints_pct"] is None
    assert row["feasible_share"] == {"reference": 1.0, "baseline": 2 / 3}


def test_concordant_seeds_compare_cost_only_where_both_are_feasible() -> None:
    ref = [ok(10.0), bad(3.0, 1.0), ok(12.0)]
    other = [ok(11.0), bad(1.0, 9.0), ok(13.0)]
    c = compare(ref, other, ENFORCED, 0.001)
    assert c.basis == "J" and c.seeds == (0, 2) and c.reference == (10.0, 12.0)
    # no feasible winner anywhere: infeasible pairs by violation (enforced) or J (reported)
    none_ref, none_other = [bad(3.0, 1.0), bad(4.0, 2.0)], [bad(1.0, 2.0), bad(2.0, 4.0)]
    assert compare(none_ref, none_other, ENFORCED, 0.0).basis == "violation"
    np.testing.assert_allclose(compare(none_ref, none_other, ENFORCED, 0.0).improvements, [50, 50])
    assert compare(none_ref, none_other, REPORTED, 0.0).basis == "J"


def test_tost_p_is_the_larger_one_sided_signed_rank_p() -> None:
    # improvements 0.05, -0.02, 0.08 % inside +-0.1 %: both one-sided exact p = 1/8
    base = np.array([100.0, 100.0, 100.0])
    ref = base * (1 - np.array([0.05, -0.02, 0.08]) / 100)
    c = compare([ok(v) for v in ref], [ok(v) for v in base], ENFORCED, 0.001)
    assert c.p_equivalence == pytest.approx(1 / 8)
    # 0.05, 0.16, 0.02 %: d - 0.1 = -0.05, 0.06, -0.08 -> ranks 1, 2, 3 and T+ = 2;
    # T+ <= 2 in 3 of the 8 sign flips (none, {1}, {2} positive)
    ref = base * (1 - np.array([0.05, 0.16, 0.02]) / 100)
    c = compare([ok(v) for v in ref], [ok(v) for v in base], ENFORCED, 0.001)
    assert c.p_equivalence == pytest.approx(3 / 8)


def _family(improvements: dict[str, list[float]], margin: float = 0.001) -> dict:
    """A family of J comparisons with the given per-seed improvements, %."""
    tests = {}
    for name, d in improvements.items():
        base = np.full(len(d), 50.0)
        ref = base * (1 - np.asarray(d) / 100)
        tests[name] = compare([ok(v) for v in ref], [ok(v) for v in base], ENFORCED, margin)
    return decide_family(tests)


def test_labels_with_known_answers() -> None:
    rng = np.random.default_rng(3)
    tiny = (0.01 * rng.standard_normal(10)).tolist()  # well inside +-0.1 %
    big = (5 + rng.random(10)).tolist()  # 5-6 % better on every seed
    worse = (-5 - rng.random(10)).tolist()
    noisy = (5 * rng.standard_normal(10)).tolist()  # no direction, far wider than the margin
    out = _family({"tiny": tiny, "big": big, "worse": worse, "noisy": noisy})
    assert out["tiny"]["decision"] == "equivalent"
    assert out["big"]["decision"] == "better" and out["worse"]["decision"] == "worse"
    assert out["noisy"]["decision"] == "inconclusive"
    assert {r["decision"] for r in out.values()} <= set(LABELS)


def test_insufficient_seeds_is_computed_from_the_exact_floors() -> None:
    def near(n: int, at: float = 0.0) -> list[float]:  # distinct, 0.001 % apart
        return [at + 0.001 * i for i in range(n)]

    # 3 seeds, 5 comparisons: floors 5 * 2/8 and 5 * 1/8, both >= 5 %
    three = _family({f"b{i}": near(3) for i in range(5)})
    assert {r["decision"] for r in three.values()} == {"insufficient seeds"}
    # 7 seeds: the difference floor 5 * 2/128 = 0.078 is out of reach, the equivalence
    # floor 5/128 = 0.039 is not: near-identical winners are equivalent, a clear gain
    # inconclusive
    rest = {f"b{i}": near(7) for i in range(3)}
    seven = _family({"same": near(7), "gain": near(7, 5.0), **rest})
    assert seven["same"]["decision"] == "equivalent"
    assert seven["gain"]["decision"] == "inconclusive"
    assert seven["gain"]["min_p"] == pytest.approx(5 / 128)
    # 8 seeds: 5 * 2/256 = 0.039 < 5 %, the gain is now decided
    eight = _family({"gain": near(8, 5.0), **{f"b{i}": near(8) for i in range(4)}})
    assert eight["gain"]["decision"] == "better"
    # identical winners (every improvement 0, tied): equivalent over the sign flips
    assert _family({"same": [0.0] * 6})["same"]["decision"] == "equivalent"


def test_claims_follow_the_label_and_the_basis() -> None:
    assert claim_held("better", "J", 12.0, 22.0) is True
    assert claim_held("better", "J", 2.0, 22.0) is False
    assert claim_held("equivalent", "J", 0.0, 22.0) is False
    assert claim_held("insufficient seeds", "J", 30.0, 22.0) is None
    assert claim_held("better", "feasibility", None, 22.0) is None


def test_exact_friedman_against_the_published_table() -> None:
    # k = 3, n = 3 (Friedman 1937; Siegel's table): chi_r^2 = 6.0 -> p = 0.028,
    # 4.667 -> 0.194; and it agrees with scipy's own permutation test
    same = np.array([[1.0, 2.0, 3.0]] * 3)
    assert friedman(same)["p_value"] == pytest.approx(1 / 36)
    swapped = np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [2.0, 1.0, 3.0]])
    res = friedman(swapped)
    assert res["statistic"] == pytest.approx(14 / 3)
    assert res["p_value"] == pytest.approx(7 / 36)
    assert res["p_value"] > res["p_asymptotic"]  # chi^2 is optimistic at 3 seeds


def test_exact_friedman_enumeration_matches_scipys_full_enumeration() -> None:
    # the first block held fixed gives the same p as scipy enumerating all (k!)^n
    from toolbox.campaign.stats import _rank_sum_squares, exact_rank_sum_tail

    rng = np.random.default_rng(5)
    tied = np.array([[1.0, 2.5, 2.5, 4.0], [1.5, 1.5, 3.0, 4.0], [2.0, 1.0, 4.0, 3.0]])
    for R in (stats.rankdata(rng.random((4, 3)), axis=1), tied, [[1.0, 2, 3, 4]] * 3):
        R = np.asarray(R, dtype=float)
        full = stats.permutation_test(
            tuple(R.T), _rank_sum_squares, permutation_type="samples", vectorized=True,
            alternative="greater", n_resamples=10**6,
        )  # fmt: skip
        assert exact_rank_sum_tail(R) == pytest.approx(full.pvalue, rel=1e-12)


def test_permutation_friedman_is_seeded_and_close_to_chi2_at_many_seeds() -> None:
    X = np.random.default_rng(7).random((30, 4))
    X[:, 0] -= 0.2  # column 0 tends to be best
    ranks = stats.rankdata(X, axis=1)
    a = friedman(ranks, np.random.default_rng(1), permutations=4999, exact_limit=1000)
    b = friedman(ranks, np.random.default_rng(1), permutations=4999, exact_limit=1000)
    assert a == b and a["method"] == "permutation" and a["permutations"] == 4999
    assert a["p_value"] == pytest.approx(stats.friedmanchisquare(*X.T).pvalue, abs=0.02)
    with pytest.raises(ValueError, match="generator"):
        friedman(ranks, None, exact_limit=1000)


def _rows(outcomes: list[Outcome], name: str = "x") -> list[dict]:
    """Stored task results of these outcomes (seeds 0, 1, ...)."""
    return [
        {"task": {"optimizer": name, "seed": i}, "cost": o.cost, "feasible": o.feasible,
         "violation": o.violation, "rmse_deg": list(o.rmse_deg), "scenarios": ["s"]}
        for i, o in enumerate(outcomes)
    ]  # fmt: skip


def test_ranking_orders_optimizers_feasibility_first_with_a_seeded_friedman() -> None:
    groups = {
        "cheap": _rows([bad(1.0, 0.3), bad(1.0, 0.2), bad(1.0, 0.4)]),  # lowest J, infeasible
        "good": _rows([ok(5.0), ok(5.1), ok(4.9)]),
        "mixed": _rows([ok(6.0), bad(2.0, 0.1), ok(6.1)]),
    }
    out = ranking(groups, in_sample, Method(), "test")
    assert out["order"] == ["good", "mixed", "cheap"]
    assert out["mean_ranks"]["cheap"] == 3.0
    assert out["friedman"]["method"] == "exact"
