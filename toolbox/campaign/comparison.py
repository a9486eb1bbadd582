"""The comparison tables of a space: one reference against others, the Friedman test
and the optimizers' order, all feasibility first.

Rows are stored task results grouped by optimizer and sorted by seed; a
``reader`` (:func:`~toolbox.campaign.ranking.in_sample` or
:func:`~toolbox.campaign.ranking.held_out`) turns each into an
:class:`~toolbox.campaign.ranking.Outcome`.
"""

from __future__ import annotations

import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from toolbox.campaign.paired import FEASIBILITY, Paired, compare
from toolbox.campaign.ranking import Outcome, Reader, Rule
from toolbox.campaign.stats import friedman, improvement_pct
from toolbox.campaign.verdicts import ALPHA, claim_held, decide_family

Rows = Sequence[dict[str, Any]]


@dataclass(frozen=True)
class Method:
    """How the campaign compares: the ranking rule and the tests' settings.

    Attributes
    ----------
    rule : Rule
        Feasibility-first order.
    margin : float
        Equivalence margin, a share of the compared quantity (0.001 = 0.1 %).
    alpha : float
        Family-wise significance level.
    seed : int
        Seed of the permutation tests' generators (``[campaign] seed``).
    permutations : int
        Random permutations of a Friedman test above ``exact_limit``.
    exact_limit : int
        Largest ``(k!)^(n-1)`` at which a Friedman test is exact.
    """

    rule: Rule = field(default_factory=Rule)
    margin: float = 0.001
    alpha: float = ALPHA
    seed: int = 0
    permutations: int = 9999
    exact_limit: int = 1_000_000

    def rng(self, label: str) -> np.random.Generator:
        """The generator of the test named ``label``: ``default_rng([seed, crc32(label)])``,
        so no test's draws depend on another's or on their order."""
        return np.random.default_rng([self.seed, zlib.crc32(label.encode("utf-8"))])


def outcomes(rows: Rows, reader: Reader) -> list[Any]:
    """The outcomes of rows, in their order."""
    return [reader(r) for r in rows]


def family(
    reference: Rows,
    others: Mapping[str, Rows],
    reader: Reader,
    method: Method,
    claims: Mapping[str, float] | None = None,
) -> list[dict[str, Any]]:
    """The reference against each of ``others`` (paired by seed), Holm over them all.

    Returns one row per other name (:func:`comparison_row`, ``baseline`` naming
    it); ``claims`` gives the paper's improvement figures, %, where it has one.
    """
    return pairs_family({k: (reference, v) for k, v in others.items()}, reader, method, claims)


def pairs_family(
    pairs: Mapping[str, tuple[Rows, Rows]],
    reader: Reader,
    method: Method,
    claims: Mapping[str, float] | None = None,
    key: str = "baseline",
) -> list[dict[str, Any]]:
    """Named (reference, baseline) comparisons as one Holm family; one row per name
    (:func:`comparison_row`, the name under ``key``)."""
    sides = {k: (outcomes(a, reader), outcomes(b, reader)) for k, (a, b) in pairs.items()}
    tests = {k: compare(a, b, method.rule, method.margin) for k, (a, b) in sides.items()}
    decided = decide_family(tests, method.alpha)
    claims = claims or {}
    rows = []
    for k, (a, _) in pairs.items():
        seeds = [int(r["task"]["seed"]) for r in a]
        scenarios = list(a[0]["scenarios"]) if a else []
        row = comparison_row(k, tests[k], decided[k], sides[k], seeds, scenarios, claims.get(k))
        rows.append({key: row.pop("baseline"), **row})
    return rows


