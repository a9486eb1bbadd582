"""The tuning objective ``J = mean over set points of RMSE (deg) + rho * TV rate`` (SPEC 3).

All candidates of one call see the same noise realisation (common random
numbers: the noise lives in the closed loop's scenario signals). A diverged
candidate costs the configured finite penalty and can never be the best.
Batches run on the compiled kernel when a C compiler is present (see
:mod:`toolbox.sim.compiled`), else on the numpy reference path; both agree to 1e-9.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np

from toolbox.errors import ConfigError
from toolbox.sim.compiled import (
    CompiledSimulator,
    ScenarioResult,
    compiled_available,
    numpy_results,
)
from toolbox.sim.setup import ClosedLoop
from toolbox.tuning.settings import ObjectiveSettings
from toolbox.tuning.space import Array, SearchSpace

Evaluator = Callable[[Array], list[ScenarioResult]]
BACKENDS = ("auto", "compiled", "numpy")


def make_evaluator(
    loop: ClosedLoop, backend: str = "auto", threads: int | None = None
) -> tuple[Evaluator, str]:
    """A batch evaluator of ``loop`` and the name of the backend it uses.

    Parameters
    ----------
    loop : ClosedLoop
        Plant, law and scenario inputs.
    backend : str
        ``auto`` (compiled when a C compiler is present), ``compiled`` or ``numpy``.
    threads : int, optional
        Threads of the compiled simulator (default: its own default). Results do
        not depend on it; the campaign uses 1 so that workers do not oversubscribe.
    """
    if backend not in BACKENDS:
        raise ConfigError(f"backend '{backend}' is unknown (allowed: {', '.join(BACKENDS)})")
    if threads is not None and threads < 1:
        raise ConfigError(f"threads = {threads!r} is out of range (allowed: >= 1)")
    if backend == "compiled" or (backend == "auto" and compiled_available(loop)):
        extra = {} if threads is None else {"threads": threads}
        return CompiledSimulator(loop, **extra).run, "compiled"
    return partial(numpy_results, loop), "numpy"


@dataclass(frozen=True)
class ScenarioCosts:
    """Per-scenario cost ingredients of a batch.

    ``rmse_deg`` and ``tv_rate_deg_s`` have shape (S, B); ``diverged`` shape (B,).
    """

    rmse_deg: Array
    tv_rate_deg_s: Array
    diverged: np.ndarray


@dataclass(frozen=True)
class TuningObjective:
    """Batch objective for the optimizers: candidates (B, D) -> costs (B,)."""

    loop: ClosedLoop
    space: SearchSpace
    settings: ObjectiveSettings
    evaluator: Evaluator
    backend: str

    def scenario_costs(self, gains: Array) -> ScenarioCosts:
        """RMSE and rudder TV rate of every scenario for gain rows (B, G)."""
        results = self.evaluator(gains)
        rmse = np.array([r.metrics["rmse_deg"] for r in results])
        tv = np.array([r.metrics["rudder_tv_rate_deg_s"] for r in results])
        diverged = np.any([r.diverged for r in results], axis=0)
        return ScenarioCosts(rmse, tv, diverged)

    def combine(self, c: ScenarioCosts) -> Array:
        """``J`` per candidate, shape (B,), penalty where diverged or non-finite."""
        J = c.rmse_deg.mean(axis=0) + self.settings.rho * c.tv_rate_deg_s.mean(axis=0)
        bad = c.diverged | ~np.isfinite(J)
        return np.where(bad, self.settings.penalty, J)

    def __call__(self, X: Array) -> Array:
        """Costs of candidates ``X`` (B, D)."""
        return self.combine(self.scenario_costs(self.space.to_gains(X)))
