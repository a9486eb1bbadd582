"""Warm start of an optimizer run (what each sweep run after the first uses)."""

from __future__ import annotations

import numpy as np
import pytest

from toolbox.errors import ConfigError
from toolbox.optim import OPTIMIZERS, make_optimizer
from toolbox.optim.functions import sphere

BOUNDS = [(-5.0, 5.0)] * 3


def run(name: str, initial: object = None, budget: int = 60):
    opt = make_optimizer(name, population=10)
    return opt.minimize(sphere, BOUNDS, budget, np.random.default_rng(7), initial=initial)


@pytest.mark.parametrize("name", list(OPTIMIZERS))
def test_seeds_replace_the_first_initial_points_and_nothing_else(name: str) -> None:
    plain = run(name)
    assert np.array_equal(run(name, None).candidates, plain.candidates)  # default: a plain run
    seeds = np.array([[0.0, 0.0, 0.0], [9.0, -9.0, 1.0]])  # the second is outside the box
    warm = run(name, seeds)
    X, X0 = warm.candidates, plain.candidates
    assert np.array_equal(X[:2], [[0.0, 0.0, 0.0], [5.0, -5.0, 1.0]])  # projected onto the box
    init = make_optimizer(name, population=10).initial_size(3)
    assert np.array_equal(X[2:init], X0[2:init])  # the rest of the population: the same draws
    assert warm.n_evaluations == 60 and warm.cost == 0.0  # counted; the seed at the optimum wins


def test_more_seeds_than_the_population_use_the_first() -> None:
    seeds = np.random.default_rng(1).uniform(-1.0, 1.0, size=(30, 3))
    res = run("gwo", seeds)
    assert np.array_equal(res.candidates[:10], seeds[:10])


@pytest.mark.parametrize("bad", [np.zeros((2, 2)), np.zeros(3), [[0.0, np.nan, 0.0]]])
def test_bad_seeds_are_a_one_line_error(bad: object) -> None:
    with pytest.raises(ConfigError, match="initial"):
        run("sar", bad)
