"""Calibration rows: baselines such as random search, tuned like the optimizers but
kept out of the paper's comparison (its Friedman test and Holm family).

A baseline answers "is the landscape hard at all?": every optimizer is compared
with it (paired by seed, feasibility first, the optimizer as the reference;
:func:`toolbox.campaign.comparison.pairs_family`), Holm over the optimizers. When random
search is equivalent to the metaheuristics, their differences say little about
the algorithms.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from toolbox.campaign.comparison import Method, outcomes, pairs_family
from toolbox.campaign.ranking import Reader, held_out, in_sample, standing_summary
from toolbox.campaign.stats import describe

Rows = Sequence[dict[str, Any]]


def calibration_rows(
    rows: Rows,
    baselines: Sequence[str],
    groups: Mapping[str, Rows],
    method: Method,
) -> dict[str, Any]:
    """Per baseline: its scores and every optimizer's comparison with it, in and out
    of sample.

    Parameters
    ----------
    rows : sequence of dict
        The baselines' task results of one space.
    baselines : sequence of str
        Their registry names (e.g. ``random``).
    groups : mapping
        The optimizers' task results of the same space, by name, each sorted by seed.
    method : Method
        Ranking rule and tests.

    Returns
    -------
    dict
        ``{name: {"label", "in_sample", "out_of_sample"}}``; each score block has
        ``J`` (every run), ``runs``, the baseline's standing
        (:func:`~toolbox.campaign.ranking.standing_summary`: ``feasible_share``,
        ``J_feasible``, ...) and ``against``: one comparison row per optimizer
        (the optimizer the reference, ``baseline`` naming it). ``out_of_sample``
        is None without held-out scores.
    """
    out: dict[str, Any] = {}
    for name in baselines:
        mine = sorted(
            (r for r in rows if r["task"]["optimizer"] == name), key=lambda r: r["task"]["seed"]
        )
        if not mine:
            continue
        held = all("out_of_sample" in r for v in (mine, *groups.values()) for r in v)
        out[name] = {
            "label": "calibration baseline (not in the comparison's tests)",
            "in_sample": _block(mine, groups, in_sample, method),
            "out_of_sample": _block(mine, groups, held_out, method) if held else None,
        }
    return out


def _block(mine: Rows, groups: Mapping[str, Rows], reader: Reader, method: Method) -> dict:
    """A baseline's scores and every optimizer against it (one Holm family)."""
    got = outcomes(mine, reader)
    pairs = {name: (v, mine) for name, v in groups.items()}
    return {
        "J": describe([o.cost for o in got]),
        "runs": [o.cost for o in got],
        **standing_summary(got, method.rule),
        "against": pairs_family(pairs, reader, method, key="optimizer"),
    }
