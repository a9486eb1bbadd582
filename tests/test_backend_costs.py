"""The guarantee between backends, as documented: costs within a few ulps, same winners.

The compiled kernel and the numpy path are not bit-identical: their metric
accumulators sum in a different order. ``docs/performance.md`` states the
bound checked here (:data:`MAX_ULPS`).
"""

from __future__ import annotations

import numpy as np
import pytest

from toolbox.config import Config, config_from_dict
from toolbox.sim.compiled import find_compiler
from toolbox.tuning.run import make_objective, tune

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")

#: The documented bound on the cost difference between backends, in ulps.
MAX_ULPS = 64
SHORT = {
    "simulation": {
        "scenarios": ["short"],
        "custom": [{"name": "short", "kind": "step", "duration": 3.0, "command_deg": 20.0}],
    }
}


def ulps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance in units in the last place between finite float64 values of one sign."""
    assert np.isfinite(a).all() and np.isfinite(b).all() and (np.sign(a) == np.sign(b)).all()
    return np.abs(a.view(np.int64) - b.view(np.int64))


@pytest.mark.parametrize(
    ("cfg", "space", "n"),
    [(config_from_dict(SHORT), "paper", 64), (config_from_dict(SHORT), "full", 64),
     (Config(), "full", 12)],
)  # fmt: skip
def test_costs_differ_by_a_few_ulps_and_rank_alike(cfg: Config, space: str, n: int) -> None:
    costs = {}
    for backend in ("numpy", "compiled"):
        objective = make_objective(cfg, "sosmc", space, backend=backend, threads=1)
        assert objective.backend == backend
        bounds = objective.space.bounds
        x = bounds[:, 0] + np.random.default_rng(3).random((n, len(bounds))) * np.ptp(bounds, 1)
        costs[backend] = objective(x)
    diff = ulps(costs["numpy"], costs["compiled"])
    assert diff.max() <= MAX_ULPS
    assert diff.max() > 0  # not bit-identical: if this fails, tighten the docs
    assert (np.argsort(costs["numpy"]) == np.argsort(costs["compiled"])).all()


def test_tuning_picks_the_same_winner_on_both_backends() -> None:
    cfg = config_from_dict(SHORT)
    runs = {
        b: tune(cfg, optimizer="sar", space="paper", budget=200, population=10, seed=1, backend=b)
        for b in ("numpy", "compiled")
    }
    numpy_run, compiled_run = runs["numpy"], runs["compiled"]
    assert numpy_run.best_gains.tobytes() == compiled_run.best_gains.tobytes()
    assert ulps(np.array([numpy_run.cost]), np.array([compiled_run.cost])).max() <= MAX_ULPS
