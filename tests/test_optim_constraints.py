"""Feasibility rules (Deb 2000) in every optimizer: constrained optima, unchanged free runs."""

from __future__ import annotations

import numpy as np
import pytest

from toolbox.errors import ConfigError
from toolbox.optim import BASELINES, OPTIMIZERS, Scored, make_optimizer
from toolbox.optim.feasibility import F_CAP, selection_key
from toolbox.optim.result import NONFINITE_PENALTY

ALL = sorted(OPTIMIZERS) + sorted(BASELINES)
BOX = [[-5.0, 5.0], [-5.0, 5.0]]


def sphere(X: np.ndarray) -> np.ndarray:
    return np.sum(X**2, axis=1)


def constrained_sphere(X: np.ndarray) -> Scored:
    """Sphere with ``x0 + x1 >= 2``: the unconstrained optimum (0, 0) is excluded; the
    constrained one is (1, 1) with f = 2."""
    return Scored(sphere(X), np.maximum(0.0, 2.0 - X.sum(axis=1)))


@pytest.mark.parametrize("name", ALL)
def test_every_optimizer_ends_feasible_near_the_constrained_optimum(name: str) -> None:
    res = make_optimizer(name).minimize(constrained_sphere, BOX, 3000, np.random.default_rng(0))
    assert res.violation == 0.0 and res.feasible
    assert res.x.sum() >= 2.0
    tol = 0.5 if name in BASELINES else 0.1
    assert res.cost == pytest.approx(2.0, abs=tol)
    assert np.linalg.norm(res.x - 1.0) < (1.0 if name in BASELINES else 0.35)


@pytest.mark.parametrize("name", ALL)
def test_zero_violations_change_nothing(name: str) -> None:
    """An unconstrained run, told no violation or only zeros, is bit-identical."""
    opt = make_optimizer(name)
    plain = opt.minimize(sphere, BOX, 600, np.random.default_rng(3))
    zeros = opt.minimize(
        lambda X: Scored(sphere(X), np.zeros(len(X))), BOX, 600, np.random.default_rng(3)
    )
    assert np.array_equal(plain.candidates, zeros.candidates)
    assert np.array_equal(plain.history.best, zeros.history.best)
    assert plain.cost == zeros.cost and plain.violation == 0.0


def test_feasible_beats_infeasible_and_violations_rank_infeasible() -> None:
    f = np.array([5.0, 1.0, 0.5, 9.0])
    cv = np.array([0.0, 0.2, 0.1, 0.0])
    key = selection_key(f, cv)
    assert list(np.argsort(key, kind="stable")) == [0, 3, 2, 1]
    assert key[3] < key[2], "a feasible candidate beats any infeasible one"
    assert key[2] < key[1], "infeasible ones compare by total violation, not cost"
    nan = selection_key(np.array([1.0, 1.0]), np.array([np.nan, 1e100]))
    assert nan[0] > nan[1], "a NaN violation ranks worst"
    assert F_CAP == NONFINITE_PENALTY


def test_ask_tell_reports_the_best_by_the_rules() -> None:
    run = make_optimizer("random", population=4).start(BOX, 8, np.random.default_rng(0))
    run.ask()
    run.tell(np.array([0.1, 3.0, 2.0, 4.0]), np.array([1.0, 0.5, 0.0, 0.0]))
    run.ask()
    info = run.tell(np.array([0.0, 0.0, 0.0, 0.0]), np.array([2.0, 0.3, 0.4, 9.0]))
    res = run.result()
    assert res.cost == 2.0 and res.violation == 0.0, "the cheaper infeasible ones do not win"
    assert info.best_violation == 0.0 and info.best_cost == 2.0
    assert res.violations.tolist() == [1.0, 0.5, 0.0, 0.0, 2.0, 0.3, 0.4, 9.0]


def test_all_infeasible_keeps_the_least_violated() -> None:
    run = make_optimizer("random", population=3).start(BOX, 3, np.random.default_rng(0))
    run.ask()
    run.tell(np.array([1.0, 5.0, 0.0]), np.array([0.7, 0.2, 0.9]))
    res = run.result()
    assert res.cost == 5.0 and res.violation == 0.2 and not res.feasible


def test_negative_or_misshaped_violations_are_refused() -> None:
    run = make_optimizer("random", population=2).start(BOX, 4, np.random.default_rng(0))
    run.ask()
    with pytest.raises(ConfigError, match=">= 0"):
        run.tell(np.zeros(2), np.array([0.0, -1.0]))
    with pytest.raises(ConfigError, match="shape"):
        run.tell(np.zeros(2), np.zeros(3))


def test_history_says_when_the_best_so_far_became_feasible() -> None:
    res = make_optimizer("ga").minimize(constrained_sphere, BOX, 600, np.random.default_rng(1))
    cv = res.history.best_violation
    assert cv.shape == res.history.best.shape and cv[-1] == 0.0 == res.violation
    first = int(np.flatnonzero(cv == 0.0)[0])
    assert np.all(cv[first:] == 0.0)  # once feasible, the best stays feasible
    # from then on the best-so-far cost never rises (before it may: it is the least violating)
    assert np.all(np.diff(res.history.best[first:]) <= 0.0)
    free = make_optimizer("ga").minimize(sphere, BOX, 600, np.random.default_rng(1))
    assert np.all(free.history.best_violation == 0.0)
