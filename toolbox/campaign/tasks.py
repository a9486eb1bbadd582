"""Tuning tasks: one optimizer, space and seed; a pure function of (task, config).

A task's result depends only on its fields and the config: randomness comes
from ``np.random.default_rng(task.seed)`` alone and the simulator runs single
threaded, so any backend (local pool, Dask worker, this process) gives the same
numbers bit for bit.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from toolbox.config import config_from_dict
from toolbox.jsonio import config_hash
from toolbox.requirements import rows_violation
from toolbox.tuning.run import tune

#: What a task keeps of the tuning result's ``certificate`` block (when it has one).
CERTIFICATE_KEYS = (
    "plants", "cases", "violations", "violation_rate_upper", "epsilon", "confidence", "seed",
    "certified", "deployable",
)  # fmt: skip


def stable_id(prefix: str, fields: dict[str, Any]) -> str:
    """``<prefix>-<12 hex digits>``: a deterministic id of ``fields``."""
    return f"{prefix}-{config_hash(fields)}"


@dataclass(frozen=True)
class Task:
    """One tuning run of the campaign.

    Attributes
    ----------
    optimizer, space : str
        Registry name of the optimizer and the search space (``paper``, ``full``).
    seed : int
        Seed of the optimizer's generator.
    budget, population : int
        FEs and population size.
    config_hash : str
        :func:`toolbox.jsonio.config_hash` of the config the task runs on.
    held_out : bool
        The result carries the winner's out-of-sample scores (part of the id,
        so results stored without them are not reused).
    standing : bool
        The result carries the winner's standing under the requirements
        (:func:`standing`; part of the id like ``held_out``).
    """

    optimizer: str
    space: str
    seed: int
    budget: int
    population: int
    config_hash: str
    held_out: bool = True
    standing: bool = True

    @property
    def task_id(self) -> str:
        """Deterministic id, e.g. ``tune-sar-full-s003-1a2b3c4d5e6f``."""
        tag = stable_id("", asdict(self))[1:]
        return f"tune-{self.optimizer}-{self.space}-s{self.seed:03d}-{tag}"

    @property
    def label(self) -> str:
        """Short human-readable name."""
        return f"{self.optimizer}/{self.space}/seed {self.seed}"

    def run(self, cfg_dict: dict[str, Any]) -> dict[str, Any]:
        """The result of this task on ``cfg_dict`` (see :func:`run_task`)."""
        return run_task(self, cfg_dict)


def run_task(task: Task, cfg_dict: dict[str, Any]) -> dict[str, Any]:
    """Run one tuning task with :func:`~toolbox.tuning.run.tune` (one simulator thread).

    Returns
    -------
    dict
        ``task`` (its fields), ``best`` (gains by name), ``cost`` (J), ``rmse_deg``
        (per scenario, deg), ``scenarios``, ``history`` (``fes``, ``best``, ``mean``
        per batch), ``evaluations``, ``backend``, ``elapsed_s`` (wall time, s), the
        winner's in-sample standing (:func:`standing`), ``deployable`` and
        ``deployable_reasons`` as the tuning result reports them, ``certificate``
        (:data:`CERTIFICATE_KEYS`) when the result has one, and ``out_of_sample``
        (:func:`held_out_scores`).
    """
    cfg = config_from_dict(cfg_dict)
    res = tune(
        cfg,
        "sosmc",
        optimizer=task.optimizer,
        space=task.space,
        budget=task.budget,
        population=task.population,
        seed=task.seed,
        threads=1,
    )
    report = res.to_dict()
    keep = ("best", "cost", "rmse_deg", "scenarios", "evaluations", "backend", "elapsed_s")
    out = {"task": asdict(task), **{k: report[k] for k in keep}, "history": res.history()}
    out.update(standing(report.get("in_sample") or report))
    out["tuning_violation"] = (report.get("in_sample") or {}).get("violation")
    out["deployable"] = bool(report["deployable"])
    out["deployable_reasons"] = list(report["deployable_reasons"])
    if isinstance(report.get("certificate"), dict):
        cert = report["certificate"]
        out["certificate"] = {k: cert[k] for k in CERTIFICATE_KEYS if k in cert}
    if res.out_of_sample is not None:
        out["out_of_sample"] = held_out_scores(res.out_of_sample)
    return out


def standing(block: dict[str, Any]) -> dict[str, Any]:
    """A winner's standing under the ``[requirements]`` limits themselves, from a
    block with ``requirements`` rows and ``requirements_mode`` (``in_sample`` or
    ``out_of_sample`` of a tuning result): ``requirements_mode``, ``feasible`` (every
    requirement met) and ``violation`` (their total normalised violation,
    :func:`toolbox.requirements.rows_violation`; 0 when feasible).

    The limits, not the tuning constraint: the constraint keeps ``[requirements]
    tuning_margin`` free, and a report checks the limits (``docs/tuning.md``).
    """
    rows = block["requirements"]
    return {
        "requirements_mode": block["requirements_mode"],
        "feasible": all(bool(r["met"]) for r in rows),
        "violation": rows_violation(rows),
    }


def held_out_scores(oos: dict[str, Any]) -> dict[str, Any]:
    """What a task keeps of the winner's out-of-sample scores (see
    :func:`toolbox.tuning.scores.out_of_sample`): ``cost`` (the ``[robust]``
    aggregate of the held-out costs J), ``mean``, ``worst``, ``rmse_deg`` (per
    scenario, deg), ``noise_seeds``, ``members``, the winner's held-out standing
    (:func:`standing`: ``feasible`` and ``violation`` on every held-out case),
    ``deployable`` and ``deployable_reasons`` as the scores report them."""
    keep = ("cost", "mean", "worst", "rmse_deg", "noise_seeds", "members")
    out = {k: oos[k] for k in keep}
    out.update(standing(oos))
    out["deployable"] = bool(oos["deployable"])
    out["deployable_reasons"] = list(oos["deployable_reasons"])
    return out


def execute(item: Any, cfg_dict: dict[str, Any]) -> dict[str, Any]:
    """Run any campaign item (tuning task, robustness draw, chattering case): ``item.run``."""
    return item.run(cfg_dict)


def make_tasks(
    optimizers: tuple[str, ...],
    spaces: tuple[str, ...],
    seeds: int,
    budget: int,
    population: int,
    cfg_hash: str,
) -> list[Task]:
    """Every (space, optimizer, seed) task, in that nesting order."""
    return [
        Task(name, space, seed, budget, population, cfg_hash)
        for space in spaces
        for name in optimizers
        for seed in range(seeds)
    ]
