"""Screened tuning: constraint cases generated from a pool of further tuning plants.

A scenario method with constraint generation (Calafiore and Campi's scenario
approach, sampled iteratively as in sequential randomised algorithms for robust
design): with ``[robust] screen_members = P > 0`` the tuning runs in
``screen_rounds + 1`` rounds. After each round but the last, the round's
winner is checked on a pool of P further plants of the **tuning** stream
(members ``M .. M + P - 1``, each on its own tuning noise realisation, seed
``simulation.seed + 2000000 + m``) against the tuning constraint (the limits less
``tuning_margin``); the ``screen_add`` pool cases it violates most join the
constraint cases of the next round, which starts from the best designs so far
(warm start). The cost stays the ``[robust]`` aggregate over the M tuning members
(the added cases constrain, they do not weigh the cost), so J in sample keeps
its meaning. Round 0 has ``budget - screen_rounds * screen_budget`` FEs, every
later round ``screen_budget``, whether or not it found a violator, so every run
spends exactly the configured budget (a fair comparison). The pool is tuning
data: validation and certificate plants are never drawn here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from toolbox.config import Config
from toolbox.errors import ConfigError
from toolbox.optim.base import Optimizer
from toolbox.optim.feasibility import Scored
from toolbox.optim.result import History, IterationInfo, OptimizeResult
from toolbox.requirements import evaluate
from toolbox.sim.compiled import PlantCase
from toolbox.tuning.ensemble import TUNING_STREAM, Ensemble, aggregate, draw_members
from toolbox.tuning.objective import TuningObjective
from toolbox.tuning.scores import TUNING_SEED_OFFSET, RequirementConstraint, case_needs, on_cases
from toolbox.tuning.space import Array


@dataclass(frozen=True)
class CostOnMembers:
    """Batch objective over an ensemble whose first ``members`` cases carry the cost
    (the ``[robust]`` aggregate) and all of whose cases carry the constraint."""

    objective: TuningObjective
    members: int

    def evaluate(self, X: Array) -> Scored:
        """Costs and violations of candidates ``X`` (B, D), one simulator call per realisation."""
        o = self.objective
        c = o.scenario_costs(o.space.to_gains(X))
        J = o.member_costs(c)
        bad = np.any(o.settings.penalty <= J, axis=1)
        ens = o.ensemble
        assert ens is not None
        cost = aggregate(J[:, : self.members], ens.rule, ens.alpha)
        return Scored(np.where(bad, o.settings.penalty, cost), o.violation(c))


@dataclass(frozen=True)
class Pool:
    """Plants the screening may add: cases, their plant labels and noise seeds."""

    cases: tuple[PlantCase, ...]
    ids: tuple[int, ...]
    seeds: tuple[int, ...]

    def needs(self, cfg: Config) -> list[float]:
        """The ``p2p_basis`` need of every pool plant (:func:`.scores.case_needs`)."""
        return case_needs(cfg, self.cases)

    def without(self, drop: list[int]) -> Pool:
        """The pool less the entries at positions ``drop``."""
        keep = [i for i in range(len(self.cases)) if i not in set(drop)]
        return Pool(
            tuple(self.cases[i] for i in keep),
            tuple(self.ids[i] for i in keep),
            tuple(self.seeds[i] for i in keep),
        )


def check_screen(cfg: Config) -> None:
    """The screening settings fit the run: members to screen from, a budget to split."""
    r, budget = cfg.robust, cfg.tuning.budget
    if not r.screen_members:
        return
    if r.members < 1:
        raise ConfigError(
            "robust.screen_members needs a tuning ensemble (robust.members >= 1), got members = 0"
        )
    if r.screen_rounds * r.screen_budget >= budget:
        raise ConfigError(
            f"robust.screen_rounds x screen_budget = {r.screen_rounds} x {r.screen_budget} "
            f"leaves no FEs of tuning.budget = {budget} for round 0 (allowed: product < budget)"
        )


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
) -> Array:
    """Tuning-constraint violation (the limits less ``tuning_margin``) of one design
    ``gains`` (1, G) on every pool plant (P,)."""
    from toolbox.certificate.run import score_plants

    scores = score_plants(objective, cfg, gains, pool.cases, list(pool.seeds), backend, threads)
    need = np.tile(pool.needs(cfg), (len(scores.metrics), 1))
    return evaluate(cfg.requirements.for_tuning(), scores.metrics, None, need).violation


def with_cases(
    base: Ensemble, cases: list[PlantCase], ids: list[int], seeds: list[int]
) -> Ensemble:
    """``base`` plus ``cases`` (plant labels ``ids``), each on a realisation of its own."""
    k0 = len(base.noise_seeds)
    noise = base.noise or (0,) * base.size
    return Ensemble(
        base.cases + tuple(cases),
        base.rule,
        base.alpha,
        base.plant_ids + tuple(ids),
        tuple(noise) + tuple(range(k0, k0 + len(cases))),
        base.noise_seeds + tuple(seeds),
    )


def best_rows(res: OptimizeResult, count: int) -> Array:
    """The ``count`` best distinct evaluated points of ``res`` by the feasibility rules
    (least violation first, then cost): the warm start of the next round."""
    cv = res.violations if res.violations is not None else np.zeros(len(res.costs))
    order = np.lexsort((res.costs, cv))
    _, first = np.unique(res.candidates[order], axis=0, return_index=True)
    return res.candidates[order[np.sort(first)][:count]]


def _shifted(
    callback: Callable[[IterationInfo], Any] | None, offset: int, budget: int
) -> Callable[[IterationInfo], Any] | None:
    """``callback`` seeing the FEs of every round before this one added."""
    if callback is None:
        return None
    return lambda info: callback(
        replace(info, n_evaluations=info.n_evaluations + offset, budget=budget)
    )


def merge(results: list[OptimizeResult], best: OptimizeResult) -> OptimizeResult:
    """One result of the rounds: the winner ``best`` (one of them), every round's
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


