"""What a tuning run would cost, checked before it starts: FEs, memory and time.

One FE simulates every scenario of ``[simulation]`` on every case of the
``[robust]`` ensemble (plants x noise realisations). A request that could not
finish (a budget below the initial population, a history beyond memory, more
candidate-steps than :data:`toolbox.resources.TIME_LIMIT_S` allows even at
:data:`toolbox.resources.FASTEST_STEPS_PER_S`) is refused with one line before
anything is created (``docs/configuration.md``, "Checks every command shares").
"""

from __future__ import annotations

import math

from toolbox.config import Config
from toolbox.optim.base import Optimizer
from toolbox.resources import check_steps


def cases(cfg: Config) -> int:
    """Closed loops one FE simulates per scenario: plants x noise realisations."""
    r = cfg.robust
    return max(1, r.members) * (r.realisations if r.noise_pairing == "all" else 1)


def steps_per_evaluation(cfg: Config) -> int:
    """Integration steps one FE simulates: cases x the steps of every tuning scenario."""
    sim = cfg.simulation
    steps = sum(math.ceil(sim.available[n].duration / sim.dt) for n in sim.scenarios)
    return cases(cfg) * steps


def check_size(cfg: Config, optimizer: Optimizer, dim: int, runs: int = 1) -> None:
    """Refuse up front ``runs`` tuning runs of ``[tuning] budget`` FEs in ``dim``
    dimensions that could not finish (the module's rules; one line naming the size)."""
    t = cfg.tuning
    optimizer.check_run(t.budget, dim, t.history_limit)
    steps = steps_per_evaluation(cfg)
    runs_text = f"{runs} runs x " if runs > 1 else ""
    check_steps(
        float(runs) * t.budget * steps, f"tuning ({runs_text}{t.budget} FEs x {steps} steps)"
    )
