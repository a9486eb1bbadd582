"""Bookkeeping shared by all optimizers: bounds, budget, penalty, history, callback."""

from __future__ import annotations

import numpy as np
import pytest

from toolbox.errors import ConfigError
from toolbox.optim import NONFINITE_PENALTY, SAR, IterationInfo, RandomSearch, check_bounds
from toolbox.optim.functions import sphere

BOX = np.array([[-1.0, 2.0], [0.0, 5.0], [-3.0, -1.0]])


def test_check_bounds_returns_low_and_high() -> None:
    low, high = check_bounds(BOX)
    np.testing.assert_array_equal(low, [-1.0, 0.0, -3.0])
    np.testing.assert_array_equal(high, [2.0, 5.0, -1.0])


@pytest.mark.parametrize(
    ("bounds", "fragment"),
    [
        ([[0.0, 1.0], [3.0, 2.0]], "bounds[1]: low 3.0 >= high 2.0"),
        ([[0.0, 1.0], [2.0, 2.0]], "bounds[1]: low 2.0 >= high 2.0"),
        ([[0.0, np.inf]], "bounds[0]"),
        ([0.0, 1.0], "shape (D, 2)"),
        ([["a", "b"]], "expected numbers"),
        (np.zeros((0, 2)), "shape (D, 2)"),
    ],
)
def test_bad_bounds_raise_one_line_config_error(bounds: object, fragment: str) -> None:
    with pytest.raises(ConfigError) as info:
        check_bounds(bounds)  # type: ignore[arg-type]
    assert fragment in str(info.value)
    assert "\n" not in str(info.value)


def test_minimize_validates_bounds_before_running() -> None:
    with pytest.raises(ConfigError, match=r"bounds\[0\]"):
        RandomSearch().minimize(sphere, [[1.0, 0.0]], 10, np.random.default_rng(0))


def test_budget_below_initial_population_is_rejected() -> None:
    message = r"^sar: budget = 39 is below the initial population \(40\)$"
    with pytest.raises(ConfigError, match=message):
        SAR(population=20).minimize(sphere, BOX, 39, np.random.default_rng(0))
    with pytest.raises(ConfigError, match="budget"):
        RandomSearch().minimize(sphere, BOX, 0, np.random.default_rng(0))


def test_rng_must_be_a_generator() -> None:
    with pytest.raises(ConfigError, match="Generator"):
        RandomSearch().minimize(sphere, BOX, 10, 0)  # type: ignore[arg-type]


def test_objective_of_wrong_shape_is_reported() -> None:
    with pytest.raises(ConfigError, match="expected"):
        RandomSearch(population=4).minimize(lambda X: X, BOX, 10, np.random.default_rng(0))


def test_all_nonfinite_costs_give_the_finite_penalty() -> None:
    res = RandomSearch(population=4).minimize(
        lambda X: np.full(len(X), np.nan), BOX, 10, np.random.default_rng(0)
    )
    assert res.cost == NONFINITE_PENALTY
    assert res.nonfinite.all()
    np.testing.assert_array_equal(res.costs, NONFINITE_PENALTY)
    np.testing.assert_array_equal(res.x, res.candidates[0])


def test_finite_cost_above_penalty_still_beats_nonfinite() -> None:
    def fun(X: np.ndarray) -> np.ndarray:
        f = np.full(len(X), np.inf)
        f[-1] = 10 * NONFINITE_PENALTY
        return f

    res = RandomSearch(population=5).minimize(fun, BOX, 5, np.random.default_rng(0))
    assert res.cost == 10 * NONFINITE_PENALTY
    np.testing.assert_array_equal(res.x, res.candidates[-1])


def test_history_and_evaluations_are_consistent() -> None:
    res = SAR(population=5).minimize(sphere, BOX, 137, np.random.default_rng(3))
    h = res.history
    assert res.n_evaluations == 137 == len(res.candidates) == len(res.costs)
    assert h.n_evaluations[-1] == 137
    assert h.phase[:3] == ("init", "social", "individual")
    assert np.all(np.diff(h.best) <= 0)
    assert h.best[-1] == res.cost == res.costs.min()
    np.testing.assert_array_equal(res.x, res.candidates[np.argmin(res.costs)])
    starts = np.concatenate([[0], h.n_evaluations[:-1]])
    means = [res.costs[a:b].mean() for a, b in zip(starts, h.n_evaluations, strict=True)]
    np.testing.assert_allclose(h.mean, means)
    np.testing.assert_allclose(res.costs, sphere(res.candidates))


def test_callback_sees_every_batch_read_only() -> None:
    seen: list[IterationInfo] = []
    res = RandomSearch(population=8).minimize(
        sphere, BOX, 30, np.random.default_rng(1), callback=seen.append
    )
    assert [i.iteration for i in seen] == [0, 1, 2, 3]
    assert [len(i.costs) for i in seen] == [8, 8, 8, 6]
    assert [i.n_evaluations for i in seen] == [8, 16, 24, 30]
    assert seen[-1].best_cost == res.cost and seen[-1].budget == 30
    assert all(i.phase == "sample" for i in seen)
    with pytest.raises(ValueError):
        seen[0].candidates[0, 0] = 1.0
    with pytest.raises(ValueError):
        res.candidates[0, 0] = 1.0


def test_objective_receives_read_only_batches() -> None:
    def fun(X: np.ndarray) -> np.ndarray:
        X[0, 0] = 0.0
        return sphere(X)

    with pytest.raises(ValueError, match="read-only"):
        RandomSearch(population=4).minimize(fun, BOX, 10, np.random.default_rng(0))
