"""Run a whole campaign: tuning tasks, then robustness draws and chattering cases.

Example
-------
>>> from toolbox.config import Config
>>> from toolbox.campaign.settings import CampaignSettings
>>> from toolbox.campaign.executors import LocalPool
>>> from toolbox.campaign.runner import run_campaign
>>> summary = run_campaign(Config(), CampaignSettings(seeds=3), "campaign",
...                        LocalPool(2))                              # doctest: +SKIP
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

from toolbox.campaign.calibration import calibration_rows
from toolbox.campaign.chattering import chatter_cases
from toolbox.campaign.comparison import Method
from toolbox.campaign.executors import Executor, TaskFn
from toolbox.campaign.fixed_target import fixed_target
from toolbox.campaign.ladder import ladder_budgets, ladder_summary
from toolbox.campaign.ranking import Rule
from toolbox.campaign.robustness import RobustDraw, summarise_draws
from toolbox.campaign.settings import CampaignSettings
from toolbox.campaign.store import CampaignStore, record_results
from toolbox.campaign.summary import space_summary
from toolbox.campaign.tasks import execute, make_tasks
from toolbox.campaign.verdicts import ALPHA
from toolbox.config import Config
from toolbox.config_io import to_dict
from toolbox.control.gains import gains_to_array
from toolbox.control.sosmc import SuperTwisting
from toolbox.errors import ConfigError
from toolbox.jsonio import config_hash
from toolbox.optim.registry import make_optimizer
from toolbox.tuning.objective import TuningObjective
from toolbox.tuning.run import make_objective
from toolbox.tuning.space import tuned_gains

Progress = Callable[[str, int, int], None]


def run_phase(
    store: CampaignStore,
    executor: Executor,
    fn: TaskFn,
    items: Sequence[Any],
    cfg_dict: dict[str, Any],
    progress: Progress | None = None,
    phase: str = "tasks",
) -> tuple[list[dict[str, Any]], int]:
    """Run the items whose results are not stored yet; all results in item order, and how
    many ran now."""
    pending = [it for it in items if not store.has(it.task_id)]
    done = len(items) - len(pending)
    for item, result in executor.run(fn, pending, cfg_dict):
        store.save(item.task_id, result)
        done += 1
        if progress:
            progress(phase, done, len(items))
    return [store.load(it.task_id) for it in items], len(pending)


def check_budget(cfg: Config, s: CampaignSettings) -> None:
    """Before any task runs: every optimizer's initial population must fit in the budget.

    (Each run checks again in ``Optimizer.minimize``; this only fails early.)
    """
    for space in s.spaces:
        dim = len(tuned_gains(SuperTwisting, space))
        for name in (*s.optimizers, *s.baselines):
            need = make_optimizer(name, population=s.population).initial_size(dim)
            for budget in (s.budget, *s.budget_ladder):
                if budget < need:
                    raise ConfigError(
                        f"budget {budget} is below {name}'s initial population "
                        f"{need} on the {space} space (allowed: >= {need})"
                    )


def warm_kernel(cfg: Config) -> str:
    """Build (or load) the compiled kernel once here, so workers only load it; the backend."""
    objective: TuningObjective = make_objective(cfg, "sosmc", "full", threads=1)
    objective(objective.space.bounds[:, :1].T)
    return objective.backend


def winners(tuning: dict[str, Any]) -> tuple[tuple[str, tuple[float, ...]], ...]:
    """Median-seed gains of every optimizer on every space, labelled ``optimizer/space``.

    Gains are in the super-twisting law's column order, taken by name.
    """
    out = []
    for space, summ in tuning.items():
        for name, alg in summ["algorithms"].items():
            row = gains_to_array(SuperTwisting, alg["median_gains"])
            out.append((f"{name}/{space}", tuple(row.tolist())))
    return tuple(out)


def run_campaign(
    cfg: Config,
    settings: CampaignSettings,
    folder: str | Path,
    executor: Executor,
    quick: bool = False,
    config_path: str | None = None,
    progress: Progress | None = None,
    logs: str | Path | None = None,
) -> dict[str, Any]:
    """Run (or resume) a campaign in ``folder``; the summary dict (see ``docs/results.md``).

    The invocation is recorded as a run (kind ``campaign``) under ``logs``
    (default ``<folder>/runs``). The folder is locked while the campaign runs
    (a second campaign on it stops with a :class:`~toolbox.errors.ToolboxError`).
    """
    start = time.perf_counter()
    s = settings.resolved(cfg.tuning, quick)
    check_budget(cfg, s)
    with CampaignStore(folder) as store:
        return _run(cfg, s, store, executor, quick, config_path, progress, logs, start)


def _run(
    cfg: Config,
    s: CampaignSettings,
    store: CampaignStore,
    executor: Executor,
    quick: bool,
    config_path: str | None,
    progress: Progress | None,
    logs: str | Path | None,
    start: float,
) -> dict[str, Any]:
    """The body of :func:`run_campaign` on an open (locked) store."""
    cfg_dict = to_dict(cfg)
    chash = config_hash(cfg_dict)
    backend = warm_kernel(cfg)
    names = (*s.optimizers, *s.baselines)
    tasks = make_tasks(names, s.spaces, s.seeds, s.budget, s.population, chash)
    every, ran = run_phase(store, executor, execute, tasks, cfg_dict, progress, "tuning")
    results = [r for r in every if r["task"]["optimizer"] in s.optimizers]
    method = comparison_method(cfg, s)
    tuning = {
        sp: _space(s, [r for r in every if r["task"]["space"] == sp], method) for sp in s.spaces
    }
    rungs = [
        t
        for b in ladder_budgets(s.budget_ladder, s.budget)
        for t in make_tasks(names, s.spaces, s.seeds, b, s.population, chash)
    ]
    rung_rows, ran_now = run_phase(store, executor, execute, rungs, cfg_dict, progress, "ladder")
    ran += ran_now
    tasks += rungs
    summary: dict[str, Any] = {
        "settings": asdict(s),
        "config_hash": chash,
        "quick": quick,
        "simulator": backend,
        "executor": executor.name,
        "tuning": tuning,
    }
    if s.budget_ladder:
        budgets = (s.budget, *ladder_budgets(s.budget_ladder, s.budget))
        summary["ladder"] = ladder_summary([*every, *rung_rows], names, budgets, method.rule)
    studies = study_items(cfg, s, winners(tuning), chash)
    rows, ran_now = run_phase(store, executor, execute, studies, cfg_dict, progress, "studies")
    ran += ran_now
    summary.update(study_summary(rows, winners(tuning)))
    wall = time.perf_counter() - start
    n_all = len(tasks) + len(studies)
    summary["tasks"] = {"total": n_all, "ran": ran, "skipped": n_all - ran}
    summary["wall_s"] = wall
    summary["task_s"] = float(sum(r["elapsed_s"] for r in results))
    summary["objective_rho"] = cfg.objective.rho
    summary["bounds"] = {n: list(b) for n, b in cfg.tuning.bounds("sosmc").items()}
    # The recorded config is the effective one: [campaign] as this run resolved it
    # (command-line sizes and --quick applied), so `--config <run>/config.toml` reruns it.
    effective = to_dict(replace(cfg, campaign=s))
    summary["run_id"] = record_results(
        store, effective, results, s.optimizers, headline_metrics(summary), config_path, logs
    )
    summary["compute_wall_s"] = _write_index(store, summary, tasks)
    return summary


def comparison_method(cfg: Config, s: CampaignSettings) -> Method:
    """The ranking rule and the tests' settings of a campaign (``[campaign]``; the
    ``auto`` rule follows ``[requirements] mode``)."""
    by = s.infeasible_rank
    if by == "auto":
        by = "violation" if cfg.requirements.mode == "enforce" else "cost"
    return Method(
        Rule(by_violation=by == "violation"), s.equivalence_margin, ALPHA, s.seed,
        s.permutations, s.exact_permutations,
    )  # fmt: skip


def _space(s: CampaignSettings, rows: list[dict[str, Any]], method: Method) -> dict[str, Any]:
    """One space's summary of the optimizers, with the baselines' ``calibration`` rows."""
    main = [r for r in rows if r["task"]["optimizer"] in s.optimizers]
    summ = space_summary(main, s.optimizers, s.budget, method)
    if s.baselines:
        groups = {
            name: sorted((r for r in main if r["task"]["optimizer"] == name),
                         key=lambda r: r["task"]["seed"])
            for name in s.optimizers
        }  # fmt: skip
        summ["calibration"] = calibration_rows(rows, s.baselines, groups, method)
    summ["fixed_target"] = fixed_target(rows, (*s.optimizers, *s.baselines))
    return summ


def study_items(cfg: Config, s: CampaignSettings, controllers: tuple, chash: str) -> list[Any]:
    """Robustness draws of every winner, then the chattering cases of the reference's winner."""
    items: list[Any] = [
        RobustDraw(i, s.uncertainty, s.success_error_deg, controllers, chash)
        for i in range(s.robust_draws)
    ]
    if s.chattering:
        ref = "sar" if "sar" in s.optimizers else s.optimizers[0]
        items += chatter_cases(cfg, dict(controllers)[f"{ref}/{s.spaces[-1]}"], chash)
    return items


