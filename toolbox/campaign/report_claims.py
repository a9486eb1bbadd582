"""The paper's claims in the report: each with its comparison's label, and what that
label means for the claim; the tallies are counted, never written by hand."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from typing import Any

from toolbox.campaign.verdicts import ALPHA


def claim_line(space: str, r: dict[str, Any], seeds: int) -> str:
    """One claim: figure, measured improvement on its basis, p-values, the label, and
    what the label means for the claim."""
    ref = "SAR"
    if r["basis"] == "feasibility":
        f = r["feasible_share"]
        measured = (f"decided by feasibility: feasible winners {100 * f['reference']:.0f} % "
                    f"against {100 * f['baseline']:.0f} %, J not compared")  # fmt: skip
    else:
        measured = f"measured {r['improvement_pct']:.3g} % in {r['basis']} over {r['pairs']} seeds"
    p_eq = "-" if r["p_equivalence_holm"] is None else f"{r['p_equivalence_holm']:.3g}"
    return (
        f"- {space} space, {ref} vs {r['baseline'].upper()}: paper {r['paper_pct']:.0f} %, "
        f"{measured} (Holm p = {r['p_holm']:.3g} difference, {p_eq} equivalence): "
        f"**{r['decision']}**; {_claim_words(r, seeds)}."
    )


def _claim_words(r: dict[str, Any], seeds: int) -> str:
    held = r["claim_held"]
    if held is True:
        return "the claim holds (at least half the paper's figure)"
    if held is False:
        return "the claim does not hold"
    if r["decision"] == "insufficient seeds":
        return f"the claim cannot be decided with {seeds} seeds"
    if r["basis"] != "J" and r["decision"] not in ("inconclusive",):
        return f"the claim (RMSE) is not decided: the comparison is on {r['basis']}"
    return "the claim is undecided"


def claims_section(summary: dict[str, Any]) -> list[str]:
    """Which of the paper's claims held, space by space, with the decision's label."""
    out = [
        "## The paper's claims",
        "",
        "Each claim carries the label of its comparison. It holds when SAR is *better* in J "
        "by at least half the paper's figure; *worse*, *equivalent* or better by less refute "
        "it; *inconclusive* and *insufficient seeds* leave it undecided, and so does a "
        "comparison decided by feasibility or violation (it says nothing of the RMSE).",
        "",
    ]
    seeds = summary["settings"]["seeds"]
    rows_all = []
    for space, summ in summary["tuning"].items():
        rows = [r for r in summ["improvement"] if r["paper_pct"] is not None]
        rows_all += rows
        out += [claim_line(space, r, seeds) for r in rows]
        if rows:
            out.append(f"- {space} space: {tally(rows)}.")
    out += _overall(rows_all)
    out.append("")
    return out


def tally(rows: Sequence[dict[str, Any]]) -> str:
    """``k of m claims held, j do not hold, u undecided; labels: ...``."""
    held = [r["baseline"].upper() for r in rows if r["claim_held"] is True]
    refuted = sum(r["claim_held"] is False for r in rows)
    open_ = sum(r["claim_held"] is None for r in rows)
    labels = Counter(r["decision"] for r in rows)
    counts = ", ".join(f"{v} {k}" for k, v in labels.items())
    names = f" ({', '.join(held)})" if held else ""
    return (
        f"{len(held)} of {len(rows)} claims held{names}, {refuted} do not hold, {open_} "
        f"undecided; labels: {counts}"
    )


def _overall(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Over all spaces: the tally and the largest decided difference, or that none was."""
    if not rows:
        return []
    decided = [r for r in rows if r["decision"] in ("better", "worse") and r["basis"] == "J"]
    if decided:
        top = max(decided, key=lambda r: abs(r["improvement_pct"]))
        tail = (
            f"The largest significant difference in J is {top['improvement_pct']:.3g} % "
            f"(SAR vs {top['baseline'].upper()}, {top['paper_pct']:.0f} % in the paper), "
            f"a median of {top['median_diff']:.3g} deg per seed."
        )
    else:
        tail = "No comparison in J is decided better or worse."
        within = [r for r in rows if r["basis"] == "J" and r["decision"] == "equivalent"
                  and r["p_holm"] < ALPHA]  # fmt: skip
        if within:
            tail += (
                f" {len(within)} of {len(rows)} differ significantly (Holm p < {ALPHA:g}) "
                "by less than the equivalence margin, so they are equivalent."
            )
    return ["", f"Overall: {tally(rows)}. {tail}"]
