"""The ask/tell face of the optimizers: the same run as minimize(), driven by the user."""

from __future__ import annotations

import numpy as np
import pytest

from toolbox.errors import ConfigError
from toolbox.optim import OPTIMIZERS, make_optimizer
from toolbox.optim.functions import rastrigin, sphere

BOX = np.array([[-5.0, 5.0]] * 3)


@pytest.mark.parametrize("name", list(OPTIMIZERS))
def test_ask_tell_loop_is_bit_identical_to_minimize(name: str) -> None:
    opt = make_optimizer(name, population=10)
    ref = opt.minimize(rastrigin, BOX, 337, np.random.default_rng(4))
    run = opt.start(BOX, 337, np.random.default_rng(4))
    batches = 0
    while not run.done:
        X = run.ask()
        assert not X.flags.writeable
        run.tell(rastrigin(X))
        batches += 1
    res = run.result()
    assert res.n_evaluations == 337 == run.n_evaluations
    assert batches == len(res.history.best)
    np.testing.assert_array_equal(res.x, ref.x)
    np.testing.assert_array_equal(res.candidates, ref.candidates)
    np.testing.assert_array_equal(res.history.best, ref.history.best)
    assert res.cost == ref.cost


def test_asking_twice_returns_the_pending_batch_and_the_last_batch_is_cut() -> None:
    run = make_optimizer("ga", population=8).start(BOX, 20, np.random.default_rng(0))
    first = run.ask()
    np.testing.assert_array_equal(run.ask(), first)
    sizes = []
    while not run.done:
        X = run.ask()
        sizes.append(len(X))
        info = run.tell(sphere(X))
    assert sum(sizes) == 20 and sizes[-1] == 4
    assert info.n_evaluations == 20 and run.last is info


def test_misuse_is_reported() -> None:
    run = make_optimizer("sar", population=5).start(BOX, 10, np.random.default_rng(0))
    with pytest.raises(ConfigError, match="without a pending ask"):
        run.tell(np.zeros(10))
    with pytest.raises(RuntimeError, match="no batch was told"):
        run.result()
    X = run.ask()
    with pytest.raises(ConfigError, match="expected"):
        run.tell(np.zeros(len(X) + 1))
    run.tell(sphere(X))
    assert run.done
    with pytest.raises(RuntimeError, match="budget is spent"):
        run.ask()
    assert run.result().n_evaluations == 10
