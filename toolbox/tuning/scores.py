"""In-sample, validation and nominal scores of a tuned design (what ``tune --json`` reports).

Three roles of data, never mixed (``docs/tuning.md``): the tuning ensemble (in
sample), the validation set (out of sample; the only data settings, margins and
profiles are chosen on) and the certificate's fresh plants
(:mod:`toolbox.certificate`). *In sample* is what the optimizer saw: the configured noise seed
(``[simulation] seed``) on the tuning plants (the nominal plant, or the
``[robust] members`` of the tuning stream). *Out of sample* re-scores the
winner and the default gains on ``[robust] oos_noise_seeds`` fresh noise seeds
``simulation.seed + OOS_SEED_OFFSET + k`` (k = 0, 1, ...) times
``[robust] oos_members`` fresh plants of the held-out stream
(:data:`~toolbox.tuning.ensemble.HELD_OUT_STREAM`; 0: the nominal plant).
Neither set is ever seen by tuning. The pooled costs ``J_km`` (noise seed k,
member m) are summarised by their mean, worst and CVaR; ``cost`` is the one the
``[robust] aggregate`` rule names.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any

import numpy as np

from toolbox.config import Config
from toolbox.plant.model import SwayYawModel
from toolbox.requirements import evaluate, summary
from toolbox.requirements.need import p2p_need, p2p_needs
from toolbox.sim.compiled import PlantCase
from toolbox.sim.setup import ClosedLoop, build_closed_loop, reseeded
from toolbox.tuning.ensemble import (
    HELD_OUT_STREAM,
    TUNING_STREAM,
    Ensemble,
    aggregate,
    draw_members,
    noise_cases,
    nominal_case,
)
from toolbox.tuning.objective import Constraint, TuningObjective, make_evaluator
from toolbox.tuning.space import Array

#: Offset of the held-out noise seeds from ``[simulation] seed``.
OOS_SEED_OFFSET = 1_000_000
#: Offset of the further tuning noise seeds (``[robust] noise_seeds > 1``).
TUNING_SEED_OFFSET = 2_000_000


def with_noise_seed(cfg: Config, seed: int) -> Config:
    """``cfg`` with the sensor noise of ``seed`` (``[simulation] seed``)."""
    return replace(cfg, simulation=replace(cfg.simulation, seed=seed))


def tuning_seeds(cfg: Config) -> list[int]:
    """The noise seeds tuning sees: ``[simulation] seed``, then
    ``simulation.seed + TUNING_SEED_OFFSET + k`` for ``k = 1 .. K - 1``, K the
    realisations used (:attr:`~toolbox.tuning.settings.RobustSettings.realisations`)."""
    base = cfg.simulation.seed
    return [base] + [base + TUNING_SEED_OFFSET + k for k in range(1, cfg.robust.realisations)]


def tuning_ensemble(cfg: Config, controller: str) -> Ensemble | None:
    """The ``[robust]`` tuning ensemble of law ``controller``: the ``members`` plants
    (or the nominal plant alone) on the ``noise_seeds`` realisations
    (:func:`~toolbox.tuning.ensemble.noise_cases`); None when ``members == 0`` and
    ``noise_seeds == 1`` (the nominal plant on its own noise)."""
    r = cfg.robust
    if r.members == 0 and r.realisations == 1:
        return None
    if r.members:
        plants = draw_members(cfg, controller, r.members, TUNING_STREAM)
    else:
        plants = (nominal_case(cfg, controller),)
    cases, ids, noise = noise_cases(plants, r.realisations, r.noise_pairing)
    seeds = tuple(tuning_seeds(cfg))
    return Ensemble(cases, r.aggregate, r.cvar_alpha, ids, noise, seeds)


def held_out_seeds(cfg: Config) -> list[int]:
    """The fresh noise seeds of the out-of-sample scores."""
    base = cfg.simulation.seed + OOS_SEED_OFFSET
    return [base + k for k in range(cfg.robust.oos_noise_seeds)]


#: Per metric dict: its plant, and the rudder peak-to-peak its plant needs (deg).
CaseWeights = tuple[list[int] | None, list[float] | None]


def case_needs(cfg: Config, cases: Sequence[PlantCase]) -> list[float]:
    """The ``p2p_basis`` need (deg) of every case's plant
    (:func:`~toolbox.requirements.need.p2p_needs`, one run for all of them)."""
    models = [c.model for c in cases]
    scales = [c.disturbance_scale for c in cases]
    return p2p_needs(cfg.requirements, models, cfg.disturbance, scales)


def case_weights(
    cfg: Config,
    cases: Sequence[PlantCase],
    count: int,
    plant_ids: Sequence[int] = (),
    needs: Sequence[float] | None = None,
) -> CaseWeights:
    """Plant labels and ``p2p_basis`` needs of ``count`` metric dicts laid out
    scenario-major over the cases ``cases`` (entry ``s C + c`` is case ``c``, repeated
    for every noise seed); case ``c`` is plant ``plant_ids[c]`` (default ``c``) and
    needs ``needs[c]`` (default: :func:`case_needs`). No labels on the nominal plant
    alone, whose need is ``needs[0]`` when given (else computed)."""
    req = cfg.requirements
    if not cases:
        if needs:
            need = needs[0]
        else:
            need = p2p_need(req, SwayYawModel.from_settings(cfg.plant), cfg.disturbance)
        return None, [need] * count if need else None
    ids = list(plant_ids) or list(range(len(cases)))
    index = [i % len(cases) for i in range(count)]
    plants = [ids[c] for c in index]
    if req.p2p_basis == "total":
        return plants, None
    needs = case_needs(cfg, cases) if needs is None else needs
    return plants, [needs[c] for c in index]


@dataclass(frozen=True)
class RequirementConstraint:
    """The tuning constraint of ``[requirements]`` on metrics laid out over the member
    plants ``cases`` (:func:`case_weights`): the total violation of the limits less
    ``tuning_margin`` (:meth:`~toolbox.requirements.RequirementSettings.for_tuning`)."""

    cfg: Config
    cases: tuple[PlantCase, ...] = ()
    plant_ids: tuple[int, ...] = ()

    @cached_property
    def needs(self) -> list[float]:
        """The ``p2p_basis`` need of every case, computed once (:func:`case_needs`)."""
        return case_needs(self.cfg, self.cases)

    def __call__(self, metrics: Sequence[Mapping[str, Array]]) -> Array:
        """Violations (B,) of metric dicts (one per scenario x case, each (B,))."""
        weights = case_weights(self.cfg, self.cases, len(metrics), self.plant_ids, self.needs)
        return evaluate(self.cfg.requirements.for_tuning(), metrics, *weights).violation


def known_needs(
    constraint: Constraint | None, cfg: Config, cases: Sequence[PlantCase]
) -> list[float] | None:
    """The needs ``constraint`` computed for ``cases`` when it is a
    :class:`RequirementConstraint` on the same plants (models and disturbance
    factors; the need does not involve the law) and the same need settings, else
    None (nothing is computed twice)."""
    if not cases or not isinstance(constraint, RequirementConstraint):
        return None
    if [(c.model, c.disturbance_scale) for c in constraint.cases] != [
        (c.model, c.disturbance_scale) for c in cases
    ]:
        return None
    same = (constraint.cfg.requirements.p2p_basis, constraint.cfg.disturbance) == (
        cfg.requirements.p2p_basis,
        cfg.disturbance,
    )
    return constraint.needs if same else None


def requirement_constraint(cfg: Config) -> Constraint | None:
    """The tuning constraint of ``[requirements]`` (:class:`RequirementConstraint` on
    the ``[robust]`` tuning ensemble) when ``mode = "enforce"``; None (unconstrained)
    when they are only reported."""
    if cfg.requirements.mode != "enforce":
        return None
    ensemble = tuning_ensemble(cfg, cfg.controller.kind)
    if ensemble is None:
        return RequirementConstraint(cfg)
    return RequirementConstraint(cfg, ensemble.cases, ensemble.plant_ids)


def requirements_block(
    cfg: Config,
    metrics: list[dict[str, Array]],
    labels: list[str],
    cases: Sequence[PlantCase] = (),
    plant_ids: Sequence[int] = (),
    needs: Sequence[float] | None = None,
) -> dict[str, Any]:
    """``requirements_mode, requirements, deployable, deployable_reasons`` of row 0 of
    ``metrics`` (one dict per case, scenario-major over ``cases``, case ``c`` being
    plant ``plant_ids[c]``), worst over the cases (:func:`toolbox.requirements.summary`);
    ``needs``: the cases' needs (or the nominal plant's, ``[need]``) when known."""
    weights = case_weights(cfg, cases, len(metrics), plant_ids, needs)
    report = evaluate(cfg.requirements, metrics, *weights)
    return summary(report, 0, cfg.metrics.steady_window, labels)


def on_cases(
    objective: TuningObjective,
    cfg: Config,
    ensemble: Ensemble,
    backend: str = "auto",
    threads: int | None = None,
    constraint: Constraint | None = None,
) -> TuningObjective:
    """``objective`` scoring on the cases of ``ensemble`` instead of its own.

    Realisation ``k`` of ``ensemble.noise`` runs on the sensor noise of seed
    ``ensemble.noise_seeds[k]`` (one closed loop and evaluator each, as the
    tuning's own realisations; :meth:`~toolbox.tuning.ensemble.Ensemble.run`), so
    validation and certificate scores go through the tuning's evaluator.
    """
    law = objective.loop.law.name
    first, *rest = ensemble.noise_seeds
    loops = [build_closed_loop(with_noise_seed(cfg, first), law)]
    loops += [reseeded(loops[0], with_noise_seed(cfg, s), law) for s in rest]
    evaluators = [make_evaluator(loop, backend, threads)[0] for loop in loops]
    return replace(
        objective,
        loop=loops[0],
        evaluator=evaluators[0],
        ensemble=ensemble,
        constraint=constraint,
        noise_evaluators=tuple(evaluators[1:]),
    )


def nominal_scores(
    objective: TuningObjective, cfg: Config, gains: Array, need: float | None = None
) -> dict[str, Any]:
    """Gain rows (B, G) on the nominal plant with the configured noise (``[simulation]
    seed``), as ``sosmc simulate`` runs them: ``cost`` and ``rmse_deg`` per scenario of
    row 0, ``noise_seed``, ``plants = "nominal"`` and row 0's requirements
    (:func:`requirements_block`; ``need``: the nominal plant's ``p2p_basis`` need when
    already computed). ``objective``'s closed loop is the nominal plant; its
    ensemble, realisations and constraint are left out."""
    nominal = replace(objective, ensemble=None, noise_evaluators=(), constraint=None)
    c = nominal.scenario_costs(gains)
    return {
        "plants": "nominal",
        "cost": float(nominal.combine(c)[0]),
        "rmse_deg": nominal.scenario_rmse(c)[:, 0].tolist(),
        "noise_seed": cfg.simulation.seed,
        **requirements_block(
            cfg,
            nominal.case_metrics(c),
            nominal.case_labels(),
            needs=None if need is None else [need],
        ),
    }


def _members(objective: TuningObjective) -> tuple[tuple[PlantCase, ...], tuple[int, ...]]:
    """The cases of ``objective`` and the plant of each (none on the nominal plant)."""
    if objective.ensemble is None:
        return (), ()
    return objective.ensemble.cases, objective.ensemble.plant_ids


def _settings(cfg: Config) -> dict[str, Any]:
    r = cfg.robust
    return {"aggregate": r.aggregate, "cvar_alpha": r.cvar_alpha, "ensemble_seed": r.seed}


def in_sample(
    objective: TuningObjective,
    cfg: Config,
    gains: Array,
    screen: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The tuning scores of gain rows (2, G): the winner, then the default gains.

    Keys: ``role`` (``tuning``), ``cost``, ``rmse_deg`` (per scenario, mean over the cases),
    ``member_costs`` (J per case: member, or member x noise seed), ``members``
    (0: nominal plant), ``noise_seed``, ``noise_seeds`` (every tuning noise seed),
    ``noise_pairing``, ``default_cost``, the ``[robust]`` rule, the winner's
    requirements (worst over scenarios x cases, :func:`requirements_block`),
    ``violation`` with a constraint and ``screen`` when the tuning screened
    (:func:`toolbox.tuning.screen.screened_minimize`; the cost and requirements
    here are over the tuning members alone).
    """
    c = objective.scenario_costs(gains)
    J = objective.combine(c)
    cases, ids = _members(objective)
    out: dict[str, Any] = {
        "role": "tuning",
        "cost": float(J[0]),
        "rmse_deg": objective.scenario_rmse(c)[:, 0].tolist(),
        "member_costs": objective.member_costs(c)[0].tolist(),
        "members": cfg.robust.members,
        "noise_seed": cfg.simulation.seed,
        "noise_seeds": tuning_seeds(cfg),
        "noise_pairing": cfg.robust.noise_pairing,
        "default_cost": float(J[1]),
        **_settings(cfg),
        **requirements_block(
            cfg,
            objective.case_metrics(c),
            objective.case_labels(),
            cases,
            ids,
            known_needs(objective.constraint, cfg, cases),
        ),
    }
    cv = objective.violation(c)
    if cv is not None:
        out["violation"] = float(cv[0])
    if screen is not None:
        out["screen"] = screen
    return out


def _summary(J: Array, cfg: Config, penalty: float) -> dict[str, Any]:
    """Mean, worst, CVaR and the configured cost of pooled costs (N,)."""
    r = cfg.robust
    return {
        "cost": float(aggregate(J, r.aggregate, r.cvar_alpha)),
        "mean": float(J.mean()),
        "worst": float(J.max()),
        "cvar": float(aggregate(J, "cvar", r.cvar_alpha)),
        "diverged_share": float(np.mean(penalty <= J)),
    }


def out_of_sample(
    objective: TuningObjective,
    cfg: Config,
    gains: Array,
    backend: str = "auto",
    threads: int | None = None,
) -> dict[str, Any]:
    """Scores of gain rows (2, G), the winner then the default gains, on held-out data.

    Returns
    -------
    dict
        ``role`` (``validation``: the only data settings are chosen on),
        ``cost, mean, worst, cvar, diverged_share`` of the winner's pooled costs,
        ``rmse_deg`` (per scenario, mean over seeds and members), ``noise_seeds``,
        ``members``, ``default`` (the same summary of the default gains), the
        ``[robust]`` rule, the winner's requirements (worst over every held-out
        case, :func:`requirements_block`) and ``violation`` (the largest over the noise seeds)
        with a constraint.
    """
    law = objective.loop.law.name
    cases = draw_members(cfg, law, cfg.robust.oos_members, HELD_OUT_STREAM)
    ensemble = Ensemble(cases, cfg.robust.aggregate, cfg.robust.cvar_alpha) if cases else None
    seeds = held_out_seeds(cfg)
    constraint = objective.constraint
    if isinstance(constraint, RequirementConstraint):  # the held-out plants' needs
        constraint = replace(constraint, cases=cases, plant_ids=())
    costs, rmse, cv, metrics, labels = [], [], [], [], []
    loop: ClosedLoop | None = None
    for seed in seeds:
        seeded = with_noise_seed(cfg, seed)
        loop = build_closed_loop(seeded, law) if loop is None else reseeded(loop, seeded, law)
        evaluator, _ = make_evaluator(loop, backend, threads)
        scorer = replace(
            objective,
            loop=loop,
            evaluator=evaluator,
            ensemble=ensemble,
            constraint=constraint,
            noise_evaluators=(),
        )
        c = scorer.scenario_costs(gains)
        costs.append(scorer.member_costs(c))
        rmse.append(scorer.scenario_rmse(c))
        metrics += scorer.case_metrics(c)
        labels += [f"{name}, noise seed {seed}" for name in scorer.case_labels()]
        v = scorer.violation(c)
        cv.append(v if v is not None else np.zeros(len(gains)))
    J = np.concatenate(costs, axis=1)  # (2, seeds x members)
    penalty = objective.settings.penalty
    out: dict[str, Any] = {
        "role": "validation",
        **_summary(J[0], cfg, penalty),
        "rmse_deg": np.mean(rmse, axis=0)[:, 0].tolist(),
        "noise_seeds": seeds,
        "members": cfg.robust.oos_members,
        "default": _summary(J[1], cfg, penalty),
        **_settings(cfg),
        **requirements_block(cfg, metrics, labels, cases, (), known_needs(constraint, cfg, cases)),
    }
    if objective.constraint is not None:
        out["violation"] = float(np.max(cv, axis=0)[0])
    return out
