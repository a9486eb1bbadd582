"""Python API of a tuning run (what ``sosmc tune`` does, for notebooks and scripts).

Example
-------
>>> from toolbox.config import Config
>>> from toolbox.tuning.run import tune
>>> res = tune(Config(), controller="pid", optimizer="sar", budget=200)  # doctest: +SKIP
>>> res.best, res.cost, res.rmse_deg                          # doctest: +SKIP
>>> res.to_dict(), res.to_frame()                             # doctest: +SKIP
>>> trajs = res.loop.simulate(res.best_gains)                 # re-simulate the winner
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from toolbox.config import Config, require_config
from toolbox.config_io import override
from toolbox.errors import ConfigError, ToolboxError
from toolbox.optim.registry import make_optimizer
from toolbox.optim.result import IterationInfo
from toolbox.sim.setup import build_closed_loop, check_trace_memory, reseeded
from toolbox.tuning.objective import (
    BACKENDS,
    Constraint,
    ScenarioCosts,
    TuningObjective,
    make_evaluator,
)
from toolbox.tuning.result import TuningResult
from toolbox.tuning.scores import (
    in_sample,
    nominal_scores,
    out_of_sample,
    requirement_constraint,
    tuning_ensemble,
    tuning_seeds,
    with_noise_seed,
)
from toolbox.tuning.screen import check_restart_budget, check_screen, screened_minimize
from toolbox.tuning.size import check_size
from toolbox.tuning.space import make_space


def resolve(cfg: Config, **overrides: Any) -> Config:
    """``cfg`` with the non-None ``[tuning]`` overrides applied (types and ranges
    checked as a config file's are: a one-line :class:`ConfigError`)."""
    cfg = require_config(cfg, "tune")
    tuning = override(cfg.tuning, "tuning", **overrides)
    return cfg if tuning is cfg.tuning else replace(cfg, tuning=tuning)


def make_objective(
    cfg: Config,
    controller: str = "sosmc",
    space: str | None = None,
    backend: str = "auto",
    threads: int | None = None,
    constraint: Constraint | None = None,
) -> TuningObjective:
    """The batch objective of law ``controller`` on the configured scenarios.

    ``space`` defaults to ``[tuning] space``; the gains it does not tune keep
    their ``[controller.<law>]`` values. With ``[robust] members > 0`` every
    candidate runs on that many plants of ``[uncertainty]``, with ``noise_seeds > 1``
    on that many noise realisations (see :mod:`toolbox.tuning.ensemble`);
    ``constraint`` maps the metrics of every scenario x plant to violations
    (see :data:`~toolbox.tuning.objective.Constraint`).
    """
    loop = build_closed_loop(cfg, controller)
    sp = make_space(loop.law, cfg.tuning, loop.default_gains, space)
    evaluator, used = make_evaluator(loop, backend, threads)
    ensemble = tuning_ensemble(cfg, loop.law.name)
    seeds = tuning_seeds(cfg)[1:]
    loops = [reseeded(loop, with_noise_seed(cfg, seed), controller) for seed in seeds]
    noisy = tuple(make_evaluator(other, backend, threads)[0] for other in loops)
    return TuningObjective(loop, sp, cfg.objective, evaluator, used, ensemble, constraint, noisy)


def check_tuning(
    cfg: Config,
    controller: str = "sosmc",
    backend: str = "auto",
    threads: int | None = None,
    constraint: Constraint | None = None,
) -> TuningObjective:
    """Validate a tuning run before anything runs or is written; the objective it will use.

    Checks the optimizer and its population, the backend name, the search space
    of ``controller`` and the configured gains the space keeps fixed. Nothing is
    simulated or compiled yet; pass the result to :func:`tune` (``objective=``)
    so the closed loop is built once.

    With ``[requirements] mode = "enforce"`` the requirements are first checked
    against what the nominal plant allows any controller
    (:func:`toolbox.sim.feasible.check_feasible`).

    Raises
    ------
    ConfigError
        One line naming the culprit.
    InfeasibleError
        Enforced requirements no controller can meet on the nominal plant.
    """
    cfg = require_config(cfg, "tune")
    if backend not in BACKENDS:
        raise ConfigError(f"backend {backend!r} is unknown (allowed: {', '.join(BACKENDS)})")
    optimizer = make_optimizer(cfg.tuning.optimizer, population=cfg.tuning.population)
    check_screen(cfg)
    if cfg.requirements.enforced:  # no budget spent on what no controller can meet
        from toolbox.sim.feasible import check_feasible

        check_feasible(cfg)
    if constraint is None:
        constraint = requirement_constraint(cfg)
    elif not callable(constraint):
        raise ConfigError(f"tune: constraint = {constraint!r:.40} must be callable")
    check_trace_memory(cfg, cfg.tuning.population)
    objective = make_objective(cfg, controller, None, backend, threads, constraint)
    objective.loop.law.check_gains(objective.space.fixed)
    check_size(cfg, optimizer, len(objective.space.bounds))
    check_restart_budget(cfg, optimizer, len(objective.space.bounds))
    return objective


def is_real(costs: ScenarioCosts) -> bool:
    """True when the single candidate of ``costs`` was simulated to a finite,
    non-diverged cost (not a penalty)."""
    finite = np.isfinite(costs.rmse_deg).all() and np.isfinite(costs.tv_rate_deg_s).all()
    return bool(finite and not costs.diverged.any())


def tune(
    cfg: Config,
    controller: str = "sosmc",
    optimizer: str | None = None,
    space: str | None = None,
    budget: int | None = None,
    population: int | None = None,
    seed: int | None = None,
    callback: Callable[[IterationInfo], Any] | None = None,
    backend: str = "auto",
    threads: int | None = None,
    constraint: Constraint | None = None,
    objective: TuningObjective | None = None,
    certify: bool | None = None,
) -> TuningResult:
    """Tune the gains of law ``controller`` on ``cfg``; arguments override ``[tuning]``.

    The winner is then scored in the three roles of data (``docs/tuning.md``):
    in sample (what tuning saw), on the validation set (``out_of_sample``) and by
    the certificate on fresh plants (:func:`toolbox.certificate.run.certify`);
    ``deployable`` is every requirement met on the nominal plant and the
    certificate's bound at most ``[certificate] epsilon``.

    Parameters
    ----------
    cfg : Config
        Plant, scenarios, objective and ``[tuning]`` settings.
    controller : str
        ``sosmc``, ``fosmc`` or ``pid``; its bounds come from ``[tuning]``.
    optimizer, space, budget, population, seed
        Overrides of ``[tuning]`` (``None``: the configured value).
    callback : callable, optional
        Called with an :class:`~toolbox.optim.result.IterationInfo` per batch.
    backend : str
        ``auto`` (compiled when a C compiler is present), ``compiled`` or ``numpy``.
    threads : int, optional
        Threads of the compiled simulator; results do not depend on it.
    constraint : callable, optional
        Violations from the metrics of every scenario x plant; the optimizer
        then compares candidates by feasibility rules. None: the total violation
        of ``[requirements]`` when they are enforced (``mode = "enforce"``),
        else unconstrained.
    objective : TuningObjective, optional
        What :func:`check_tuning` returned for the same (resolved) ``cfg``,
        ``controller``, ``backend``, ``threads`` and ``constraint``: reused
        instead of building the closed loop again.
    certify : bool, optional
        Certify the winner on fresh plants (default: ``[certificate] after_tune``).

    Raises
    ------
    ConfigError
        An invalid setting (see :func:`check_tuning`), before anything runs.
    ToolboxError
        No candidate was a real (finite, non-diverged) evaluation.
    """
    cfg = resolve(
        cfg, optimizer=optimizer, space=space, budget=budget, population=population, seed=seed
    )
    t = cfg.tuning
    if callback is not None and not callable(callback):
        raise ConfigError(f"tune: callback = {callback!r:.40} must be callable")
    if certify is not None and not isinstance(certify, bool):
        raise ConfigError(f"tune: certify = {certify!r:.40} must be True, False or None")
    if objective is None:
        objective = check_tuning(cfg, controller, backend, threads, constraint)
    elif not isinstance(objective, TuningObjective):
        raise ConfigError(f"tune: objective = {objective!r:.40} must be what check_tuning returns")
    opt = make_optimizer(t.optimizer, population=t.population)
    start = time.perf_counter()
    screen = None
    if cfg.robust.screen_members:
        res, screen = screened_minimize(objective, cfg, opt, callback, backend, threads)
    else:
        res = opt.minimize(
            objective.evaluate,
            objective.space.bounds,
            t.budget,
            np.random.default_rng(t.seed),
            callback,
            history_limit=t.history_limit,
        )
    elapsed = time.perf_counter() - start
    best_gains = objective.space.to_gains(res.x)[0]
    costs = objective.scenario_costs(best_gains[None, :])
    if not is_real(costs):
        raise ToolboxError(
            f"tuning found no finite, non-diverged candidate in {res.n_evaluations} "
            f"evaluations (best J = {res.cost:.4g} is the penalty); narrow the "
            f"[tuning] bounds of {objective.loop.law.name} or check the config"
        )
    pair = np.vstack([best_gains, objective.loop.default_gains])  # the configured gains
    default = objective.combine(objective.scenario_costs(pair[1:]))
    held_out = (
        out_of_sample(objective, cfg, pair, backend, threads)
        if cfg.robust.oos_noise_seeds
        else None
    )
    if cfg.certificate.after_tune if certify is None else certify:
        from toolbox.certificate.run import certify as certify_design

        certificate = certify_design(
            cfg, best_gains, backend=backend, threads=threads, objective=objective
        )
    else:
        certificate = None
    return TuningResult(
        controller=objective.loop.law.name,
        optimizer=t.optimizer,
        space=t.space,
        seed=t.seed,
        budget=t.budget,
        population=t.population,
        best_gains=best_gains,
        cost=float(res.cost),
        rmse_deg=objective.scenario_rmse(costs)[:, 0],
        scenarios=tuple(s.name for s in objective.loop.signals),
        result=res,
        elapsed_s=elapsed,
        loop=objective.loop,
        backend=objective.backend,
        default_cost=float(default[0]),
        candidate_steps=int(res.n_evaluations) * objective.steps_per_evaluation,
        in_sample=in_sample(objective, cfg, pair, screen),
        out_of_sample=held_out,
        nominal=nominal_scores(objective, cfg, pair),
        certificate=certificate,
    )
