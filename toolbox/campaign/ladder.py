"""Budget ladder: the same runs at several budgets, to see whether a ranking holds
as the optimizers get more FEs (``[campaign] budget_ladder``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from toolbox.campaign.comparison import block_table
from toolbox.campaign.ranking import Rule, held_out, in_sample, standing_summary
from toolbox.campaign.stats import describe


def ladder_budgets(ladder: Sequence[int], budget: int) -> tuple[int, ...]:
    """The extra budgets to run: the ladder without the campaign's own budget, ascending."""
    return tuple(sorted(set(ladder) - {budget}))


def ladder_summary(
    rows: Sequence[dict[str, Any]],
    names: Sequence[str],
    budgets: Sequence[int],
    rule: Rule | None = None,
) -> dict[str, Any]:
    """Per space, budget and optimizer: the summaries of :func:`ladder_cell`.

    ``rows`` are task results at any budget (the campaign's and the ladder's);
    keys are ``{space: {str(budget): {name: {...}}}}``, budgets ascending and
    names in the order given; each cell has its ``mean_rank`` among the names of
    its budget (feasibility first, ``rule``, over the seeds they share).
    """
    rule = rule or Rule()
    out: dict[str, Any] = {}
    for r in rows:
        t = r["task"]
        if t["budget"] in budgets and t["optimizer"] in names:
            cell = out.setdefault(t["space"], {}).setdefault(str(t["budget"]), {})
            cell.setdefault(t["optimizer"], []).append(r)
    return {
        space: {
            b: _rung({name: v[name] for name in names if name in v}, rule)
            for b, v in sorted(per.items(), key=lambda kv: int(kv[0]))
        }
        for space, per in out.items()
    }


def _rung(groups: dict[str, list[dict[str, Any]]], rule: Rule) -> dict[str, Any]:
    """The cells of one budget, each with its mean rank (feasibility first)."""
    ordered = {k: sorted(v, key=lambda r: r["task"]["seed"]) for k, v in groups.items()}
    table = block_table(ordered, in_sample)
    ranks = rule.block_ranks(table).mean(axis=0) if table else np.full(len(ordered), np.nan)
    return {
        k: {**ladder_cell(v, rule), "mean_rank": float(r)}
        for (k, v), r in zip(ordered.items(), ranks, strict=True)
    }


def ladder_cell(rows: Sequence[dict[str, Any]], rule: Rule | None = None) -> dict[str, Any]:
    """One optimizer's runs at one budget.

    Returns
    -------
    dict
        ``J`` (in-sample cost of every run, deg), ``standing`` (in sample:
        feasible share, J of the feasible winners, the infeasible ones' ranking
        quantity; :func:`~toolbox.campaign.ranking.standing_summary` under
        ``rule``), ``out_of_sample`` (held-out cost, deg) and
        ``out_of_sample_standing`` (both None unless every run has held-out
        scores), ``fes`` (FEs each run used) and ``fes_to_best`` (the FE count
        from which on each run's best-so-far J stayed at its final value: late
        values mean the run was still improving), each a
        :func:`~toolbox.campaign.stats.describe` summary over the seeds.
    """
    rule = rule or Rule()
    held = all("out_of_sample" in r for r in rows)
    return {
        "J": describe([r["cost"] for r in rows]),
        "standing": standing_summary([in_sample(r) for r in rows], rule),
        "out_of_sample": describe([r["out_of_sample"]["cost"] for r in rows]) if held else None,
        "out_of_sample_standing": (
            standing_summary([held_out(r) for r in rows], rule) if held else None
        ),
        "fes": describe([r["evaluations"] for r in rows]),
        "fes_to_best": describe([_fes_to_best(r["history"]) for r in rows]),
    }


def _fes_to_best(history: dict[str, list[float]]) -> int:
    """FEs after the batch from which on the best-so-far J stays at its final value.

    Not the first minimum: under feasibility rules the best-so-far J can rise
    (a feasible point of higher J replaces an infeasible one).
    """
    best = np.asarray(history["best"], dtype=float)
    changed = np.flatnonzero(best != best[-1])
    return int(history["fes"][changed[-1] + 1 if changed.size else 0])
