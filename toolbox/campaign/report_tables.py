"""Markdown tables of the campaign report: standings and comparisons, feasibility first.

Rows of optimizers follow the space's ``order`` (mean rank, feasibility first);
a J column holds only feasible winners, or the infeasible ones' ranking
quantity in its own column, so no cell sets a feasible design's J beside an
infeasible one's.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from toolbox.tables import cell as fmt
from toolbox.tables import md_table


def share(a: dict[str, Any]) -> str:
    """``k/n`` feasible winners."""
    return f"{a['feasible']}/{a['n']}"


def feasible_cells(a: dict[str, Any], digits: int = 7) -> list[str]:
    """J mean, std, median of the feasible winners, or ``no feasible winner``."""
    J = a["J_feasible"]
    if J is None:
        return ["no feasible winner", "-", "-"]
    return [fmt(J["mean"], digits), fmt(J["std"], 3), fmt(J["median"], digits)]


def infeasible_cell(a: dict[str, Any], digits: int = 7, named: bool = False) -> str:
    """The infeasible winners' ranking quantity (mean), ``-`` when every winner is
    feasible; ``named``: prefixed by what it is (``violation 1.47``, ``J 13.3``)."""
    bad = a["infeasible"]
    if bad is None:
        return "-"
    value = fmt(bad[bad["by"]]["mean"], digits)
    return f"{bad['by']} {value}" if named else value


def infeasible_header(summ: dict[str, Any]) -> str:
    """``violation mean (infeasible)`` or ``J mean (infeasible)``."""
    by = summ["ranking"]["infeasible_by"]
    return ("violation" if by == "violation" else "J") + " mean (infeasible)"


def standing_table(summ: dict[str, Any], scores: dict[str, Any] | None = None) -> str:
    """Per optimizer (best mean rank first): feasible winners, J of the feasible ones,
    the infeasible ones' quantity, deployable as tuned (and certified), mean rank.

    ``scores`` defaults to ``summ`` (pass the out-of-sample block for held-out rows).
    """
    block = scores or summ
    algs = block["algorithms"]
    certified = all("certificate" in a for a in algs.values())
    headers = ["optimizer", "feasible", "J mean (feasible)", "J std", "J median"]
    headers += [infeasible_header(summ), "deployable", "mean rank"]
    headers += ["certified"] if certified else []
    rows = []
    for name in block["order"]:
        a = algs[name]
        row = [name.upper(), share(a), *feasible_cells(a), infeasible_cell(a)]
        row += [f"{sum(a['deployable_runs'])}/{a['n']}", fmt(a["mean_rank"], 3)]
        if certified:
            row.append(f"{sum(a['certificate']['certified'])}/{a['n']}")
        rows.append(row)
    return md_table(headers, rows)


def setpoint_table(summ: dict[str, Any]) -> str:
    """Per optimizer: every set point's RMSE (mean / std / median, deg) of its feasible
    winners; of every winner when no optimizer has a feasible one (one class per table)."""
    scen = summ["scenarios"]
    algs = summ["algorithms"]
    cls = "feasible" if any(a["J_feasible"] for a in algs.values()) else "infeasible"
    headers = ["optimizer", f"{cls} winners", *[f"{s} mean / std / median" for s in scen]]
    rows = []
    for name in summ["order"]:
        a = algs[name]
        block = a[f"setpoints_{cls}"]
        count = a["feasible"] if cls == "feasible" else a["n"] - a["feasible"]
        if block is None:
            rows.append([name.upper(), "0", *["-"] * len(scen)])
            continue
        cells = [
            f"{fmt(c['mean'], 6)} / {fmt(c['std'], 2)} / {fmt(c['median'], 6)}"
            for c in (block[s] for s in scen)
        ]
        rows.append([name.upper(), f"{count}/{a['n']}", *cells])
    return md_table(headers, rows)


def by_order(rows: Sequence[dict[str, Any]], order: Sequence[str], key: str) -> list[dict]:
    """Comparison rows in the optimizers' ``order`` (names not in it last, as given)."""
    rank = {name: i for i, name in enumerate(order)}
    return sorted(rows, key=lambda r: rank.get(r[key], len(rank)))


def comparison_table(
    rows: Sequence[dict[str, Any]], key: str = "baseline", order: Sequence[str] = ()
) -> str:
    """One row per comparison (in ``order``, the optimizers by mean rank): basis, pairs,
    measured improvement (or the feasible shares), Holm p of the difference and
    equivalence tests, decision."""
    headers = [key, "basis", "pairs", "measured %", "feasible (ref / other)"]
    headers += ["p difference (Holm)", "p equivalence (Holm)", "decision"]
    out = []
    for r in by_order(rows, order, key):
        f = r["feasible_share"]
        out.append(
            [r[key].upper(), r["basis"], r["pairs"], fmt(r["improvement_pct"], 3),
             f"{100 * f['reference']:.0f} % / {100 * f['baseline']:.0f} %",
             fmt(r["p_holm"], 3), fmt(r["p_equivalence_holm"], 3), r["decision"]]
        )  # fmt: skip
    return md_table(headers, out)


def improvement_table(summ: dict[str, Any]) -> str:
    """The reference against each baseline, next to the paper's figure (on the J basis
    only: the claim is about RMSE) and per set point."""
    scen = summ["scenarios"]
    headers = ["baseline", "basis", "pairs", "measured %", "paper %"]
    headers += [*[f"{s} %" for s in scen], "p difference (Holm)", "p equivalence (Holm)"]
    headers += [f"{summ['reference'].upper()} wins", "decision"]
    rows = []
    for r in by_order(summ["improvement"], summ["order"], "baseline"):
        sp = r["setpoints_pct"] or {}
        rows.append(
            [r["baseline"].upper(), r["basis"], r["pairs"], fmt(r["improvement_pct"], 3),
             fmt(r["paper_pct"] if r["basis"] == "J" else None),
             *[fmt(sp.get(s), 3) for s in scen], fmt(r["p_holm"], 3),
             fmt(r["p_equivalence_holm"], 3), f"{r['reference_wins']}/{r['pairs']}",
             r["decision"]]
        )  # fmt: skip
    return md_table(headers, rows)


def friedman_line(summ: dict[str, Any], what: str = "") -> str:
    """One sentence: the Friedman statistic, its p and how it was computed, mean ranks."""
    fr = summ["friedman"]
    algs = summ["algorithms"]
    ranks = ", ".join(f"{n.upper()} {algs[n]['mean_rank']:.2f}" for n in summ["order"])
    title = f"Friedman test{what}"
    if fr["p_value"] is None:
        return f"{title}: not applicable. Mean ranks (1 = best, feasibility first): {ranks}."
    how = (
        f"exact over all {fr['permutations']} rank assignments"
        if fr["method"] == "exact"
        else f"{fr['permutations']} random permutations within the seeds"
    )
    return (
        f"{title} over the {len(algs)} optimizers (blocks = seeds, ranks feasibility first): "
        f"chi^2 = {fr['statistic']:.3g}, p = {fr['p_value']:.3g} ({how}; chi^2 "
        f"approximation {fr['p_asymptotic']:.3g}). Mean ranks (1 = best): {ranks}."
    )