def comparison_row(
    name: str,
    c: Paired,
    decided: dict[str, Any],
    pair: tuple[Sequence[Outcome], Sequence[Outcome]],
    seeds: Sequence[int],
    scenarios: Sequence[str],
    claimed: float | None,
) -> dict[str, Any]:
    """One comparison as the summary stores it (``pair``: the two sides' outcomes,
    ``seeds``: the reference's seed per position, ``scenarios``: the set points).

    ``improvement_pct`` is the reference's improvement over ``name`` in the mean
    of the basis quantity over the pairs used (None on the feasibility basis: J
    is then never compared); ``setpoints_pct`` the same per set point (J basis
    only); ``verdict`` is the ``decision`` (the claims print the same label) and
    ``claim_held`` whether the paper's figure ``paper_pct`` holds
    (:func:`~toolbox.campaign.verdicts.claim_held`).
    """
    n = min(len(pair[0]), len(pair[1]))
    row: dict[str, Any] = {
        "baseline": name,
        "basis": c.basis,
        "pairs": c.n,
        "seeds": [int(seeds[i]) for i in c.seeds],
        "feasible_share": {"reference": c.feasible[0] / n, "baseline": c.feasible[1] / n},
        "discordant": {"reference_only": c.discordant[0], "baseline_only": c.discordant[1]},
        "paper_pct": claimed,
        **decided,
    }
    if c.basis == FEASIBILITY:
        row.update(
            improvement_pct=None, median_improvement_pct=None, setpoints_pct=None,
            reference_wins=c.discordant[0], median_diff=None, n_pairs=sum(c.discordant),
        )  # fmt: skip
    else:
        x, y, d = np.array(c.reference), np.array(c.baseline), np.array(c.improvements)
        row.update(
            improvement_pct=improvement_pct(float(x.mean()), float(y.mean())),
            median_improvement_pct=float(np.median(d)),
            setpoints_pct=_setpoints(c, pair, scenarios) if c.basis == "J" else None,
            reference_wins=int(np.sum(d > 0)),
            median_diff=float(np.median(y - x)),
            n_pairs=int(np.count_nonzero(d)),
        )
    row["verdict"] = row["decision"]
    row["claim_held"] = (
        None if claimed is None
        else claim_held(row["decision"], c.basis, row["improvement_pct"], claimed)
    )  # fmt: skip
    return row


def _setpoints(
    c: Paired, pair: tuple[Sequence[Outcome], Sequence[Outcome]], scenarios: Sequence[str]
) -> dict[str, float]:
    """The improvement of mean RMSE per set point over the pairs of ``c``, %."""
    a = np.array([pair[0][i].rmse_deg for i in c.seeds], dtype=float).reshape(c.n, -1)
    b = np.array([pair[1][i].rmse_deg for i in c.seeds], dtype=float).reshape(c.n, -1)
    a, b = np.asfortranarray(a), np.asfortranarray(b)  # contiguous columns: describe()'s sums
    return {
        s: improvement_pct(float(np.mean(a[:, j])), float(np.mean(b[:, j])))
        for j, s in enumerate(scenarios)
        if j < a.shape[1]
    }


def block_table(groups: Mapping[str, Rows], reader: Reader) -> list[list[Any]]:
    """Outcomes by seed (rows) and name (columns), over the seeds every name has."""
    n = min(len(v) for v in groups.values())
    cols = [outcomes(v[:n], reader) for v in groups.values()]
    return [[col[i] for col in cols] for i in range(n)]


def ranking(
    groups: Mapping[str, Rows], reader: Reader, method: Method, label: str
) -> dict[str, Any]:
    """Mean ranks (feasibility first, within each seed), the order they give and the
    Friedman test on those ranks.

    Returns
    -------
    dict
        ``mean_ranks`` (per name), ``order`` (names, best mean rank first; ties in
        the given order) and ``friedman`` (:func:`~toolbox.campaign.stats.friedman`,
        its generator :meth:`Method.rng` of ``label``).
    """
    names = list(groups)
    ranks = method.rule.block_ranks(block_table(groups, reader))
    test = friedman(ranks, method.rng(label), method.permutations, method.exact_limit)
    mean = dict(zip(names, test["mean_ranks"], strict=True))
    order = sorted(names, key=lambda k: (mean[k], names.index(k)))
    return {"mean_ranks": mean, "order": order, "friedman": test}
