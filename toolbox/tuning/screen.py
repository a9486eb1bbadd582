"""Screened restarts: several tunings, the one that holds best on further tuning plants kept.

With ``[robust] screen_members = P > 0`` the tuning runs ``screen_restarts = R``
times with the budget split evenly between them (restart ``k`` seeded
``default_rng([tuning.seed, k])``, restart 0 ``default_rng(tuning.seed)``), and
each restart's winner is checked, plant by plant, on its M tuning members and on
a pool of P further plants of the **tuning** stream (members ``M .. M + P - 1``,
each on its own tuning noise realisation, seed ``simulation.seed + 2000000 + m``)
against the tuning constraint (the limits less ``tuning_margin``). The kept
winner is the one that breaks it on the fewest of these M + P tuning plants
(an estimate of its violation probability from tuning data), then the one of
lowest J.

Why: minimising J pushes a design onto the boundary of the constraint of the
plants it sees, and different restarts end on different parts of that boundary;
some hold on the rest of the box, some do not (on the validation set, restarts
of one configuration broke a requirement on 0.9 % to 7.4 % of the plants). The
pool is tuning data, so choosing among the restarts on it leaves the
validation set and the certificate unseen. Every run spends exactly the
configured budget (a fair comparison); the pool costs ``R P`` simulations of one
design, outside the FE count.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from toolbox.config import Config
from toolbox.errors import ConfigError
from toolbox.optim.base import Optimizer
from toolbox.optim.result import History, IterationInfo, OptimizeResult
from toolbox.requirements import evaluate
from toolbox.sim.compiled import PlantCase
from toolbox.tuning.ensemble import TUNING_STREAM, draw_members
from toolbox.tuning.objective import TuningObjective
from toolbox.tuning.rescore import score_plants
from toolbox.tuning.scores import TUNING_SEED_OFFSET, case_needs, known_needs
from toolbox.tuning.space import Array


@dataclass(frozen=True)
class Pool:
    """Further tuning plants: cases, their plant labels and noise seeds."""

    cases: tuple[PlantCase, ...]
    ids: tuple[int, ...]
    seeds: tuple[int, ...]


def check_screen(cfg: Config) -> None:
    """The screening settings fit the run: a tuning ensemble, a budget to split."""
    r, t = cfg.robust, cfg.tuning
    if not r.screen_members:
        return
    if r.members < 1:
        raise ConfigError(
            "robust.screen_members needs a tuning ensemble (robust.members >= 1), got members = 0"
        )
    if t.budget < r.screen_restarts * t.population:
        raise ConfigError(
            f"tuning.budget = {t.budget} is too small for robust.screen_restarts = "
            f"{r.screen_restarts} restarts of population {t.population} (allowed: budget >= "
            f"{r.screen_restarts * t.population})"
        )


def check_restart_budget(cfg: Config, optimizer: Optimizer, dim: int) -> None:
    """Every restart's share of the budget covers ``optimizer``'s initial batch in
    ``dim`` dimensions (one line naming the budget and the restarts otherwise)."""
    r, t = cfg.robust, cfg.tuning
    if not r.screen_members:
        return
    init = optimizer.initial_size(dim)
    share = min(budgets(t.budget, r.screen_restarts))
    if share < init:
        raise ConfigError(
            f"tuning.budget = {t.budget} split over robust.screen_restarts = "
            f"{r.screen_restarts} restarts gives {share} FEs each, below {optimizer.name}'s "
            f"initial population ({init}) (allowed: budget >= {r.screen_restarts * init})"
        )


def member_pool(objective: TuningObjective) -> Pool:
    """The tuning cases of ``objective`` as a :class:`Pool` (each on its realisation's seed)."""
    ens = objective.ensemble
    assert ens is not None, "screening needs a tuning ensemble (check_screen)"
    noise = ens.noise or (0,) * ens.size
    return Pool(ens.cases, ens.plant_ids, tuple(ens.noise_seeds[k] for k in noise))


def draw_pool(cfg: Config, controller: str) -> Pool:
    """Members ``M .. M + P - 1`` of the tuning stream, member m on the tuning noise seed
    ``simulation.seed + TUNING_SEED_OFFSET + m`` (no tuning case uses it: those have
    realisations below M)."""
    r = cfg.robust
    plants = draw_members(cfg, controller, r.members + r.screen_members, TUNING_STREAM)
    ids = tuple(range(r.members, r.members + r.screen_members))
    seeds = tuple(cfg.simulation.seed + TUNING_SEED_OFFSET + m for m in ids)
    return Pool(plants[r.members :], ids, seeds)


def pool_violations(
    objective: TuningObjective,
    cfg: Config,
    gains: Array,
    pool: Pool,
    backend: str,
    threads: int | None,
    needs: list[float] | None = None,
) -> Array:
    """Tuning-constraint violation (the limits less ``tuning_margin``) of one design
    ``gains`` (1, G) on every pool plant (P,); ``needs``: the pool's
    :func:`~toolbox.tuning.scores.case_needs` when already computed."""
    scores = score_plants(objective, cfg, gains, pool.cases, list(pool.seeds), backend, threads)
    needs = case_needs(cfg, pool.cases) if needs is None else needs
    need = np.tile(needs, (len(scores.metrics), 1))
    return evaluate(cfg.requirements.for_tuning(), scores.metrics, None, need).violation


def _shifted(
    callback: Callable[[IterationInfo], Any] | None, offset: int, budget: int
) -> Callable[[IterationInfo], Any] | None:
    """``callback`` seeing the FEs of every restart before this one added."""
    if callback is None:
        return None
    return lambda info: callback(
        replace(info, n_evaluations=info.n_evaluations + offset, budget=budget)
    )


def merge(results: list[OptimizeResult], best: OptimizeResult) -> OptimizeResult:
    """One result of the restarts: the winner ``best`` (one of them), every restart's
    history and evaluations in order (FEs cumulative, phases tagged ``r<k>:``)."""
    offsets = np.cumsum([0] + [r.n_evaluations for r in results])
    h = [r.history for r in results]
    history = History(
        np.concatenate([x.best for x in h]),
        np.concatenate([x.mean for x in h]),
        np.concatenate([x.n_evaluations + o for x, o in zip(h, offsets, strict=False)]),
        tuple(f"r{k}:{p}" for k, x in enumerate(h) for p in x.phase),
        np.concatenate([x.best_violation for x in h]),
    )
    viol = [r.violations for r in results]
    return replace(
        best,
        n_evaluations=int(offsets[-1]),
        history=history,
        candidates=np.concatenate([r.candidates for r in results]),
        costs=np.concatenate([r.costs for r in results]),
        nonfinite=np.concatenate([r.nonfinite for r in results]),
        violations=None if any(v is None for v in viol) else np.concatenate(viol),  # type: ignore[arg-type]
    )


def _violators(entry: dict[str, Any]) -> int:
    """Tuning plants (members and pool) a restart's winner violates."""
    return int(entry["member_violators"] + entry["pool_violators"])


def budgets(total: int, restarts: int) -> list[int]:
    """``total`` FEs split over ``restarts`` as evenly as possible (the first get the rest)."""
    base, rest = divmod(total, restarts)
    return [base + (k < rest) for k in range(restarts)]


def screened_minimize(
    objective: TuningObjective,
    cfg: Config,
    opt: Optimizer,
    callback: Callable[[IterationInfo], Any] | None = None,
    backend: str = "auto",
    threads: int | None = None,
) -> tuple[OptimizeResult, dict[str, Any]]:
    """Screened restarts (module docstring); the merged result and the ``screen`` block
    of ``in_sample``: ``pool, restarts, kept`` (the restart kept), and per restart
    (``log``) its ``budget, cost, violation`` (the constraint on the tuning
    members), ``member_violators`` and ``pool_violators`` (tuning members and pool
    plants on which the winner breaks the tuning constraint)."""
    r, t = cfg.robust, cfg.tuning
    pool, members = draw_pool(cfg, objective.loop.law.name), member_pool(objective)
    pool_needs = case_needs(cfg, pool.cases)
    member_needs = known_needs(objective.constraint, cfg, members.cases)
    if member_needs is None:
        member_needs = case_needs(cfg, members.cases)
    results: list[OptimizeResult] = []
    log: list[dict[str, Any]] = []
    for k, budget in enumerate(budgets(t.budget, r.screen_restarts)):
        seed: Any = t.seed if k == 0 else [t.seed, k]
        res = opt.minimize(
            objective.evaluate,
            objective.space.bounds,
            budget,
            np.random.default_rng(seed),
            _shifted(callback, sum(x.n_evaluations for x in results), t.budget),
            history_limit=t.history_limit,
        )
        results.append(res)
        winner = objective.space.to_gains(res.x)
        cv = pool_violations(objective, cfg, winner, pool, backend, threads, pool_needs)
        own = pool_violations(objective, cfg, winner, members, backend, threads, member_needs)
        log.append({"restart": k, "budget": budget, "cost": res.cost, "violation": res.violation,
                    "member_violators": int((own > 0).sum()),
                    "pool_violators": int((cv > 0).sum())})  # fmt: skip
    kept = min(range(len(results)), key=lambda k: (_violators(log[k]), log[k]["cost"], k))
    info = {"pool": r.screen_members, "restarts": r.screen_restarts, "kept": kept, "log": log}
    return merge(results, results[kept]), info