def screened_minimize(
    objective: TuningObjective,
    cfg: Config,
    opt: Optimizer,
    callback: Callable[[IterationInfo], Any] | None = None,
    backend: str = "auto",
    threads: int | None = None,
) -> tuple[OptimizeResult, dict[str, Any]]:
    """Tune in rounds with screening (module docstring); the merged result and the
    ``screen`` block of ``in_sample``: ``pool, rounds, add, round_budget, added``
    (plant labels kept as constraints), ``discarded`` (added plants no design of
    their round met: sampling and discarding), ``log`` (per round: ``pool,
    violators, added``), ``final_pool`` and ``final_violators`` (the winner's
    violated pool plants at the end).

    A round's winner replaces the previous one only if it meets every constraint
    case (or none did before); otherwise the plants that round added are
    discarded (the design cannot meet them together with the others) and the
    search goes on from the previous winner.
    """
    r, t = cfg.robust, cfg.tuning
    base = objective.ensemble
    assert base is not None, "screening needs a tuning ensemble (check_screen)"
    pool = draw_pool(cfg, objective.loop.law.name)
    kept: list[tuple[PlantCase, int, int]] = []
    pending: list[tuple[PlantCase, int, int]] = []
    discarded: list[int] = []
    results: list[OptimizeResult] = []
    log: list[dict[str, Any]] = []
    best: OptimizeResult | None = None
    initial = None
    for k in range(r.screen_rounds + 1):
        budget = t.budget - r.screen_rounds * r.screen_budget if k == 0 else r.screen_budget
        offset = sum(x.n_evaluations for x in results)
        res = opt.minimize(
            _round_objective(objective, cfg, base, kept + pending, backend, threads).evaluate,
            objective.space.bounds,
            budget,
            np.random.default_rng(t.seed if k == 0 else [t.seed, k]),
            _shifted(callback, offset, t.budget),
            history_limit=t.history_limit,
            initial=initial,
        )
        results.append(res)
        if best is None or res.violation == 0.0 or best.violation > 0.0:
            best, kept = res, kept + pending
        else:
            discarded += [pid for _, pid, _ in pending]
            log[-1]["discarded"] = [pid for _, pid, _ in pending]
        if k == r.screen_rounds:
            break
        cv = pool_violations(
            objective, cfg, objective.space.to_gains(best.x), pool, backend, threads
        )
        worst = [int(i) for i in np.argsort(-cv, kind="stable")[: r.screen_add] if cv[i] > 0]
        pending = [(pool.cases[i], pool.ids[i], pool.seeds[i]) for i in worst]
        log.append({"round": k, "pool": len(pool.cases), "violators": int((cv > 0).sum()),
                    "added": [pool.ids[i] for i in worst]})  # fmt: skip
        pool = pool.without(worst)
        initial = best_rows(best, 2 * t.population)
    assert best is not None
    final = pool_violations(
        objective, cfg, objective.space.to_gains(best.x), pool, backend, threads
    )
    info = {
        "pool": r.screen_members,
        "rounds": r.screen_rounds,
        "add": r.screen_add,
        "round_budget": r.screen_budget,
        "added": [pid for _, pid, _ in kept],
        "discarded": discarded,
        "cases": base.size + len(kept),
        "log": log,
        "final_pool": len(pool.cases),
        "final_violators": int((final > 0).sum()),
    }
    return merge(results, best), info


def _round_objective(
    objective: TuningObjective,
    cfg: Config,
    base: Ensemble,
    extra: list[tuple[PlantCase, int, int]],
    backend: str,
    threads: int | None,
) -> Any:
    """The objective of a round: ``objective`` itself, or with the ``extra`` cases
    (plant, label, noise seed) as constraints beside the cost's tuning members."""
    if not extra:
        return objective
    cases, ids, seeds = (list(x) for x in zip(*extra, strict=True))
    ensemble = with_cases(base, cases, ids, seeds)
    constraint = RequirementConstraint(cfg, ensemble.cases, ensemble.plant_ids)
    return CostOnMembers(
        on_cases(objective, cfg, ensemble, backend, threads, constraint), base.size
    )
