"""Statistics of the campaign against hand-checkable values; settings validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolbox.campaign.settings import CampaignSettings
from toolbox.campaign.stats import (
    describe,
    friedman,
    holm,
    improvement_pct,
    min_attainable_p,
    sign_p,
    signed_rank_p,
)
from toolbox.errors import ConfigError


def test_holm_textbook_example() -> None:
    # sorted 0.005, 0.01, 0.03, 0.04 -> 4p, 3p, 2p, 1p = 0.02, 0.03, 0.06, 0.04 -> cummax
    adjusted = holm([0.01, 0.04, 0.03, 0.005])
    np.testing.assert_allclose(adjusted, [0.03, 0.06, 0.06, 0.02])


def test_holm_caps_at_one_and_keeps_single_p() -> None:
    np.testing.assert_allclose(holm([0.5, 0.6]), [1.0, 1.0])
    np.testing.assert_allclose(holm([0.2]), [0.2])


def test_friedman_consistent_ranks() -> None:
    # 4 blocks, always ranked 1, 2, 3: chi^2 = 12/(n k (k+1)) sum R^2 - 3 n (k+1) = 8
    X = np.array([[1.0, 2.0, 3.0]] * 4)
    res = friedman(X)
    assert res["statistic"] == pytest.approx(8.0)
    assert res["p_asymptotic"] == pytest.approx(math.exp(-4.0))  # chi^2 with 2 dof
    # exact: only the 3! outcomes where all 4 blocks agree reach R = (4, 8, 12): 6 / 6^4
    assert res["method"] == "exact" and res["permutations"] == 6**4
    assert res["p_value"] == pytest.approx(1 / 216)
    assert res["mean_ranks"] == pytest.approx([1.0, 2.0, 3.0])


def test_friedman_not_applicable_for_two_algorithms_or_ties() -> None:
    assert friedman(np.ones((5, 2)) * [1, 2])["p_value"] is None
    assert friedman(np.ones((5, 3)) * 2.0)["p_value"] is None


def test_signed_rank_exact_all_positive_differences() -> None:
    # 5 positive differences: exact two-sided p = 2 / 2^5, one-sided 1 / 2^5
    d = [1.0, 2.0, 3.0, 4.0, 5.0]
    assert signed_rank_p(d) == pytest.approx(2 / 32)
    assert signed_rank_p(d, "greater") == pytest.approx(1 / 32)
    assert signed_rank_p(d, "less") == pytest.approx(1.0)


def test_signed_rank_counts_ties_over_the_sign_flips() -> None:
    # |d| = 1, 1, 1, 3, 4: ranks 2, 2, 2, 4, 5; T+ = 13 of 15 when the -1 is negative.
    # T- <= 2 in 4 of the 32 flips (none, or one of the three rank-2 values): p = 1/8
    assert signed_rank_p([1.0, 1.0, 3.0, 4.0, -1.0], "greater") == pytest.approx(4 / 32)
    assert signed_rank_p([0.0, 0.0]) == 1.0  # no non-zero difference
    assert signed_rank_p([2.0], "greater") == 0.5 and signed_rank_p([2.0]) == 1.0


def test_sign_test_of_discordant_pairs() -> None:
    assert sign_p(3, 0) == pytest.approx(2 / 8)
    assert sign_p(0, 0) == 1.0
    assert sign_p(5, 5) == pytest.approx(1.0)


def test_improvement_and_describe() -> None:
    assert improvement_pct(78.0, 100.0) == pytest.approx(22.0)
    d = describe([1.0, 2.0, 6.0])
    assert (d["mean"], d["median"], d["n"]) == (3.0, 2.0, 3)
    assert d["std"] == pytest.approx(math.sqrt(7.0))
    assert describe([4.0])["std"] == 0.0


@pytest.mark.parametrize(
    "kwargs",
    [
        {"optimizers": ("sar", "nope")},
        {"seeds": 0},
        {"workers": 0},
        {"spaces": ("wide",)},
        {"uncertainty": {"speed_range": (2.0, 1.0)}},
        {"optimizers": ()},
        {"equivalence_margin": -0.01},
    ],
)
def test_bad_settings_are_one_line_errors(kwargs: dict) -> None:
    with pytest.raises(ConfigError) as err:
        CampaignSettings(**kwargs)
    assert "\n" not in str(err.value)


def test_friedman_has_no_information_when_every_block_is_tied() -> None:
    out = friedman(np.array([[2.0, 2.0, 2.0], [2.0, 2.0, 2.0]]))
    assert out["statistic"] is None and out["p_value"] is None
    with pytest.raises(ValueError, match="finite"):
        friedman(np.array([[1.0, np.nan, 2.0], [1.0, 2.0, 3.0]]))


def test_min_attainable_p_matches_the_exact_tests() -> None:
    # 5 same-sign differences reach the exact floor 2 / 2^5; Holm over 5 tests: 5 times that
    d = [1.0, 2.0, 3.0, 4.0, 5.0]
    assert min_attainable_p(5) == pytest.approx(signed_rank_p(d))
    assert min_attainable_p(5, sides=1) == pytest.approx(signed_rank_p(d, "greater"))
    assert min_attainable_p(5, comparisons=5) == pytest.approx(5 * 2 / 32)
    assert min_attainable_p(3, comparisons=5) == 1.0 and min_attainable_p(0) == 1.0
    assert min_attainable_p(5) == pytest.approx(sign_p(5, 0))


def _run(name: str, seed: int, fes: list[int], best: list[float]) -> dict:
    return {
        "task": {"optimizer": name, "seed": seed},
        "history": {"fes": fes, "best": best},
        "evaluations": fes[-1],
    }


def test_fixed_target_hitting_times_and_ert() -> None:
    from toolbox.campaign.fixed_target import fixed_target, hitting_fes

    rows = [
        _run("a", 0, [10, 20, 30], [2.0, 1.0005, 1.0]),  # J* = 1; target 1.001 at 20 FEs
        _run("a", 1, [10, 20, 30], [3.0, 2.0, 1.5]),  # never within 0.1 %
        _run("b", 0, [10, 20, 30], [1.0009, 1.0009, 1.0009]),  # at once
    ]
    assert hitting_fes(rows[0]["history"], 1.001) == 20
    ft = fixed_target(rows, ("a", "b"))
    assert ft["best"] == 1.0 and ft["target"] == pytest.approx(1.001)
    a, b = ft["algorithms"]["a"], ft["algorithms"]["b"]
    assert a["fes"] == [20, None] and a["hits"] == 1
    assert a["ert"] == pytest.approx((20 + 30) / 1)  # the miss counts its whole budget
    assert b["median_fes"] == 10.0 and b["ert"] == 10.0


def test_fixed_target_counts_only_feasible_best_points() -> None:
    """Under the feasibility rules an infeasible best-so-far can have a low cost and
    its curve can rise: neither its cost nor its FEs are a hit."""
    from toolbox.campaign.fixed_target import fixed_target

    a = _run("a", 0, [10, 20, 30], [0.5, 1.2, 1.0])
    a["history"]["violation"] = [0.3, 0.0, 0.0]  # infeasible at 0.5, feasible from 20 FEs
    b = _run("b", 0, [10, 20, 30], [0.7, 0.7, 0.7])
    b["history"]["violation"] = [1.0, 1.0, 1.0]  # never feasible
    ft = fixed_target([a, b], ("a", "b"))
    assert ft["best"] == 1.0  # not 0.5: that point broke a requirement
    assert ft["algorithms"]["a"]["fes"] == [30] and ft["algorithms"]["b"]["hits"] == 0
    none = fixed_target([b], ("b",))
    assert none["best"] == math.inf and none["algorithms"]["b"]["fes"] == [None]
