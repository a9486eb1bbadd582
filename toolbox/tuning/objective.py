"""The tuning objective ``J = mean over set points of RMSE (deg) + rho * TV rate`` (SPEC 3).

All candidates of one call see the same noise realisation (common random
numbers: the noise lives in the closed loop's scenario signals). A diverged
candidate costs the configured finite penalty and can never be the best.
Batches run on the compiled kernel when a C compiler is present (see
:mod:`toolbox.sim.compiled`), else on the numpy reference path; both agree to 1e-9.

With a plant ensemble (:class:`~toolbox.tuning.ensemble.Ensemble`, ``[robust]
members > 0``) every candidate runs on every member in the same call and
``J_b = agg_m J_bm`` (mean, worst or CVaR over the members); a candidate that
diverges on any member costs the penalty. With a ``constraint``, the objective
also returns the total violation per candidate (:meth:`TuningObjective.evaluate`),
which the optimizers handle by feasibility rules (:mod:`toolbox.optim.feasibility`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from toolbox.config_io import require_int
from toolbox.errors import ConfigError
from toolbox.optim.feasibility import Scored
from toolbox.sim.compiled import (
    CompiledSimulator,
    ScenarioResult,
    compiled_available,
    numpy_results,
)
from toolbox.sim.setup import ClosedLoop
from toolbox.tuning.ensemble import Ensemble, member_metrics
from toolbox.tuning.settings import ObjectiveSettings
from toolbox.tuning.space import Array, SearchSpace

#: Batch simulator: gain rows (R, G) and optionally one plant per row -> per-scenario results.
Evaluator = Callable[..., list[ScenarioResult]]
#: Constraint: one metrics dict per scenario x plant (each value (B,)) -> violations (B,) >= 0.
Constraint = Callable[[Sequence[Mapping[str, Array]]], ArrayLike]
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
    if threads is not None:
        require_int("tuning", "threads", threads, 1)
    if backend == "compiled" or (backend == "auto" and compiled_available(loop)):
        extra: dict[str, Any] = {} if threads is None else {"threads": threads}
        return CompiledSimulator(loop, **extra), "compiled"
    return partial(numpy_results, loop), "numpy"


@dataclass(frozen=True)
class ScenarioCosts:
    """Per-scenario cost ingredients of R simulated rows (R = B, or B M on an ensemble).

    ``rmse_deg`` and ``tv_rate_deg_s`` have shape (S, R); ``diverged`` shape (R,);
    ``metrics`` holds every metric of every scenario (one dict per scenario, each (R,)).
    """

    rmse_deg: Array
    tv_rate_deg_s: Array
    diverged: np.ndarray
    metrics: tuple[dict[str, Array], ...] = ()


@dataclass(frozen=True)
class TuningObjective:
    """Batch objective for the optimizers: candidates (B, D) -> costs (B,).

    Attributes
    ----------
    ensemble : Ensemble, optional
        Member plants and aggregation rule; None: the closed loop's (nominal) plant.
    constraint : callable, optional
        Violations from the metrics of every scenario x plant (see :data:`Constraint`);
        None: unconstrained.
    noise_evaluators : tuple of Evaluator
        Evaluators of the closed loop on further noise realisations: entry ``k - 1``
        simulates the cases of realisation ``k`` of ``ensemble.noise`` (realisation
        0 is ``evaluator``).
    """

    loop: ClosedLoop
    space: SearchSpace
    settings: ObjectiveSettings
    evaluator: Evaluator
    backend: str
    ensemble: Ensemble | None = None
    constraint: Constraint | None = None
    noise_evaluators: tuple[Evaluator, ...] = ()

    @property
    def steps_per_evaluation(self) -> int:
        """Closed-loop steps one evaluation (FE) simulates: cases x steps of every scenario."""
        return self.members * sum(sig.n_steps for sig in self.loop.signals)

    @property
    def members(self) -> int:
        """Plants per candidate (1 without an ensemble)."""
        return 1 if self.ensemble is None else self.ensemble.size

    def results(self, gains: Array) -> list[ScenarioResult]:
        """Every gain row (B, G) on every member, rows candidate-major: one simulator call
        (one per noise realisation with ``[robust] noise_seeds > 1``)."""
        if self.ensemble is None:
            return self.evaluator(gains)
        return self.ensemble.run((self.evaluator, *self.noise_evaluators), gains)

    def scenario_costs(self, gains: Array) -> ScenarioCosts:
        """RMSE, rudder TV rate and all metrics of every scenario for gain rows (B, G)."""
        results = self.results(gains)
        rmse = np.array([r.metrics["rmse_deg"] for r in results])
        tv = np.array([r.metrics["rudder_tv_rate_deg_s"] for r in results])
        diverged = np.any([r.diverged for r in results], axis=0)
        return ScenarioCosts(rmse, tv, diverged, tuple(r.metrics for r in results))

    def row_costs(self, c: ScenarioCosts) -> Array:
        """``J`` per simulated row, shape (R,), penalty where diverged or non-finite."""
        J, bad = self._raw_costs(c)
        return np.where(bad, self.settings.penalty, J)

    def _raw_costs(self, c: ScenarioCosts) -> tuple[Array, np.ndarray]:
        """``J`` per row before the penalty (R,) and where it is diverged or non-finite (R,)."""
        J = c.rmse_deg.mean(axis=0) + self.settings.rho * c.tv_rate_deg_s.mean(axis=0)
        return J, c.diverged | ~np.isfinite(J)

    def member_costs(self, c: ScenarioCosts) -> Array:
        """``J_bm`` of every candidate on every member, shape (B, M) (M = 1 without ensemble)."""
        return self.row_costs(c).reshape(-1, self.members)

    def combine(self, c: ScenarioCosts) -> Array:
        """``J`` per candidate, shape (B,): aggregated over the members, penalty where any
        member diverged or was non-finite."""
        if self.ensemble is None:
            return self.row_costs(c)
        _, bad = self._raw_costs(c)
        worst = np.any(bad.reshape(-1, self.members), axis=1)
        return np.where(worst, self.settings.penalty, self.ensemble.combine(self.member_costs(c)))

    def scenario_rmse(self, c: ScenarioCosts) -> Array:
        """RMSE per scenario and candidate, shape (S, B): the mean over the members."""
        return c.rmse_deg.reshape(len(c.rmse_deg), -1, self.members).mean(axis=-1)

    def case_metrics(self, c: ScenarioCosts) -> list[dict[str, Array]]:
        """One metrics dict per scenario x plant (scenario-major), each of shape (B,)."""
        return member_metrics(c.metrics, self.members) if self.ensemble else list(c.metrics)

    def case_labels(self) -> list[str]:
        """Names of the :meth:`case_metrics` entries: the scenario, and the plant if any."""
        names = [s.name for s in self.loop.signals]
        if self.ensemble is None:
            return names
        tags = self.ensemble.case_tags()
        return [f"{n}, {tag}" for n in names for tag in tags]

    def violation(self, c: ScenarioCosts) -> Array | None:
        """Total constraint violation per candidate (B,), or None without a constraint."""
        if self.constraint is None:
            return None
        return np.asarray(self.constraint(self.case_metrics(c)), dtype=float)

    def evaluate(self, X: Array) -> Scored:
        """Costs and violations of candidates ``X`` (B, D), one simulator call."""
        c = self.scenario_costs(self.space.to_gains(X))
        return Scored(self.combine(c), self.violation(c))

    def __call__(self, X: Array) -> Array:
        """Costs of candidates ``X`` (B, D)."""
        return self.combine(self.scenario_costs(self.space.to_gains(X)))
