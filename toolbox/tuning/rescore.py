"""One design on many plants, each on its own noise realisation: per-plant scores.

The certificate's plants and the screened tuning's pool are scored this way:
plant ``i`` with the noise of ``seeds[i]``, :data:`CHUNK` plants (one
:class:`~toolbox.tuning.ensemble.Ensemble`, one simulator call per batch) at a
time; the chunk size does not change the result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolbox.config import Config
from toolbox.sim.compiled import PlantCase
from toolbox.tuning.ensemble import Ensemble
from toolbox.tuning.objective import TuningObjective
from toolbox.tuning.scores import on_cases
from toolbox.tuning.space import Array

#: Plants per batch of closed loops (each plant has its own noise, so its own inputs).
CHUNK = 64


@dataclass(frozen=True)
class CaseScores:
    """Every scenario of N plants for one design: metrics per scenario, each (N,),
    J per plant (N,) and the diverged flag per plant (N,)."""

    metrics: list[dict[str, Array]]
    costs: Array
    diverged: np.ndarray


def score_plants(
    objective: TuningObjective,
    cfg: Config,
    gains: Array,
    cases: tuple[PlantCase, ...],
    seeds: list[int],
    backend: str = "auto",
    threads: int | None = None,
    chunk: int = CHUNK,
) -> CaseScores:
    """One design ``gains`` (1, G) on plant ``i`` of ``cases`` with the noise of
    ``seeds[i]``, ``chunk`` plants (one :class:`~toolbox.tuning.ensemble.Ensemble`)
    at a time."""
    parts: list[list[dict[str, Array]]] = []
    costs, diverged = [], []
    for lo in range(0, len(cases), chunk):
        part = cases[lo : lo + chunk]
        n = len(part)
        ensemble = Ensemble(
            part,
            plants=tuple(range(lo, lo + n)),
            noise=tuple(range(n)),
            noise_seeds=tuple(seeds[lo : lo + n]),
        )
        scorer = on_cases(objective, cfg, ensemble, backend, threads)
        c = scorer.scenario_costs(gains)
        parts.append([dict(m) for m in c.metrics])
        costs.append(scorer.row_costs(c))
        diverged.append(c.diverged)
    metrics = [
        {name: np.concatenate([p[s][name] for p in parts]) for name in parts[0][s]}
        for s in range(len(parts[0]))
    ]
    return CaseScores(metrics, np.concatenate(costs), np.concatenate(diverged))