def study_summary(rows: Sequence[dict[str, Any]], controllers: tuple) -> dict[str, Any]:
    """``robustness`` (per-controller rows over the draws) and ``chattering`` (per law)."""
    draws = [r for r in rows if "index" in r]
    labels = [label for label, _ in controllers]
    return {
        "robustness": {
            "draws": len(draws),
            "rows": summarise_draws(draws, labels) if draws else [],
        },
        "chattering": [r for r in rows if "label" in r],
    }


def headline_metrics(summary: dict[str, Any]) -> dict[str, Any]:
    """Run metrics: the reference's mean J (every winner), feasible share and Friedman
    p per space."""
    out: dict[str, Any] = {"wall_s": summary["wall_s"]}
    for space, summ in summary["tuning"].items():
        ref = summ["reference"]
        out[f"{space}_{ref}_mean_J"] = summ["algorithms"][ref]["J"]["mean"]
        out[f"{space}_{ref}_feasible_share"] = summ["algorithms"][ref]["feasible_share"]
        out[f"{space}_friedman_p"] = summ["friedman"]["p_value"]
    return out


def _write_index(store: CampaignStore, summary: dict[str, Any], tasks: Sequence[Any]) -> float:
    """Update ``index.json``: settings, tasks and one entry per invocation.

    Returns the summed wall time of the invocations that ran tasks, s.
    """
    index = store.read_index()
    invocations = [
        *index.get("invocations", []),
        {
            "run_id": summary["run_id"],
            "executor": summary["executor"],
            "wall_s": summary["wall_s"],
            "load_1min": os.getloadavg()[0],
            **summary["tasks"],
        },
    ]
    store.write_index(
        {
            "settings": summary["settings"],
            "config_hash": summary["config_hash"],
            "tasks": {t.task_id: t.label for t in tasks},
            "runs": [i["run_id"] for i in invocations],
            "invocations": invocations,
            "mean_J": {
                sp: {k: a["J"]["mean"] for k, a in v["algorithms"].items()}
                for sp, v in summary["tuning"].items()
            },
        }
    )
    return float(sum(i["wall_s"] for i in invocations if i["ran"] > 0))
